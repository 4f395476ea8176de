"""The closed loop's wiring, checked with a fake source/sink, controller and low level."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pytest

from runtime.frame import CameraFrame
from runtime.loop import Estimate, Loop, LoopError, TruthEstimator
from runtime.state import TargetPrediction, TargetState, VehicleState, camera_rotation, yaw_rotation
from runtime.tick import SolveSummary
from tests.plans import cowboy_shot_plan, dolly_zoom_plan


@dataclass
class FakeSetpoint:
    t_s: float
    p_world: np.ndarray
    v_world: np.ndarray = field(default_factory=lambda: np.zeros(3))
    a_world: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw_rad: float = math.pi / 2
    pitch_rad: float = 0.0
    focal_length_m: float = 0.035
    focus_distance_m: float = 8.0
    aperture_fnum: float = 4.0


class FakeSim:
    """Source and sink: jumps to each setpoint and counts flown time and renders."""

    def __init__(self, target_v=(0.0, 0.0, 0.0)) -> None:
        self.t_s = 0.0
        self.p_world = np.array([0.0, -10.0, 0.9])
        self.target_v = np.array(target_v, dtype=float)
        self.applied: list[tuple[float, float]] = []
        self.renders: list[float] = []

    def vehicle_state(self) -> VehicleState:
        return VehicleState(self.t_s, self.p_world.copy(), np.zeros(3), camera_rotation(math.pi / 2, 0.0),
                            0.035, 8.0, 4.0)

    def targets(self) -> tuple[TargetState, ...]:
        p = np.array([0.0, 0.0, 0.9]) + self.t_s * self.target_v
        return (TargetState('actor', p, self.target_v.copy(), yaw_rotation(-math.pi / 2)),)

    def render_cine(self) -> CameraFrame:
        self.renders.append(round(self.t_s, 9))
        return CameraFrame(self.t_s, 'cine', np.zeros((4, 6, 3), np.uint8), None, np.eye(3), np.eye(3),
                           self.p_world.copy())

    def render_perception(self) -> CameraFrame:
        return self.render_cine()

    def apply(self, setpoint: FakeSetpoint, dt_s: float) -> None:
        self.applied.append((setpoint.t_s, dt_s))
        self.p_world = np.asarray(setpoint.p_world, dtype=float)
        self.t_s += dt_s


class FakeResult:
    def __init__(self, fallback: bool = False, finite: bool = True, status: str = 'success') -> None:
        n = 6
        self.fallback = fallback
        self.status = status
        self.p_world = np.zeros((n, 3)) if finite else np.full((n, 3), np.nan)
        self.v_world = np.zeros((n, 3))
        self.R_wc = np.repeat(np.eye(3)[None], n, axis=0)
        self.focal_length_m = np.full(n, 0.035)
        self.focus_distance_m = np.full(n, 8.0)
        self.aperture_fnum = np.full(n, 4.0)

    def summary(self) -> SolveSummary:
        status = 'fallback' if self.fallback else self.status
        return SolveSummary(status, 7, 0.01, {'total': 1.0}, self.p_world)


class FakeController:
    def __init__(self, results=None) -> None:
        self.results = results or {}
        self.calls: list[tuple[float, dict]] = []

    def step(self, t_s, vehicle, predictions):
        self.calls.append((t_s, dict(predictions)))
        return self.results.get(len(self.calls) - 1, FakeResult())


class FakeLowLevel:
    """Setpoints at 50 Hz along a straight line north; records replans and holds."""

    def __init__(self) -> None:
        self.events: list[tuple[str, float]] = []
        self.replanned_with: list[object] = []

    def replan(self, t_s, res) -> None:
        self.events.append(('replan', t_s))
        self.replanned_with.append(res)

    def hold(self, t_s) -> None:
        self.events.append(('hold', t_s))

    def setpoints(self, t0_s, t1_s):
        n = math.ceil((t1_s - t0_s) * 50.0 - 1e-9)
        return [FakeSetpoint(t0_s + j / 50.0, np.array([0.0, -10.0 + 0.1 * (t0_s + j / 50.0), 0.9]))
                for j in range(n)]


class LosingEstimator:
    """Truth, except that the actor is LOST at the given plan times."""

    def __init__(self, plan, lost_at, name='actor') -> None:
        self.truth = TruthEstimator(plan)
        self.lost_at = set(lost_at)
        self.name = name

    def estimate(self, t_s, source, vehicle) -> Estimate:
        est = self.truth.estimate(t_s, source, vehicle)
        return Estimate(est.targets, est.predictions, lost=(self.name,) if t_s in self.lost_at else ())


def make_loop(plan=None, sim=None, controller=None, lowlevel=None, **kw):
    plan = plan or cowboy_shot_plan(duration_s=1.5)
    sim = sim or FakeSim()
    return Loop(plan, sim, sim, controller=controller or FakeController(), lowlevel=lowlevel or FakeLowLevel(),
                **kw), sim


def test_ticks_are_every_dt_until_the_shot_ends():
    loop, _ = make_loop()
    ticks = loop.run()
    assert [tk.t_s for tk in ticks] == pytest.approx([0.0, 0.3, 0.6, 0.9, 1.2])


def test_sink_is_flown_exactly_one_dt_per_tick():
    loop, sim = make_loop()
    loop.run()
    assert len(sim.applied) == 5 * 15  # 0.3 s at 50 Hz per tick
    assert sim.t_s == pytest.approx(1.5)
    assert sum(dt for _, dt in sim.applied[:15]) == pytest.approx(0.3)


def test_tick_records_the_vehicle_at_tick_start_and_the_setpoints_after():
    loop, _ = make_loop()
    ticks = loop.run()
    assert ticks[1].vehicle.t_s == pytest.approx(0.3)
    assert ticks[1].setpoints[0].t_s == pytest.approx(0.3)
    assert ticks[1].setpoints[-1].t_s == pytest.approx(0.58)
    assert ticks[1].setpoints[0].p_world[1] == pytest.approx(-10.0 + 0.03)


def test_sequence_switches_follow_the_plan_timeline():
    loop, _ = make_loop(plan=dolly_zoom_plan())
    ticks = loop.run(duration_s=12.6)
    names = {round(tk.t_s, 6): tk.segment for tk in ticks}
    assert names[11.7] == 'cowboy-shot'
    assert names[12.0] == 'dolly-zoom'
    assert len(ticks) == 42


def test_controller_gets_constant_velocity_predictions_of_the_truth():
    ctrl = FakeController()
    loop, _ = make_loop(sim=FakeSim(target_v=(1.0, 0.0, 0.0)), controller=ctrl)
    loop.run(duration_s=0.6)
    t_s, preds = ctrl.calls[1]
    # Tick at 0.3 s: the actor is at x = 0.3 m moving 1 m/s east; step k is 0.3 k s later.
    assert t_s == pytest.approx(0.3)
    assert isinstance(preds['actor'], TargetPrediction)
    assert preds['actor'].p_world[:, 0] == pytest.approx([0.3, 0.6, 0.9, 1.2, 1.5, 1.8])


def test_lost_target_holds_without_solving():
    plan = cowboy_shot_plan(duration_s=1.5)
    ctrl, ll = FakeController(), FakeLowLevel()
    loop, sim = make_loop(plan=plan, controller=ctrl, lowlevel=ll, estimator=LosingEstimator(plan, {0.6}))
    ticks = loop.run()
    assert ll.events[2] == ('hold', 0.6)
    assert [c[0] for c in ctrl.calls] == pytest.approx([0.0, 0.3, 0.9, 1.2])
    assert ticks[2].lost_targets == ('actor',)
    assert ticks[2].solve is None
    assert sim.t_s == pytest.approx(1.5)  # the hold is still flown through the low level


def test_losing_a_target_the_sequence_does_not_film_keeps_solving():
    plan = cowboy_shot_plan(duration_s=1.5)  # the sequence frames and views the actor only
    ctrl, ll = FakeController(), FakeLowLevel()
    loop, _ = make_loop(plan=plan, controller=ctrl, lowlevel=ll,
                        estimator=LosingEstimator(plan, {0.6}, name='cactus'))
    ticks = loop.run()
    assert [c[0] for c in ctrl.calls] == pytest.approx([0.0, 0.3, 0.6, 0.9, 1.2])
    assert ticks[2].lost_targets == ('cactus',)
    assert ticks[2].solve is not None


def test_failed_solve_flies_the_mpc_fallback():
    fallback = FakeResult(fallback=True, status='failed')
    ll = FakeLowLevel()
    loop, _ = make_loop(controller=FakeController({1: fallback}), lowlevel=ll)
    ticks = loop.run()
    assert ll.replanned_with[1] is fallback
    assert ticks[1].solve is not None and ticks[1].solve.status == 'fallback'


def test_plan_with_non_finite_numbers_holds():
    ll = FakeLowLevel()
    loop, _ = make_loop(controller=FakeController({2: FakeResult(finite=False)}), lowlevel=ll)
    loop.run()
    assert ll.events[2] == ('hold', 0.6)
    assert [e for e in ll.events if e[0] == 'hold'] == [('hold', 0.6)]


def test_on_tick_callbacks_see_every_tick_in_order():
    seen_a, seen_b = [], []
    loop, _ = make_loop(on_tick=[lambda tk: seen_a.append(tk.t_s), lambda tk: seen_b.append(tk.segment)])
    loop.run()
    assert seen_a == pytest.approx([0.0, 0.3, 0.6, 0.9, 1.2])
    assert seen_b == ['cowboy-shot'] * 5


def test_cine_frames_are_rendered_at_the_video_rate_only():
    events = []
    loop, sim = make_loop(frame_rate_hz=10.0, on_frame=events.append)
    ticks = loop.run(duration_s=0.9)
    assert sim.renders == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    assert [e.t_s for e in events] == pytest.approx(sim.renders)
    assert all(tk.cine_frame is not None for tk in ticks)  # 0, 0.3, 0.6 fall on frames


def test_no_frames_are_rendered_without_a_frame_rate():
    loop, sim = make_loop()
    ticks = loop.run()
    assert sim.renders == []
    assert all(tk.cine_frame is None for tk in ticks)


def test_keep_frames_false_drops_images_after_the_callbacks():
    seen = []
    loop, _ = make_loop(frame_rate_hz=10.0, on_tick=lambda tk: seen.append(tk.cine_frame is not None))
    ticks = loop.run(duration_s=0.6, keep_frames=False)
    assert seen == [True, True]
    assert [tk.cine_frame for tk in ticks] == [None, None]


def test_wall_pacing_keeps_real_time():
    loop, _ = make_loop(pacing='wall')
    start = time.monotonic()
    loop.run(duration_s=0.6)
    assert time.monotonic() - start >= 0.59


def test_unknown_pacing_is_an_error():
    with pytest.raises(LoopError, match="pacing 'slow'"):
        make_loop(pacing='slow')


def test_truth_estimator_needs_ground_truth():
    class Blind(FakeSim):
        def targets(self):
            return ()

    loop, _ = make_loop(sim=Blind())
    with pytest.raises(LoopError, match='no ground truth'):
        loop.run()


class FakeDetector:
    def __init__(self) -> None:
        self.frames = 0

    def detect(self, frame):
        self.frames += 1
        return []


@dataclass
class FakeUpdate:
    estimates: tuple
    predictions: dict
    unusable: tuple
    detections: tuple = ()


class FakeTracker:
    """Tracks the truth it is given, and reports the actor LOST from 0.6 s on."""

    def __init__(self, sim) -> None:
        self.sim = sim

    def update(self, t_s, frame, detections):
        states = self.sim.targets()
        preds = {s.name: TargetPrediction.constant_velocity(s, 0.3, 5) for s in states}
        return FakeUpdate(states, preds, ('actor',) if t_s >= 0.6 else ())


def test_image_estimator_feeds_perception_frames_and_holds_when_the_tracker_loses_the_target():
    from runtime.loop import ImageEstimator

    sim, det, ll = FakeSim(), FakeDetector(), FakeLowLevel()
    loop, _ = make_loop(sim=sim, lowlevel=ll, estimator=ImageEstimator(det, FakeTracker(sim)))
    ticks = loop.run()
    assert det.frames == 5
    assert all(tk.perception_frame is not None for tk in ticks)
    assert [e[0] for e in ll.events] == ['replan', 'replan', 'hold', 'hold', 'hold']
