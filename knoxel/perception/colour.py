"""The HSV colour space and grounding of perceived colours to focal colours (sections 3.2, 5.1).

Hue is stored in turns (0..1, an angle: 0 and 1 are the same red), saturation and value in
[0, 1], so the paper's context weights [1, 0.2, 0.2] compare like with like. A colour
constant is the *nearest* focal prototype.

The focal colours are data, not code: ``focal_colours.csv`` beside this module, one row per
prototype with its HSV centre (hue in degrees there) and the weights of its own context.
The paper's four hues (red, yellow, green, blue) use its context [1, 0.2, 0.2]: humans name
colours mostly by hue. The achromatic ones (white, grey, black) have saturation 0, where hue
is undefined, so their context gives hue no weight: a colour is measured against them by
saturation and value only. A saturated colour is therefore always nearer a hue prototype
(its distance to any achromatic one is at least sqrt(0.2) * saturation), an unsaturated one
(a white or dark grey pallet) is named by its brightness instead of by a hue it barely has;
the border between the two lies near saturation 0.5 for a bright colour of a focal hue.
The achromatic values (white 0.75, grey 0.40, black 0.08) sit where the desk cameras render
such objects: a white object of rgb 0.92 is seen at value 0.65-0.84 (0.65 when another object
on top of it shades it), a mid grey at 0.44-0.49, experiment 2's dark pallet at 0.16; the
borders (0.575 and 0.24) lie between those, so a declared and a rendered colour get the
same name.
"""

from __future__ import annotations

import colorsys
import csv
from importlib import resources

import numpy as np

from knoxel.space import Context, Domain, Prototype, nearest_prototype

HSV = Domain("hsv", ("hue", "saturation", "value"), periods={"hue": 1.0})
# Humans name colours mostly by hue (paper, section 5.1).
HSV_CONTEXT = Context(HSV, (1.0, 0.2, 0.2))

FOCAL_COLOURS_FILE = "focal_colours.csv"
PACKAGE_DATA = (FOCAL_COLOURS_FILE,)  # read by this module: part of the code version of its stages (tasks._code)


def load_focal_colours(text: str | None = None) -> tuple[Prototype, ...]:
    """The focal colour prototypes of the table (``text``: CSV content; default: the shipped file)."""
    if text is None:
        text = resources.files(__package__).joinpath(FOCAL_COLOURS_FILE).read_text(encoding="utf-8")
    rows = list(csv.DictReader(text.splitlines()))
    if not rows:
        raise ValueError(f"{FOCAL_COLOURS_FILE}: no focal colours")
    out = []
    for i, r in enumerate(rows, start=2):
        try:
            centre = (float(r["hue_deg"]) / 360.0 % 1.0, float(r["saturation"]), float(r["value"]))
            weights = (float(r["w_hue"]), float(r["w_saturation"]), float(r["w_value"]))
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{FOCAL_COLOURS_FILE} line {i}: {e}") from None
        if not r.get("name"):
            raise ValueError(f"{FOCAL_COLOURS_FILE} line {i}: a focal colour needs a name")
        out.append(Prototype(r["name"], Context(HSV, weights), centre))
    names = [p.name for p in out]
    if len(set(names)) != len(names):
        raise ValueError(f"{FOCAL_COLOURS_FILE}: duplicate focal colour names {names}")
    return tuple(out)


FOCAL_COLOURS = load_focal_colours()
# The hue prototypes (those whose context weighs hue), hue in turns.
FOCAL_HUES = {p.name: p.centre[0] for p in FOCAL_COLOURS if p.context.weights[0] > 0}
ACHROMATIC = tuple(p.name for p in FOCAL_COLOURS if p.context.weights[0] == 0)


def rgb_to_hsv(rgb: np.ndarray) -> np.ndarray:
    """RGB in [0, 1], shape (3,) or (m, 3), to HSV with hue in turns, same shape."""
    arr = np.atleast_2d(np.asarray(rgb, dtype=float))
    out = np.array([colorsys.rgb_to_hsv(*np.clip(c, 0.0, 1.0)) for c in arr])
    return out if np.ndim(rgb) > 1 else out[0]


UNSEEN = "unseen"  # the colour constant of an object whose colour no camera measured


def ground_colour(rgb: np.ndarray, prototypes: tuple[Prototype, ...] = FOCAL_COLOURS) -> list[str]:
    """The focal colour constant of each RGB colour (shape (3,) or (m, 3)) by nearest prototype.

    A colour with a NaN channel (an object no camera saw) is grounded as ``UNSEEN``."""
    rgb2 = np.atleast_2d(np.asarray(rgb, dtype=float))
    unseen = np.isnan(rgb2).any(axis=1)
    if not unseen.any():
        names, _ = nearest_prototype(np.atleast_2d(rgb_to_hsv(rgb)), prototypes)
        return names
    names = [UNSEEN] * len(rgb2)
    if (~unseen).any():
        seen, _ = nearest_prototype(np.atleast_2d(rgb_to_hsv(rgb2[~unseen])), prototypes)
        for k, name in zip(np.flatnonzero(~unseen), seen):
            names[k] = name
    return names
