"""The compiled Plan: timeline lookup and a lossless JSON form."""

from shotlang.plan import Plan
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
