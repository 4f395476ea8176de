"""The closed loop: every ΔT measure, predict, solve the MPC, replan the low level, apply.

One loop for every source and sink (the simulator now; a MAVLink vehicle or a bag later):
only the objects passed in change.  Each tick produces a :class:`runtime.tick.Tick` that is
handed to the ``on_tick`` callbacks (report collector, bag recorder): they are the seam.

Safety (DESIGN.md): a failed solve flies the MPC's own fallback plan; a plan with non-finite
numbers or a LOST target puts the low level in a hold (decelerate to rest), never a jump.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal, Protocol

import numpy as np

from runtime.frame import CameraFrame, Detection
from runtime.state import TargetPrediction, TargetState, VehicleState, camera_rotation
from runtime.tick import SolveSummary, Tick
from shotlang.plan import Plan

Pacing = Literal['fast', 'wall']


class LoopError(Exception):
    """The loop cannot continue: a stage broke its contract (one-line message)."""


class Source(Protocol):
    """Where the loop's measurements come from (simulator, vehicle telemetry + cameras, bag)."""

    def vehicle_state(self) -> VehicleState:
        """The vehicle now."""

    def targets(self) -> tuple[TargetState, ...]:
        """Ground truth of the targets, or () when the source does not know it."""

    def render_cine(self) -> CameraFrame:
        """The cine camera's image now."""

    def render_perception(self) -> CameraFrame:
        """The RGB-D perception camera's image now."""


class SetpointLike(Protocol):
    """What a low-level setpoint carries (``runtime.lowlevel.Setpoint``)."""

    t_s: float
    p_world: Any
    v_world: Any
    a_world: Any
    yaw_rad: float
    pitch_rad: float
    focal_length_m: float
    focus_distance_m: float
    aperture_fnum: float


class Sink(Protocol):
    """Where setpoints go (simulator physics, MAVLink + gimbal + lens commands)."""

    def apply(self, setpoint: Any, dt_s: float) -> None:
        """Fly toward ``setpoint`` for ``dt_s`` seconds."""


class ControllerLike(Protocol):
    """The MPC (``runtime.mpc.Controller``)."""

    def step(self, t_s: float, vehicle: VehicleState, predictions: Mapping[str, TargetPrediction]) -> Any:
        """Solve one tick; returns an ``MpcResult``."""


class LowLevelLike(Protocol):
    """The low level (``runtime.lowlevel.LowLevel``)."""

    def replan(self, t_s: float, res: Any) -> None:
        """Start following a new MPC plan from the current setpoint state."""

    def setpoints(self, t0_s: float, t1_s: float) -> list[Any]:
        """Setpoints sampled in [t0, t1)."""

    def hold(self, t_s: float) -> None:
        """Decelerate to rest at the current setpoint."""


@dataclass(frozen=True)
class Estimate:
    """What the estimator tells the MPC at one tick."""

    targets: tuple[TargetState, ...]
    predictions: dict[str, TargetPrediction]
    #: Targets whose track is LOST: the loop holds while the active sequence films any of them.
    lost: tuple[str, ...] = ()
    detections: tuple[Detection, ...] = ()
    perception_frame: CameraFrame | None = None


class Estimator(Protocol):
    """Turns the source's measurements into target estimates and horizon predictions."""

    def estimate(self, t_s: float, source: Source, vehicle: VehicleState) -> Estimate:
        """Estimate at plan time ``t_s``."""


class TruthEstimator:
    """Perfect perception: the source's ground truth, predicted at constant velocity."""

    def __init__(self, plan: Plan) -> None:
        self._dt_s = plan.controller.dt_s
        self._steps = plan.controller.horizon_steps

    def estimate(self, t_s: float, source: Source, vehicle: VehicleState) -> Estimate:
        """Ground truth now and its constant-velocity prediction over the horizon."""
        states = tuple(source.targets())
        if not states:
            msg = 'the source reports no ground truth; use an image-based estimator'
            raise LoopError(msg)
        preds = {s.name: TargetPrediction.constant_velocity(s, self._dt_s, self._steps) for s in states}
        return Estimate(states, preds)


class ImageEstimator:
    """Perception from images: the perception camera's RGB-D frame, a detector, then the tracker.

    ``detector`` has ``detect(frame) -> list[Detection]`` and ``tracker`` has
    ``update(t_s, frame, detections)`` returning a ``runtime.perception.TrackerUpdate``; a filmed
    target that is LOST or never seen makes the loop hold.
    """

    def __init__(self, detector: Any, tracker: Any) -> None:
        self.detector = detector
        self.tracker = tracker

    def estimate(self, t_s: float, source: Source, vehicle: VehicleState) -> Estimate:
        """Detect and track in the perception camera's frame at plan time ``t_s``."""
        frame = source.render_perception()
        detections = tuple(self.detector.detect(frame))
        upd = self.tracker.update(t_s, frame, detections)
        return Estimate(tuple(upd.estimates), dict(upd.predictions), lost=tuple(upd.unusable),
                        detections=tuple(upd.detections) or detections, perception_frame=frame)


@dataclass(frozen=True)
class FrameEvent:
    """A cine frame rendered between ticks (for the preview video), with the truth at its time."""

    t_s: float
    segment: str
    frame: CameraFrame
    vehicle: VehicleState
    targets: tuple[TargetState, ...]


TickCallback = Callable[[Tick], None]
FrameCallback = Callable[[FrameEvent], None]


def setpoint_state(sp: SetpointLike) -> VehicleState:
    """A setpoint as a VehicleState (gimbal roll 0), the form Ticks record."""
    return VehicleState(
        t_s=float(sp.t_s),
        p_world=np.asarray(sp.p_world, dtype=float),
        v_world=np.asarray(sp.v_world, dtype=float),
        R_wc=camera_rotation(float(sp.yaw_rad), float(sp.pitch_rad)),
        focal_length_m=float(sp.focal_length_m),
        focus_distance_m=float(sp.focus_distance_m),
        aperture_fnum=float(sp.aperture_fnum),
    )


_PLAN_ARRAYS = ('p_world', 'v_world', 'R_wc', 'focal_length_m', 'focus_distance_m', 'aperture_fnum')


def plan_is_finite(res: Any) -> bool:
    """True when every planned quantity of an MPC result is a finite number."""
    return all(np.all(np.isfinite(np.asarray(getattr(res, k), dtype=float))) for k in _PLAN_ARRAYS)


def _callbacks(cb: TickCallback | Iterable[TickCallback] | None) -> list[TickCallback]:
    if cb is None:
        return []
    if callable(cb):
        return [cb]
    return list(cb)


class Loop:
    """The closed loop over one plan; :func:`run` builds and runs it, tests drive it tick by tick."""

    def __init__(self, plan: Plan, source: Source, sink: Sink, *, controller: ControllerLike,
                 lowlevel: LowLevelLike, estimator: Estimator | None = None,
                 on_tick: TickCallback | Iterable[TickCallback] | None = None,
                 on_frame: FrameCallback | None = None, frame_rate_hz: float = 0.0,
                 pacing: Pacing = 'fast') -> None:
        if pacing not in ('fast', 'wall'):
            msg = f"pacing {pacing!r} must be 'fast' or 'wall'"
            raise LoopError(msg)
        if frame_rate_hz < 0 or not math.isfinite(frame_rate_hz):
            msg = f'frame rate {frame_rate_hz!r} Hz must be >= 0'
            raise LoopError(msg)
        self.plan = plan
        self.source = source
        self.sink = sink
        self.controller = controller
        self.lowlevel = lowlevel
        self.estimator = estimator or TruthEstimator(plan)
        self.on_tick = _callbacks(on_tick)
        self.on_frame = on_frame
        self.frame_period_s = 1.0 / frame_rate_hz if frame_rate_hz > 0 else math.inf
        self.pacing = pacing
        self.dt_s = plan.controller.dt_s
        self._next_frame_s = 0.0 if frame_rate_hz > 0 else math.inf

    def tick(self, t_s: float) -> Tick:
        """Run one tick at plan time ``t_s``: measure, solve, replan, fly to ``t_s + ΔT``."""
        seg = self.plan.segment_at(t_s)
        segment = seg.name
        vehicle = self.source.vehicle_state()
        truth = tuple(self.source.targets())
        est = self.estimator.estimate(t_s, self.source, vehicle)
        solve: SolveSummary | None = None
        # A lost target the sequence does not film (a cactus behind the camera) keeps its last
        # estimate for collision avoidance; losing one it films is a hold.
        if seg.targets_used().intersection(est.lost):
            self.lowlevel.hold(t_s)
        else:
            res = self.controller.step(t_s, vehicle, est.predictions)
            solve = res.summary()
            if plan_is_finite(res):
                self.lowlevel.replan(t_s, res)
            else:
                self.lowlevel.hold(t_s)
        cine = self._maybe_frame(t_s, segment, vehicle, truth, at_tick=True)
        setpoints = self._fly(t_s, t_s + self.dt_s, segment)
        return Tick(
            t_s=t_s, segment=segment, vehicle=vehicle, targets_true=truth, targets_est=est.targets,
            solve=solve, detections=est.detections, cine_frame=cine, perception_frame=est.perception_frame,
            setpoints=tuple(setpoint_state(sp) for sp in setpoints), lost_targets=tuple(est.lost),
        )

    def _maybe_frame(self, t_s: float, segment: str, vehicle: VehicleState | None,
                     truth: tuple[TargetState, ...] | None, at_tick: bool = False) -> CameraFrame | None:
        """Render a cine frame when one is due at ``t_s`` (the video rate), and report it."""
        if t_s + 1e-9 < self._next_frame_s:
            return None
        self._next_frame_s = (math.floor((t_s + 1e-9) / self.frame_period_s) + 1) * self.frame_period_s
        frame = self.source.render_cine()
        if self.on_frame is not None:
            veh = vehicle if vehicle is not None else self.source.vehicle_state()
            tg = truth if truth is not None else tuple(self.source.targets())
            self.on_frame(FrameEvent(t_s, segment, frame, veh, tg))
        return frame if at_tick else None

    def _fly(self, t0_s: float, t1_s: float, segment: str) -> list[Any]:
        """Send the low level's setpoints for [t0, t1) to the sink, rendering frames in between."""
        setpoints = list(self.lowlevel.setpoints(t0_s, t1_s))
        if not setpoints:
            msg = f'the low level gave no setpoint for [{t0_s:.3f}, {t1_s:.3f}) s'
            raise LoopError(msg)
        for j, sp in enumerate(setpoints):
            t_sp = float(sp.t_s)
            if j > 0:
                self._maybe_frame(t_sp, segment, None, None)
            t_end = float(setpoints[j + 1].t_s) if j + 1 < len(setpoints) else t1_s
            self.sink.apply(sp, t_end - t_sp)
        return setpoints

    def run(self, duration_s: float | None = None, keep_frames: bool = True) -> list[Tick]:
        """Tick from plan time 0 until ``duration_s`` (the plan's duration by default)."""
        end_s = self.plan.duration_s if duration_s is None else duration_s
        n = max(0, math.ceil(end_s / self.dt_s - 1e-9))
        ticks: list[Tick] = []
        wall0 = time.monotonic()
        for k in range(n):
            t_s = round(k * self.dt_s, 9)  # 40 · 0.3 must be 12.0, inside the next sequence
            tk = self.tick(t_s)
            for cb in self.on_tick:
                cb(tk)
            if not keep_frames and (tk.cine_frame is not None or tk.perception_frame is not None):
                tk = replace(tk, cine_frame=None, perception_frame=None)
            ticks.append(tk)
            if self.pacing == 'wall':
                lag = wall0 + (k + 1) * self.dt_s - time.monotonic()
                if lag > 0:
                    time.sleep(lag)
        return ticks


def run(plan: Plan, source: Source, sink: Sink, *, perception: Estimator | None = None,
        pacing: Pacing = 'fast', on_tick: TickCallback | Sequence[TickCallback] | None = None,
        controller: ControllerLike | None = None, lowlevel: LowLevelLike | None = None,
        on_frame: FrameCallback | None = None, frame_rate_hz: float = 0.0,
        duration_s: float | None = None, keep_frames: bool = True) -> list[Tick]:
    """Fly ``plan`` closed loop from ``source`` to ``sink`` and return every Tick.

    ``perception`` None uses the source's ground truth.  ``controller``/``lowlevel`` default to
    the MPC and the Ruckig low level built from the plan.  ``frame_rate_hz`` > 0 renders cine
    frames at that rate (given to ``on_frame``, and attached to ticks that fall on a frame);
    ``keep_frames`` False drops images from the returned ticks after the callbacks saw them.
    """
    if controller is None:
        from runtime.mpc import Controller
        controller = Controller(plan)
    if lowlevel is None:
        from runtime.lowlevel import LowLevel
        lowlevel = LowLevel(plan)
    loop = Loop(plan, source, sink, controller=controller, lowlevel=lowlevel, estimator=perception,
                on_tick=on_tick, on_frame=on_frame, frame_rate_hz=frame_rate_hz, pacing=pacing)
    return loop.run(duration_s=duration_s, keep_frames=keep_frames)


__all__ = [
    'Estimate',
    'Estimator',
    'FrameEvent',
    'ImageEstimator',
    'Loop',
    'LoopError',
    'Pacing',
    'Sink',
    'Source',
    'TruthEstimator',
    'plan_is_finite',
    'run',
    'setpoint_state',
]
