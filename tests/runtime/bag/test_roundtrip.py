"""Ticks written to a bag and read back are the same Ticks (within float tolerance)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from runtime.bag import read_flight
from runtime.tick import Tick
from shotlang.plan import Plan
from tests.runtime.bag.flights import T0_NS


@pytest.fixture(scope='module')
def read_back(recorded: Path) -> list[Tick]:
    return read_flight(recorded).ticks


def _close(a: object, b: object) -> bool:
    return bool(np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=1e-9, atol=1e-9))


def test_every_tick_comes_back_at_its_plan_time(read_back: list[Tick], flight_ticks: list[Tick]) -> None:
    assert [round(t.t_s, 9) for t in read_back] == [round(t.t_s, 9) for t in flight_ticks]


def test_sequence_names_come_back(read_back: list[Tick], flight_ticks: list[Tick]) -> None:
    assert [t.segment for t in read_back] == [t.segment for t in flight_ticks]
    assert read_back[40].segment == 'dolly-zoom'  # 40 · 0.3 s = 12 s: the switch


def test_vehicle_state_comes_back(read_back: list[Tick], flight_ticks: list[Tick]) -> None:
    for a, b in zip(flight_ticks, read_back, strict=True):
        va, vb = a.vehicle, b.vehicle
        assert _close(va.p_world, vb.p_world) and _close(va.v_world, vb.v_world) and _close(va.R_wc, vb.R_wc)
        assert (vb.focal_length_m, vb.focus_distance_m, vb.aperture_fnum) == pytest.approx(
            (va.focal_length_m, va.focus_distance_m, va.aperture_fnum), rel=1e-12)


def test_targets_truth_and_estimates_come_back(read_back: list[Tick], flight_ticks: list[Tick]) -> None:
    a, b = flight_ticks[7], read_back[7]
    assert [t.name for t in b.targets_true] == ['actor'] and b.targets_true[0].covariance is None
    assert _close(a.targets_true[0].R_wt, b.targets_true[0].R_wt)
    assert _close(a.targets_est[0].p_world, b.targets_est[0].p_world)
    assert _close(b.targets_est[0].covariance, np.diag([0.01, 0.02, 0.03]))


def test_solve_summary_comes_back(read_back: list[Tick], flight_ticks: list[Tick]) -> None:
    a, b = flight_ticks[5].solve, read_back[5].solve
    assert a is not None and b is not None
    assert (b.status, b.iterations, b.cost_terms, b.solved_by) == (a.status, a.iterations, a.cost_terms, a.solved_by)
    assert b.solve_time_s == pytest.approx(a.solve_time_s) and _close(a.p_world_plan, b.p_world_plan)


def test_frames_come_back_with_pixels_depth_k_and_pose(read_back: list[Tick], flight_ticks: list[Tick]) -> None:
    for cam in ('cine_frame', 'perception_frame'):
        fa, fb = getattr(flight_ticks[3], cam), getattr(read_back[3], cam)
        assert fb.camera == fa.camera and fb.stamp_s == pytest.approx(fa.stamp_s)
        assert np.array_equal(fa.rgb, fb.rgb)
        assert _close(fa.K, fb.K) and _close(fa.R_wc, fb.R_wc) and _close(fa.p_world, fb.p_world)
    assert np.array_equal(flight_ticks[3].perception_frame.depth_m, read_back[3].perception_frame.depth_m)  # type: ignore[union-attr, arg-type]


def test_cine_depth_is_kept_only_when_asked(read_back: list[Tick], tmp_path: Path, plan: Plan,
                                            flight_ticks: list[Tick]) -> None:
    from tests.runtime.bag.conftest import record

    kept = read_flight(record(tmp_path / 'deep', plan, flight_ticks[:2], cine_depth=True)).ticks[1].cine_frame
    assert read_back[1].cine_frame is not None and read_back[1].cine_frame.depth_m is None
    assert kept is not None and np.array_equal(kept.depth_m, flight_ticks[1].cine_frame.depth_m)  # type: ignore[union-attr, arg-type]


def test_detections_and_setpoints_come_back(read_back: list[Tick], flight_ticks: list[Tick]) -> None:
    a, b = flight_ticks[2], read_back[2]
    assert b.detections == a.detections
    assert [round(s.t_s, 9) for s in b.setpoints] == [round(s.t_s, 9) for s in a.setpoints]
    assert _close(a.setpoints[-1].R_wc, b.setpoints[-1].R_wc)


def test_plan_time_zero_is_the_stored_plan_stamp(recorded: Path) -> None:
    assert read_flight(recorded, frames=False).t0_ns == T0_NS


def test_frames_can_be_skipped(recorded: Path) -> None:
    ticks = read_flight(recorded, frames=False).ticks
    assert len(ticks) == 50 and all(t.cine_frame is None and t.perception_frame is None for t in ticks)


def test_lost_tracks_come_back(read_back: list[Tick]) -> None:
    assert [k for k, t in enumerate(read_back) if t.lost_targets == ('actor',)] == [20, 21, 22]


def test_frames_of_one_camera_can_be_read_alone(recorded: Path) -> None:
    tick = read_flight(recorded, frames=['cine']).ticks[0]
    assert tick.cine_frame is not None and tick.perception_frame is None


def test_a_non_finite_vehicle_state_is_recorded_as_nan(tmp_path: Path, plan: Plan,
                                                        flight_ticks: list[Tick]) -> None:
    from dataclasses import replace

    from tests.runtime.bag.conftest import record

    bad = replace(flight_ticks[0], vehicle=replace(flight_ticks[0].vehicle, p_world=np.full(3, np.nan),
                                                   R_wc=np.full((3, 3), np.nan)), cine_frame=None)
    back = read_flight(record(tmp_path / 'nan', plan, [bad, flight_ticks[1]])).ticks
    assert np.isnan(back[0].vehicle.p_world).all() and np.isnan(back[0].vehicle.R_wc).all()
    assert _close(back[1].vehicle.p_world, flight_ticks[1].vehicle.p_world)
