"""The compiled Plan: timeline lookup and a lossless JSON form."""

from dataclasses import replace

from shotlang.expr import Distance
from shotlang.plan import FocusTerm, Plan
from tests.plans import dolly_zoom_plan


def test_plan_survives_a_json_round_trip_unchanged() -> None:
    plan = dolly_zoom_plan()
    assert Plan.from_json(plan.to_json()) == plan


def test_segment_at_switches_at_the_sequence_boundary() -> None:
    plan = dolly_zoom_plan()
    assert plan.segment_at(11.99).name == 'cowboy-shot'
    assert plan.segment_at(12.0).name == 'dolly-zoom'
    assert plan.segment_at(500.0).name == 'dolly-zoom'
    assert plan.duration_s == 72.0


def test_segment_progress_is_clamped_to_the_sequence() -> None:
    seg = dolly_zoom_plan().segments[1]
    assert seg.progress(42.0) == 0.5
    assert seg.progress(0.0) == 0.0
    assert seg.progress(100.0) == 1.0


def test_targets_used_are_those_framed_viewed_or_measured() -> None:
    seg = dolly_zoom_plan().segments[1]
    assert seg.targets_used() == frozenset({'actor'})
    pulled = replace(seg, focus=FocusTerm(Distance('bottle'), None, 10.0, 0.0), avoid_occlusion=('car',))
    assert pulled.targets_used() == frozenset({'actor', 'bottle', 'car'})
