"""Perception against ground truth: estimated vs true target position, velocity and yaw (paper Fig. E1).

Only a flight whose ticks carry both ground truth and estimates (a dry-run) can be scored; the
metrics are RMSEs over the ticks where a target has both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from runtime.state import TargetState
from runtime.tick import Tick

Array = NDArray[np.float64]


@dataclass
class TargetTrack:
    """One target's estimated and true pose per tick (NaN where unknown)."""

    p_est_world: Array  # (n, 3) m
    p_true_world: Array  # (n, 3) m
    v_est_world: Array  # (n, 3) m/s
    v_true_world: Array  # (n, 3) m/s
    yaw_est_rad: Array  # (n,) heading of the target's forward axis, ENU
    yaw_true_rad: Array


@dataclass
class PerceptionSeries:
    """Per-tick perception quality of a flight."""

    t_s: Array
    detections: NDArray[np.int64]
    tracks: dict[str, TargetTrack]

    @property
    def scored(self) -> bool:
        """True when some tick has both an estimate and the truth of some target."""
        return any(np.isfinite(tr.p_est_world[:, 0] + tr.p_true_world[:, 0]).any() for tr in self.tracks.values())


def _yaw(state: TargetState) -> float:
    R = np.asarray(state.R_wt, dtype=float)
    return math.atan2(R[1, 0], R[0, 0])


def build_perception_series(target_names: Sequence[str], ticks: Sequence[Tick]) -> PerceptionSeries:
    """Estimated and true poses of every named target at every tick."""
    n = len(ticks)
    tracks = {name: TargetTrack(*(np.full((n, 3), np.nan) for _ in range(4)), np.full(n, np.nan), np.full(n, np.nan))
              for name in target_names}
    for i, tk in enumerate(ticks):
        for states, est in ((tk.targets_est, True), (tk.targets_true, False)):
            for s in states:
                tr = tracks.get(s.name)
                if tr is None:
                    continue
                (tr.p_est_world if est else tr.p_true_world)[i] = s.p_world
                (tr.v_est_world if est else tr.v_true_world)[i] = s.v_world
                (tr.yaw_est_rad if est else tr.yaw_true_rad)[i] = _yaw(s)
    return PerceptionSeries(np.array([tk.t_s for tk in ticks], dtype=float),
                            np.array([len(tk.detections) for tk in ticks], dtype=np.int64), tracks)


def _rmse(err: Array) -> float | None:
    """Root mean square of the finite rows' norms (a 1-D error counts as its absolute value)."""
    e = err[:, None] if err.ndim == 1 else err
    ok = np.isfinite(e).all(axis=1)
    if not ok.any():
        return None
    return float(math.sqrt(float(np.mean(np.sum(e[ok] ** 2, axis=1)))))


def perception_metrics(ps: PerceptionSeries, m: NDArray[np.bool_]) -> dict[str, Any]:
    """Position RMSE (m), velocity RMSE (m/s) and yaw RMSE (deg) per target over the ticks in ``m``."""
    targets: dict[str, Any] = {}
    for name, tr in ps.tracks.items():
        yaw_err = (tr.yaw_est_rad[m] - tr.yaw_true_rad[m] + math.pi) % (2.0 * math.pi) - math.pi
        yaw = _rmse(yaw_err)
        targets[name] = {
            'position_rmse_m': _rmse(tr.p_est_world[m] - tr.p_true_world[m]),
            'velocity_rmse_m_s': _rmse(tr.v_est_world[m] - tr.v_true_world[m]),
            'yaw_rmse_deg': None if yaw is None else math.degrees(yaw),
        }
    det = ps.detections[m]
    return {'detections_per_tick': float(det.mean()) if det.size else None, 'targets': targets}
