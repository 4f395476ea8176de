"""Multi-target tracker: detections → measured centres → association → one Kalman filter per target."""

from __future__ import annotations

import enum
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from runtime.frame import CameraFrame, Detection
from runtime.perception.association import GATE_CHI2_3D, assign
from runtime.perception.depth import DepthSettings, Measurement, measure
from runtime.perception.errors import PerceptionError
from runtime.perception.estimation import OrientationEstimator, TargetFilter, yaw_of
from runtime.state import TargetPrediction, TargetState, yaw_rotation
from shotlang.plan import Circle, ConstantVelocity, Motion, Plan, Static, TargetSpec, Waypoints

Array = NDArray[np.float64]


class TrackStatus(enum.Enum):
    """What the tracker knows about one target at this update."""

    #: Never seen and no start position known: no estimate yet.
    WAITING = 'waiting'
    #: Measured at this update.
    TRACKING = 'tracking'
    #: Missed at this update, predicted from the filter; still within the timeout.
    COASTING = 'coasting'
    #: Not measured for longer than the timeout: the estimate is frozen, the loop should hold.
    LOST = 'lost'

    @property
    def usable(self) -> bool:
        """True when the estimate may drive the camera (tracking or coasting)."""
        return self in (TrackStatus.TRACKING, TrackStatus.COASTING)


@dataclass(frozen=True)
class TrackerSettings:
    """Tuning of the tracker (times s, distances m, accelerations m/s²)."""

    #: A target not measured for this long becomes LOST.
    lost_timeout_s: float = 2.0
    #: Squared Mahalanobis gate of a measurement to a track's prediction.
    gate_chi2: float = GATE_CHI2_3D
    #: Wider gate for a track that no detection fits, taken as a manoeuvre (sudden turn).
    manoeuvre_gate_chi2: float = 150.0
    #: A LOST target is picked up again by an unclaimed detection of its class this close (m)
    #: to where it was lost.
    reacquire_radius_m: float = 6.0
    #: Process noise: std of the unmodelled acceleration of moving and of static targets.
    acceleration_std_moving_m_s2: float = 2.0
    acceleration_std_static_m_s2: float = 0.05
    #: Uncertainty of a start position from the plan, and of an unknown start velocity.
    prior_position_std_m: float = 1.0
    initial_velocity_std_m_s: float = 2.0
    #: Start tracks at the scene's known start positions when the plan has them.
    use_scene_prior: bool = True
    #: Orientation hysteresis (m/s): follow the velocity above ``speed_on``, hold below ``speed_off``.
    speed_on_m_s: float = 0.6
    speed_off_m_s: float = 0.3
    #: Heading uncertainty (rad) of a target not moving fast enough to show its heading.
    heading_std_static_rad: float = 0.35
    #: Time constant (s) of the low-pass on the velocity whose direction gives the heading.
    heading_smoothing_s: float = 0.0
    #: Depth validity and measurement noise; None takes the range of the plan's depth camera.
    depth: DepthSettings | None = None

    def validate(self) -> None:
        """Raise PerceptionError naming the first setting out of its range."""
        positive = ('lost_timeout_s', 'gate_chi2', 'manoeuvre_gate_chi2', 'prior_position_std_m',
                    'initial_velocity_std_m_s')
        for name in positive:
            value = getattr(self, name)
            if not value > 0.0:
                msg = f'tracker setting {name} = {value!r} must be > 0'
                raise PerceptionError(msg)
        for name in ('reacquire_radius_m', 'acceleration_std_moving_m_s2', 'acceleration_std_static_m_s2',
                     'heading_std_static_rad', 'heading_smoothing_s'):
            value = getattr(self, name)
            if not value >= 0.0:
                msg = f'tracker setting {name} = {value!r} must be >= 0'
                raise PerceptionError(msg)
        if self.manoeuvre_gate_chi2 < self.gate_chi2:
            msg = (f'tracker setting manoeuvre_gate_chi2 = {self.manoeuvre_gate_chi2!r} must be >= '
                   f'gate_chi2 = {self.gate_chi2!r}')
            raise PerceptionError(msg)
        if not 0.0 <= self.speed_off_m_s <= self.speed_on_m_s:
            msg = f'tracker setting speed_off_m_s = {self.speed_off_m_s!r} must be in [0, speed_on_m_s]'
            raise PerceptionError(msg)


@dataclass(frozen=True)
class TrackerUpdate:
    """The tracker's answer at one instant.

    Unpacks as ``estimates, predictions, status = tracker.update(...)``.
    """

    t_s: float
    #: One estimate per target that has one (not WAITING), in plan order.
    estimates: tuple[TargetState, ...]
    #: N+1 predicted poses per target with an estimate, at t, t+ΔT, …, t+NΔT (ΔT, N of the plan).
    predictions: dict[str, TargetPrediction]
    #: Status of every target of the plan.
    status: dict[str, TrackStatus]
    #: The measurement that updated each target at this instant.
    measurements: dict[str, Measurement] = field(default_factory=dict)
    #: Detections of a scripted class kept at this instant (after the class filter).
    detections: tuple[Detection, ...] = ()

    @property
    def all_usable(self) -> bool:
        """True when every target is TRACKING or COASTING (the MPC may run); else the loop holds."""
        return all(s.usable for s in self.status.values())

    @property
    def unusable(self) -> tuple[str, ...]:
        """Names of the targets that are WAITING or LOST."""
        return tuple(n for n, s in self.status.items() if not s.usable)

    def __iter__(self) -> Iterator[object]:
        """(estimates, predictions, status), for tuple unpacking."""
        return iter((self.estimates, self.predictions, self.status))


def motion_start_world(motion: Motion) -> Array:
    """Where a scene motion puts its target at t = 0 (m)."""
    if isinstance(motion, Static):
        return np.asarray(motion.position_world, dtype=float)
    if isinstance(motion, Waypoints):
        return np.asarray(motion.points_world[0], dtype=float)
    if isinstance(motion, ConstantVelocity):
        return np.asarray(motion.start_world, dtype=float)
    if isinstance(motion, Circle):
        c = np.asarray(motion.center_world, dtype=float)
        a = motion.start_angle_rad
        return c + motion.radius_m * np.array([math.cos(a), math.sin(a), 0.0])
    msg = f'unknown motion {motion!r}'
    raise PerceptionError(msg)


class _Track:
    """Everything the tracker keeps about one target."""

    def __init__(self, spec: TargetSpec, settings: TrackerSettings) -> None:
        self.spec = spec
        self.settings = settings
        self.filter: TargetFilter | None = None
        self.orientation = OrientationEstimator(spec.heading_rad, settings.speed_on_m_s, settings.speed_off_m_s,
                                                settings.heading_smoothing_s)
        self.last_seen_s = -math.inf
        self.status = TrackStatus.WAITING
        self.frozen: TargetState | None = None
        self.last_speed_m_s = 0.0

    @property
    def acceleration_std_m_s2(self) -> float:
        s = self.settings
        return s.acceleration_std_moving_m_s2 if self.spec.moving else s.acceleration_std_static_m_s2

    def start(self, t_s: float, p_world: Array, position_std_m: float) -> None:
        v_std = self.settings.initial_velocity_std_m_s if self.spec.moving else 0.1
        self.filter = TargetFilter(t_s, p_world, position_std_m, v_std, self.acceleration_std_m_s2)
        self.last_seen_s = t_s
        self.frozen = None

    def state(self) -> TargetState | None:
        if self.frozen is not None:
            return self.frozen
        if self.filter is None:
            return None
        return TargetState(self.spec.name, self.filter.p_world, self.filter.v_world,
                           self.orientation.R_wt, self.filter.position_covariance)


class Tracker:
    """Tracks every target of a plan from detections in RGB-D frames (paper §VI)."""

    def __init__(self, plan: Plan, settings: TrackerSettings = TrackerSettings()) -> None:
        settings.validate()
        if settings.depth is None:
            dc = plan.depth_camera
            settings = replace(settings, depth=DepthSettings(depth_min_m=dc.depth_min_m, depth_max_m=dc.depth_max_m,
                                                              depth_noise_m=dc.depth_noise_m))
        self.plan = plan
        self.settings = settings
        self.classes = frozenset(t.cls for t in plan.targets)
        self._tracks = [_Track(spec, settings) for spec in plan.targets]
        self._started = False
        self._det_index: dict[int, int] = {}
        self._last_t_s = -math.inf

    def _start_from_scene(self, t_s: float) -> None:
        for track in self._tracks:
            motion = self.plan.scene.motions.get(track.spec.name)
            if motion is not None:
                track.start(t_s, motion_start_world(motion), self.settings.prior_position_std_m)
                track.status = TrackStatus.COASTING

    def update(self, t_s: float, frame: CameraFrame | None, detections: Sequence[Detection]) -> TrackerUpdate:
        """Advance every track to ``t_s`` (s) and correct it with the detections made in ``frame``."""
        if not self._started:
            self._started = True
            if self.settings.use_scene_prior:
                self._start_from_scene(t_s)
        kept = tuple(d for d in detections if d.cls in self.classes)
        if frame is not None:
            for d in kept:
                if d.camera != frame.camera:
                    msg = f'a detection from the {d.camera!r} camera was given with a {frame.camera!r} frame'
                    raise PerceptionError(msg)
        for track in self._tracks:
            if track.filter is not None and track.status is not TrackStatus.LOST:
                track.filter.predict(t_s)
        pair = self._measure_pairs(frame, kept)
        measured: dict[str, Measurement] = {}
        claimed: set[int] = set()
        self._det_index = {id(d): j for j, d in enumerate(kept)}
        self._associate(t_s, frame, kept, pair, measured, claimed)
        self._start_or_reacquire(t_s, kept, pair, measured, claimed)
        self._age(t_s, measured)
        for track in self._tracks:
            if track.filter is not None and track.frozen is None:
                track.orientation.update(track.filter.v_world, t_s - self._last_t_s)
        self._last_t_s = t_s
        return self._answer(t_s, measured, kept)

    def _measure_pairs(self, frame: CameraFrame | None, kept: tuple[Detection, ...]
                       ) -> dict[tuple[int, int], Measurement]:
        """The measured centre for each (track, detection) pair of one class.

        The centre depends on the target's size and heading, so two targets of one class may
        read the same box differently.
        """
        pair: dict[tuple[int, int], Measurement] = {}
        if frame is None:
            return pair
        depth = self.settings.depth or DepthSettings()
        for i, track in enumerate(self._tracks):
            # The body model is used level: a noisy climb rate must not tilt it and move the
            # measurement, which would feed back into the velocity.
            level_R = yaw_rotation(yaw_of(track.orientation.R_wt))
            yaw_std = self._heading_std_rad(track)
            for j, det in enumerate(kept):
                if det.cls == track.spec.cls:
                    m = measure(frame, det, track.spec, depth, level_R, yaw_std)
                    if m is not None:
                        pair[(i, j)] = m
        return pair

    def _associate(self, t_s: float, frame: CameraFrame | None, kept: tuple[Detection, ...],
                   pair: dict[tuple[int, int], Measurement], measured: dict[str, Measurement],
                   claimed: set[int]) -> None:
        """Gated optimal assignment of detections to the tracks that have an estimate, then the
        manoeuvre gate for the tracks left without one."""
        active = [i for i, tr in enumerate(self._tracks) if tr.filter is not None and tr.status is not TrackStatus.LOST]
        cost = np.full((len(active), len(kept)), np.inf)
        for a, i in enumerate(active):
            flt = self._tracks[i].filter
            assert flt is not None
            for j in range(len(kept)):
                m = pair.get((i, j))
                if m is not None:
                    cost[a, j] = flt.mahalanobis_sq(m.p_world, m.covariance_world)
        result = assign(cost, self.settings.gate_chi2)
        for a, j in result.matches:
            self._correct(active[a], pair[(active[a], j)], t_s, measured, claimed, manoeuvre=False)
        # A target that manoeuvred (a plane turning at a waypoint) falls outside the gate: an
        # unclaimed detection of its class inside the wider manoeuvre gate is taken, after
        # opening the velocity uncertainty so that the filter follows the new motion.
        free = cost.copy()
        free[[a for a, _ in result.matches], :] = np.inf
        free[:, sorted(claimed)] = np.inf
        depth = self.settings.depth or DepthSettings()
        for a, j in assign(free, self.settings.manoeuvre_gate_chi2).matches:
            i = active[a]
            track = self._tracks[i]
            assert frame is not None
            # Its heading is unknown now: measure again with the body model at any heading
            # within ±45°, which leans on the image position rather than the depth offset.
            again = measure(frame, kept[j], track.spec, depth, yaw_rotation(yaw_of(track.orientation.R_wt)),
                            math.pi / 4)
            self._correct(i, again or pair[(i, j)], t_s, measured, claimed, manoeuvre=True)

    def _start_or_reacquire(self, t_s: float, kept: tuple[Detection, ...], pair: dict[tuple[int, int], Measurement],
                            measured: dict[str, Measurement], claimed: set[int]) -> None:
        """Tracks without an estimate take a free detection of their class (left to right); LOST
        tracks take one near where they were lost."""
        for i, track in enumerate(self._tracks):
            if track.status not in (TrackStatus.WAITING, TrackStatus.LOST):
                continue
            best: tuple[float, int] | None = None
            for j in range(len(kept)):
                m = pair.get((i, j))
                if j in claimed or m is None:
                    continue
                if track.status is TrackStatus.LOST and track.frozen is not None:
                    rank = float(np.linalg.norm(m.p_world - track.frozen.p_world))
                    # It may have gone on at its last speed since it was last seen.
                    reach = self.settings.reacquire_radius_m + track.last_speed_m_s * (t_s - track.last_seen_s)
                    if rank > reach:
                        continue
                else:
                    rank = float(m.u_px)
                if best is None or rank < best[0]:
                    best = (rank, j)
            if best is not None:
                m = pair[(i, best[1])]
                # The first measurement is the start: its spread is the start uncertainty.
                track.start(t_s, m.p_world, math.sqrt(float(np.trace(m.covariance_world)) / 3.0))
                track.status = TrackStatus.TRACKING
                measured[track.spec.name] = m
                claimed.add(best[1])

    def _age(self, t_s: float, measured: dict[str, Measurement]) -> None:
        """Tracks missed at ``t_s`` coast on their prediction, and become LOST after the timeout."""
        for track in self._tracks:
            if track.filter is None or track.spec.name in measured or track.status is TrackStatus.LOST:
                continue
            if t_s - track.last_seen_s > self.settings.lost_timeout_s:
                # Freeze where the target was last predicted, at rest: the loop holds on it.
                current = track.state()
                assert current is not None
                track.last_speed_m_s = float(np.linalg.norm(current.v_world))
                track.frozen = replace(current, v_world=np.zeros(3))
                track.status = TrackStatus.LOST
            else:
                track.status = TrackStatus.COASTING

    def _heading_std_rad(self, track: _Track) -> float:
        """Uncertainty (rad) of the heading the body model is placed with."""
        if track.filter is None or not track.orientation.following_motion:
            return self.settings.heading_std_static_rad
        return max(track.filter.heading_std_rad(), self.settings.heading_std_static_rad / 4.0)

    def _correct(self, i: int, m: Measurement, t_s: float, measured: dict[str, Measurement],
                 claimed: set[int], manoeuvre: bool) -> None:
        track = self._tracks[i]
        assert track.filter is not None
        if manoeuvre:
            track.filter.open_velocity(self.settings.initial_velocity_std_m_s)
        track.filter.update(m.p_world, m.covariance_world)
        track.last_seen_s = t_s
        track.status = TrackStatus.TRACKING
        measured[track.spec.name] = m
        claimed.add(self._det_index[id(m.detection)])

    def _answer(self, t_s: float, measured: dict[str, Measurement], kept: tuple[Detection, ...]) -> TrackerUpdate:
        dt, steps = self.plan.controller.dt_s, self.plan.controller.horizon_steps
        estimates: list[TargetState] = []
        predictions: dict[str, TargetPrediction] = {}
        for track in self._tracks:
            state = track.state()
            if state is None:
                continue
            estimates.append(state)
            if track.frozen is not None or track.filter is None:
                pred = TargetPrediction.constant_velocity(state, dt, steps)
                predictions[state.name] = replace(pred, covariance=state.covariance)
                continue
            p, v = track.filter.predict_ahead(dt, steps)
            predictions[state.name] = TargetPrediction(
                name=state.name, p_world=p, v_world=v,
                R_wt=np.repeat(state.R_wt[None, :, :], steps + 1, axis=0),
                covariance=state.covariance)
        status = {tr.spec.name: tr.status for tr in self._tracks}
        return TrackerUpdate(t_s, tuple(estimates), predictions, status, measured, kept)
