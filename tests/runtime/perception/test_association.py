"""Gated optimal assignment of measurements to tracks."""

from __future__ import annotations

import numpy as np

from runtime.perception import assign


def test_assignment_minimises_the_total_cost_not_greedily():
    # Greedy would take (0, 0) = 1 and leave (1, 1) = 10: total 11; optimal is 2 + 3 = 5.
    cost = np.array([[1.0, 2.0], [3.0, 10.0]])
    a = assign(cost, gate=16.0)
    assert a.matches == ((0, 1), (1, 0))
    assert a.unmatched_tracks == () and a.unmatched_measurements == ()


def test_pairs_beyond_the_gate_stay_unmatched():
    cost = np.array([[1.0, 20.0], [30.0, 40.0]])
    a = assign(cost, gate=16.0)
    assert a.matches == ((0, 0),)
    assert a.unmatched_tracks == (1,)
    assert a.unmatched_measurements == (1,)


def test_infinite_cost_forbids_a_pair_even_when_it_is_the_only_one():
    a = assign(np.array([[np.inf]]), gate=16.0)
    assert a.matches == ()
    assert a.unmatched_tracks == (0,) and a.unmatched_measurements == (0,)


def test_more_measurements_than_tracks_leaves_the_far_ones():
    cost = np.array([[5.0, 0.5, 9.0]])
    a = assign(cost, gate=16.0)
    assert a.matches == ((0, 1),)
    assert a.unmatched_measurements == (0, 2)


def test_empty_problems_are_fine():
    a = assign(np.zeros((0, 3)), gate=16.0)
    assert a.matches == () and a.unmatched_measurements == (0, 1, 2)
