"""Smoothness of the low-level setpoints: Ruckig against linear interpolation (paper §V-E) on the same MPC plans.

The MPC's plans are recorded from a closed-loop flight of a shot script (the dolly-zoom example
by default) in the built-in simulator (Ruckig low level in the loop); both low levels then replay exactly those plans, each
replan starting from its own current setpoint, sampled at 50 Hz.  Jerk is the third finite
difference of the sampled positions (the same estimator for both), so a velocity jump at a
replan shows up as the large jerk it causes on the vehicle.

    python benchmarks/lowlevel.py [SCRIPT] [--seconds 24] [--solver ipopt|fast]

Prints JSON: per quantity (drone position m/s³, gimbal angles rad/s³, focal length m/s³,
focus distance m/s³) the peak and RMS jerk of each method, peak acceleration, and the largest
velocity jump between consecutive samples.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import shotlang  # noqa: E402
from runtime.loop import run  # noqa: E402
from runtime.lowlevel import AXES, LowLevel, yaw_pitch_from_R_wc  # noqa: E402
from runtime.mpc import Controller  # noqa: E402
from runtime.sim import Simulator  # noqa: E402

RATE_HZ = 50.0


class RecordingController:
    """The MPC, keeping every result it returns."""

    def __init__(self, controller: Controller) -> None:
        self.controller = controller
        self.results: list[Any] = []

    def step(self, t_s, vehicle, predictions):  # noqa: ANN001, ANN201 - same signature as Controller.step
        res = self.controller.step(t_s, vehicle, predictions)
        self.results.append(res)
        return res


@dataclass
class LinearInterpolation:
    """The paper's low level: each ΔT, a straight line from the current command to the plan's next state."""

    start_t_s: float
    start: np.ndarray  # (8,) axis values at start_t_s
    end: np.ndarray
    duration_s: float

    def value(self, t_s: float) -> np.ndarray:
        s = min(1.0, max(0.0, (t_s - self.start_t_s) / self.duration_s))
        return self.start + s * (self.end - self.start)


def plan_axes(res: Any, j: int, yaw_near: float) -> np.ndarray:
    """The 8 axis values of planned state ``j`` (yaw unwrapped next to ``yaw_near``)."""
    yaw, pitch = yaw_pitch_from_R_wc(res.R_wc[j])
    yaw = yaw_near + (yaw - yaw_near + math.pi) % (2 * math.pi) - math.pi
    return np.array([*res.p_world[j], yaw, pitch, res.focal_length_m[j], res.focus_distance_m[j],
                     res.aperture_fnum[j]], dtype=float)


def replay_linear(plan, results: list[Any], t_end_s: float) -> np.ndarray:
    """(n, 8) samples of linear interpolation over the recorded plans."""
    d, c = plan.drone, plan.camera
    current = np.array([*d.start_position_world, d.start_yaw_rad, d.start_pitch_rad, c.focal_length_m.initial,
                        c.focus_distance_m.initial, c.aperture_fnum.initial])
    samples = []
    for i, res in enumerate(results):
        t0 = float(res.t_s[0])
        t1 = float(results[i + 1].t_s[0]) if i + 1 < len(results) else t_end_s
        seg = LinearInterpolation(t0, current.copy(), plan_axes(res, 1, current[3]), float(res.t_s[1] - t0))
        n = int(round((t1 - t0) * RATE_HZ))
        for k in range(n):
            samples.append(seg.value(t0 + k / RATE_HZ))
        current = seg.value(t1)
    return np.array(samples)


def replay_ruckig(plan, results: list[Any], t_end_s: float) -> np.ndarray:
    """(n, 8) samples of the Ruckig low level over the recorded plans."""
    ll = LowLevel(plan, rate_hz=RATE_HZ)
    samples = []
    for i, res in enumerate(results):
        t0 = float(res.t_s[0])
        t1 = float(results[i + 1].t_s[0]) if i + 1 < len(results) else t_end_s
        ll.replan(t0, res)
        n = int(round((t1 - t0) * RATE_HZ))
        samples += [ll.axis_state(t0 + k / RATE_HZ)[:, 0] for k in range(n)]
    return np.array(samples)


def smoothness(x: np.ndarray) -> dict[str, float]:
    """Peak and RMS jerk, peak acceleration and the largest velocity jump of samples (n, k) at RATE_HZ."""
    dt = 1.0 / RATE_HZ
    v = np.diff(x, axis=0) / dt
    a = np.diff(x, n=2, axis=0) / dt ** 2
    j = np.diff(x, n=3, axis=0) / dt ** 3
    jn = np.linalg.norm(j, axis=1)
    return {
        'peak_jerk': float(jn.max()),
        'rms_jerk': float(np.sqrt((jn ** 2).mean())),
        'peak_acceleration': float(np.linalg.norm(a, axis=1).max()),
        'max_velocity_jump': float(np.linalg.norm(np.diff(v, axis=0), axis=1).max()),
    }


GROUPS = {
    'drone_position_m': [0, 1, 2],
    'gimbal_rad': [3, 4],
    'focal_length_m': [5],
    'focus_distance_m': [6],
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('script', nargs='?', default=str(REPO / 'examples' / 'e3_dolly_zoom.yaml'))
    parser.add_argument('--seconds', type=float, default=24.0, help='shot time to fly (s)')
    parser.add_argument('--solver', default=None, help="MPC solver: 'ipopt' or 'fast' (the plan's by default)")
    args = parser.parse_args(argv)

    plan = shotlang.compile(shotlang.load(args.script))
    sim = Simulator(plan, seed=0)
    ctrl = RecordingController(Controller(plan, solver=args.solver) if args.solver else Controller(plan))
    wall0 = time.monotonic()
    run(plan, sim, sim, controller=ctrl, lowlevel=LowLevel(plan, rate_hz=RATE_HZ), duration_s=args.seconds)
    wall = time.monotonic() - wall0
    results = ctrl.results
    t_end = float(results[-1].t_s[0]) + plan.controller.dt_s

    linear = replay_linear(plan, results, t_end)
    ruckig_ = replay_ruckig(plan, results, t_end)
    report: dict[str, Any] = {
        'plan': plan.name,
        'mpc_acceleration_at_bound_fraction': float(np.mean([np.abs(r.acceleration_world[0]).max()
                                                              >= 0.999 * plan.drone.acceleration_max_m_s2
                                                              for r in results])),
        'shot_seconds': args.seconds,
        'mpc_plans': len(results),
        'rate_hz': RATE_HZ,
        'closed_loop_wall_s': round(wall, 2),
        'axes': list(AXES),
    }
    for name, cols in GROUPS.items():
        lin, ruk = smoothness(linear[:, cols]), smoothness(ruckig_[:, cols])
        report[name] = {
            'linear': lin,
            'ruckig': ruk,
            'peak_jerk_ratio_linear_over_ruckig': lin['peak_jerk'] / max(ruk['peak_jerk'], 1e-12),
            'rms_jerk_ratio_linear_over_ruckig': lin['rms_jerk'] / max(ruk['rms_jerk'], 1e-12),
        }
    # How closely each low level follows the plans: distance to the planned next state at its time.
    gaps: dict[str, list[float]] = {'linear': [], 'ruckig': []}
    for i, res in enumerate(results[:-1]):
        k = int(round((float(res.t_s[1]) - float(results[0].t_s[0])) * RATE_HZ))
        if k < len(linear):
            want = np.asarray(res.p_world[1])
            gaps['linear'].append(float(np.linalg.norm(linear[k, :3] - want)))
            gaps['ruckig'].append(float(np.linalg.norm(ruckig_[k, :3] - want)))
    report['position_gap_to_next_planned_state_m'] = {
        m: {'mean': float(np.mean(g)), 'max': float(np.max(g))} for m, g in gaps.items() if g}
    print(json.dumps(report, indent=1))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
