"""Target and obstacle classes the built-in simulator draws and its detector recognises."""

from __future__ import annotations

#: RGB colour of each class as the simulator paints it (distinct hues so a colour-and-shape
#: detector can tell them apart even when defocused).
CLASS_COLORS_RGB: dict[str, tuple[int, int, int]] = {
    'person': (220, 40, 40),
    'plane': (235, 235, 245),
    'car': (30, 80, 220),
    'cactus': (40, 150, 50),
    'bottle': (240, 170, 20),
    'chair': (150, 70, 160),
    'tree': (20, 90, 30),
    'box': (140, 110, 80),
}

#: Default named points of each class, as fractions of the target's (height, width)
#: (target frame FLU, origin at the box centre): (x/width, y/width, z/height).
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
    """Named points (m, target frame) for a target of class ``cls`` and the given size."""
    frac = {**COMMON_POINTS, **CLASS_POINTS.get(cls, {})}
    return {n: (x * width_m, y * width_m, z * height_m) for n, (x, y, z) in frac.items()}
