"""Target classes the language knows and their default named points.

The runtime's simulator paints each class in its colour (``runtime.classes``); a test keeps the
two class lists equal.
"""

from __future__ import annotations

#: Classes the simulator draws and the detector recognises; others are allowed with a warning.
KNOWN_CLASSES: tuple[str, ...] = ('person', 'plane', 'car', 'cactus', 'bottle', 'chair', 'tree', 'box')

#: Default named points of each class as fractions (x/width, y/width, z/height), target frame
#: FLU with the origin at the box centre.
CLASS_POINTS: dict[str, dict[str, tuple[float, float, float]]] = {
    'person': {'nose': (0.0, 0.0, 0.40), 'head': (0.0, 0.0, 0.42), 'hips': (0.0, 0.0, 0.0),
               'knees': (0.0, 0.0, -0.22), 'feet': (0.0, 0.0, -0.5)},
    'plane': {'nose': (0.5, 0.0, 0.0), 'tail': (-0.5, 0.0, 0.0)},
    'car': {'front': (0.5, 0.0, 0.0), 'rear': (-0.5, 0.0, 0.0)},
}

#: Points every target has: its centre, and the top and bottom of its box.
COMMON_POINTS: dict[str, tuple[float, float, float]] = {
    'center': (0.0, 0.0, 0.0),
    'top': (0.0, 0.0, 0.5),
    'bottom': (0.0, 0.0, -0.5),
}


def default_points(cls: str, height_m: float, width_m: float) -> dict[str, tuple[float, float, float]]:
    """Named points (m, target frame) of a target of class ``cls`` and the given size."""
    frac = {**COMMON_POINTS, **CLASS_POINTS.get(cls, {})}
    return {n: (x * width_m, y * width_m, z * height_m) for n, (x, y, z) in frac.items()}


__all__ = ['CLASS_POINTS', 'COMMON_POINTS', 'KNOWN_CLASSES', 'default_points']
