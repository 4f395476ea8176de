"""Perception on the simulator's frames: the E1 plane (and its E2 dark, bright and blurred
variants), two persons crossing, and a target that leaves the image.

The camera follows a scripted path (no MPC) so that these tests measure perception alone:
25 m abeam of the plane, 2 m below it, drifting round it at 0.05 rad/s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.perception import TrackStatus
from tests.runtime.perception.simrun import abeam, example_plan, look_from, rmse, run


def _turn_times(plan) -> list[float]:
    """Plan times (s) at which the plane reaches each inner waypoint (where it turns)."""
    m = plan.scene.motions['plane']
    pts = np.asarray(m.points_world)
    legs = np.linalg.norm(np.diff(pts, axis=0), axis=1) / np.asarray(m.speeds_m_s)
    return list(np.cumsum(legs)[:-1])


@pytest.fixture(scope='module')
def e1():
    return run(example_plan('e1_plane'), abeam(), 30.0)


def test_e1_plane_is_tracked_in_every_frame(e1):
    assert all(u.status['plane'] is TrackStatus.TRACKING for u in e1.updates)
    assert all(len(u.detections) == 1 for u in e1.updates)


def test_e1_plane_position_rmse_is_below_0_8_m(e1):
    # Measured 0.60 m at 25 m over 30 s with three waypoint turns.
    assert rmse(e1.errors('plane', skip_s=2.0)['position']) < 0.8


def test_e1_plane_velocity_rmse_is_below_1_6_m_s(e1):
    # Measured 1.29 m/s: the waypoint turns change the velocity by up to 6 m/s at once.
    assert rmse(e1.errors('plane', skip_s=2.0)['velocity']) < 1.6


def test_e1_plane_yaw_rmse_is_below_12_degrees(e1):
    # Measured 8.7°, nearly all of it in the second after each turn.
    assert rmse(e1.errors('plane', skip_s=2.0)['yaw']) < math.radians(12.0)


def test_e1_plane_between_turns_is_within_half_a_metre_and_three_degrees(e1):
    # Measured 0.31 m, 0.20 m/s and 1.7° outside the 3 s after each turn.
    turns = _turn_times(e1.plan)
    steady = [i for i, t in enumerate(e1.t_s) if t >= 2.0 and all(not 0.0 <= t - tt < 3.0 for tt in turns)]
    err = e1.errors('plane')
    assert len(steady) > 60
    assert rmse(err['position'][steady]) < 0.5
    assert rmse(err['velocity'][steady]) < 0.5
    assert rmse(err['yaw'][steady]) < math.radians(3.0)


@pytest.mark.parametrize('name', ['e2_plane_dark', 'e2_plane_bright'])
def test_e2_plane_in_dark_and_bright_light_is_tracked(name):
    # 15 s with the first turn at 10 s: measured 0.77 m.
    r = run(example_plan(name), abeam(), 15.0)
    assert all(u.status['plane'] is TrackStatus.TRACKING for u in r.updates)
    assert rmse(r.errors('plane', skip_s=2.0)['position']) < 1.0


@pytest.mark.parametrize('name', ['e2_plane_dark', 'e2_plane_bright'])
def test_e2_plane_in_defocused_cine_frames_is_tracked(name):
    # Focused at 4 m with f/1.2, a plane 25 m away is blurred over 8.7 px (0.035 m lens).
    # Measured 0.72 m over 15 s with the first turn.
    r = run(example_plan(name), abeam(), 15.0, camera='cine', focus_distance_m=4.0, aperture_fnum=1.2)
    assert all(u.status['plane'] is TrackStatus.TRACKING for u in r.updates)
    assert rmse(r.errors('plane', skip_s=2.0)['position']) < 1.0


def test_two_persons_crossing_keep_their_identities():
    plan = example_plan('two_people_crossing')
    cam = np.asarray(plan.drone.start_position_world, dtype=float)
    r = run(plan, lambda t, truth: (cam, look_from(cam, np.mean([s.p_world for s in truth], axis=0))), 8.0)
    for truth, upd in zip(r.truth, r.updates, strict=True):
        true = {s.name: s.p_world for s in truth}
        est = {s.name: s.p_world for s in upd.estimates}
        for me, other in (('alice', 'bob'), ('bob', 'alice')):
            assert np.linalg.norm(est[me] - true[me]) < np.linalg.norm(est[me] - true[other])
    # Measured 0.06 m (alice, hidden behind bob for 1 s) and 0.05 m (bob).
    assert max(rmse(r.errors(n)['position']) for n in ('alice', 'bob')) < 0.3
    assert any(u.status['alice'] is TrackStatus.COASTING for u in r.updates)


def test_plane_that_leaves_the_image_coasts_smoothly_then_is_lost():
    r = run(example_plan('e1_plane'), abeam(), 8.0, hide=lambda t: t > 4.0 + 1e-9)
    status = [u.status['plane'] for u in r.updates]
    t = np.array(r.t_s)
    assert all(s is TrackStatus.TRACKING for s, tt in zip(status, t, strict=True) if tt <= 4.0)
    assert all(s is TrackStatus.COASTING for s, tt in zip(status, t, strict=True) if 4.0 < tt <= 6.0 + 1e-9)
    assert all(s is TrackStatus.LOST for s, tt in zip(status, t, strict=True) if tt > 6.0 + 1e-9)
    p = np.array([u.estimates[0].p_world for u in r.updates])
    # The plane flies at 4 m/s: 0.8 m per 0.2 s frame; coasting continues it, LOST holds it.
    assert np.linalg.norm(np.diff(p, axis=0), axis=1).max() < 1.2
    assert np.allclose(p[t > 6.0 + 1e-9], p[-1])
    assert not r.updates[-1].all_usable
