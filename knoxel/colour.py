"""The HSV colour space and grounding of perceived colours to focal colours (sections 3.2, 5.1).

Hue is stored in turns (0..1, an angle: 0 and 1 are the same red), saturation and value in
[0, 1], so the paper's context weights [1, 0.2, 0.2] compare like with like. A colour
constant is the *nearest* focal prototype (red, green, blue, yellow). An unsaturated colour
(a white or dark grey pallet) has no meaningful hue: it still gets whatever prototype is
nearest, and because the computation is deterministic it gets the same one every time.
"""

from __future__ import annotations

import colorsys

import numpy as np

from knoxel.space import Context, Domain, Prototype, nearest_prototype

HSV = Domain("hsv", ("hue", "saturation", "value"), periods={"hue": 1.0})
# Humans name colours mostly by hue (paper, section 5.1).
HSV_CONTEXT = Context(HSV, (1.0, 0.2, 0.2))

FOCAL_HUES = {"red": 0.0, "yellow": 60 / 360, "green": 120 / 360, "blue": 240 / 360}
FOCAL_COLOURS = tuple(
    Prototype(name, HSV_CONTEXT, (hue, 1.0, 1.0)) for name, hue in FOCAL_HUES.items()
)


def rgb_to_hsv(rgb: np.ndarray) -> np.ndarray:
    """RGB in [0, 1], shape (3,) or (m, 3), to HSV with hue in turns, same shape."""
    arr = np.atleast_2d(np.asarray(rgb, dtype=float))
    out = np.array([colorsys.rgb_to_hsv(*np.clip(c, 0.0, 1.0)) for c in arr])
    return out if np.ndim(rgb) > 1 else out[0]


def ground_colour(rgb: np.ndarray, prototypes: tuple[Prototype, ...] = FOCAL_COLOURS) -> list[str]:
    """The focal colour constant of each RGB colour (shape (3,) or (m, 3)) by nearest prototype."""
    hsv = np.atleast_2d(rgb_to_hsv(rgb))
    names, _ = nearest_prototype(hsv, prototypes)
    return names
