"""Colours of the target and obstacle classes the built-in simulator draws and its detector recognises.

The class names and their default named points belong to the language (``shotlang.classes``).
"""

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
