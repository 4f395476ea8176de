"""Images from the drone's cameras with what is needed to interpret them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class CameraFrame:
    """One image (and optional aligned depth) with the pose and intrinsics that took it.

    ``K`` is the 3×3 calibration matrix of the camera at capture time (the cine camera's K
    changes with focal length).  ``R_wc``/``p_world`` is the camera body frame (FLU) in the
    world at capture time.
    """

    stamp_s: float
    camera: str  # 'cine' or 'perception'
    rgb: NDArray[np.uint8]  # (H, W, 3), RGB order
    depth_m: NDArray[np.float32] | None  # (H, W) metres along the optical axis, 0 = invalid
    K: NDArray[np.float64]
    R_wc: NDArray[np.float64]
    p_world: NDArray[np.float64]


@dataclass(frozen=True)
class Detection:
    """A detector's box in one image: class, score and pixel corners (u right, v down)."""

    cls: str
    score: float
    u_min_px: float
    v_min_px: float
    u_max_px: float
    v_max_px: float
    camera: str = 'perception'
