"""Data association: which measurement belongs to which track (gating + optimal assignment)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

#: χ² quantile with 3 degrees of freedom at 99.9 %: a squared Mahalanobis gate for a 3-D position.
GATE_CHI2_3D = 16.27

# Stand-in for a forbidden pair (other class, outside the gate) in the assignment problem.
_FORBIDDEN = 1e9


@dataclass(frozen=True)
class Assignment:
    """Matched (track, measurement) index pairs and what was left over."""

    matches: tuple[tuple[int, int], ...]
    unmatched_tracks: tuple[int, ...]
    unmatched_measurements: tuple[int, ...]


def assign(cost: NDArray[np.float64], gate: float) -> Assignment:
    """Minimum-total-cost one-to-one matching of tracks (rows) to measurements (columns).

    ``cost`` holds a distance per pair (a squared Mahalanobis distance, say), ``inf`` or NaN
    for a pair that may never match; pairs whose cost exceeds ``gate`` are not matched.
    """
    cost = np.asarray(cost, dtype=float)
    n_tracks, n_meas = cost.shape
    allowed = np.isfinite(cost) & (cost <= gate)
    matches: list[tuple[int, int]] = []
    if n_tracks and n_meas and allowed.any():
        rows, cols = linear_sum_assignment(np.where(allowed, cost, _FORBIDDEN))
        matches = [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if allowed[r, c]]
    used_t = {r for r, _ in matches}
    used_m = {c for _, c in matches}
    return Assignment(
        matches=tuple(sorted(matches)),
        unmatched_tracks=tuple(i for i in range(n_tracks) if i not in used_t),
        unmatched_measurements=tuple(j for j in range(n_meas) if j not in used_m),
    )
