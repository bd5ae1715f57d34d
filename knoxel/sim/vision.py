"""The measured RGB-D camera: object positions and colours computed from rendered images.

A frame is measured from the desk cameras' images alone (``measure``): the RGB image, the
depth buffer, the segmentation mask (which pixels belong to which object, as a tag or marker
would tell; its values are the objects' ``marker``) and the camera's view and projection
matrices, with the known-objects table (shape, class, extent per marker). Nothing else of
the simulator enters: ``measure`` is a pure function of those inputs and a noise generator.

Position: the centre of the object's visible top face. Every pixel of the object is
back-projected to a world point (depth noise and quantisation applied to its depth along the
camera axis); the points within ``top_band`` of its highest point form the top face; the
face's centre is the area centroid of their convex hull in xy (a hull, not the mean of the
points, so the denser near side of an obliquely seen face does not pull it), its height the
median of theirs, and the reported centre lies half the known height below it. For a prism
that is the centroid of its triangle, not its bounding-box centre: an equilateral triangle
looks the same turned by 120 degrees, so which corner the bounding box is drawn around
cannot be seen. A box fitted to all points was not chosen: its yaw is ambiguous for squares
and circles, and the top face alone met the error target (``benchmarks/bench_camera.py``).

Visibility: the hull's area over the face's known area. Below ``min_visible`` the object
is not perceived in that view (out of view, under another object of a tower, behind the
arm); the view showing most of it is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd
from scipy.spatial import ConvexHull, QhullError

from knoxel.sim.vision_params import VisionParams

DETECTION_COLUMNS = ["object_id", "x", "y", "z", "visible", "pixels"]


@dataclass(frozen=True)
class View:
    """One desk camera: view and projection matrices (4x4, column vectors) and image size."""

    desk: str
    view: np.ndarray
    proj: np.ndarray
    width: int
    height: int


@dataclass(frozen=True)
class Images:
    """What a camera delivers: RGB (h, w, 3) uint8, depth buffer (h, w) in [0, 1], mask (h, w)."""

    rgb: np.ndarray
    depth: np.ndarray
    seg: np.ndarray


def matrix(flat: Sequence[float]) -> np.ndarray:
    """pybullet's column-major 16 numbers as a 4x4 matrix acting on column vectors."""
    return np.asarray(flat, dtype=float).reshape(4, 4).T


def top_area(shape: str, size_x: float, size_y: float) -> float:
    """Known area of an object's top face (a pallet's: its outer outline, rim and opening) (m^2)."""
    if shape == "cylinder":
        return math.pi * size_x * size_y / 4
    if shape == "prism":
        return size_x * size_y / 2
    return size_x * size_y


def world_points(depth: np.ndarray, rows: np.ndarray, cols: np.ndarray, view: View, params: VisionParams,
                 rng: np.random.Generator) -> np.ndarray:
    """(n, 3) world points of the depth buffer's pixels (rows, cols), depth noise and quantisation applied."""
    p = view.proj
    eye_depth = p[2, 3] / ((2.0 * depth[rows, cols] - 1.0) + p[2, 2])
    if params.depth_noise > 0:
        eye_depth = eye_depth + rng.normal(0.0, params.depth_noise, size=eye_depth.shape)
    if params.depth_quantum > 0:
        eye_depth = np.round(eye_depth / params.depth_quantum) * params.depth_quantum
    h, w = depth.shape
    # TinyRenderer samples pixel (row i, column j) at the corner x = j, y = i + 1 of its cell
    # (rows counted from the top): pixel centres (+0.5) put every point half a pixel off (2 mm
    # at 320x240, measured against the truth in tests/perception/test_measured_camera.py).
    x_ndc = 2.0 * cols / w - 1.0
    y_ndc = 1.0 - 2.0 * (rows + 1.0) / h
    eye = np.stack([x_ndc * eye_depth / p[0, 0], y_ndc * eye_depth / p[1, 1], -eye_depth,
                    np.ones_like(eye_depth)], axis=-1)
    return (eye @ np.linalg.inv(view.view).T)[:, :3]


def object_pixels(seg: np.ndarray, markers: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(marker, row, col) of every pixel showing a known marker, grouped by marker (sorted)."""
    ids = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
    rows, cols = np.nonzero(np.isin(ids, markers))
    which = ids[rows, cols]
    order = np.argsort(which, kind="stable")
    return which[order], rows[order], cols[order]


def _hull_centroid(xy: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Area centroid and area of the convex hull of 2-D points (None: fewer than a triangle)."""
    if len(xy) < 3:
        return None
    try:
        hull = ConvexHull(xy)
    except QhullError:
        return None
    v = xy[hull.vertices]
    a, b = v, np.roll(v, -1, axis=0)
    cross = a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]
    area = cross.sum() / 2
    if area <= 0:
        return None
    c = ((a + b) * cross[:, None]).sum(axis=0) / (6 * area)
    return c, float(area)


def _top_face(points: np.ndarray, obj, params: VisionParams) -> dict | None:
    """Centre and visible fraction of one object's top face from its world points."""
    z = points[:, 2]
    top_z = np.quantile(z, 0.98)
    face = points[z >= top_z - (params.top_band + 3 * params.depth_noise)]
    found = _hull_centroid(face[:, :2])
    if found is None:
        return None
    (cx, cy), area = found
    visible = area / top_area(obj.shape, obj.size_x, obj.size_y)
    return dict(x=float(cx), y=float(cy), z=float(np.median(face[:, 2]) - obj.size_z / 2),
                visible=float(min(visible, 1.0)), pixels=int(len(points)))


def measure_view(images: Images, view: View, known: pd.DataFrame, params: VisionParams,
                 rng: np.random.Generator) -> pd.DataFrame:
    """Every known object seen in one view: centre, visible fraction and pixel count (perceived or not)."""
    which, rows, cols = object_pixels(images.seg, known["marker"].to_numpy())
    points = world_points(images.depth, rows, cols, view, params, rng)
    bounds = np.searchsorted(which, known["marker"].to_numpy()), np.searchsorted(which, known["marker"].to_numpy(), "right")
    found_rows = []
    for obj, lo, hi in zip(known.itertuples(index=False), *bounds):
        if hi - lo < 3:
            continue
        found = _top_face(points[lo:hi], obj, params)
        if found is not None:
            found_rows.append(dict(object_id=obj.object_id, **found))
    return pd.DataFrame(found_rows, columns=DETECTION_COLUMNS)


def measure(shots: Sequence[tuple[View, Images]], known: pd.DataFrame, params: VisionParams,
            rng: np.random.Generator) -> pd.DataFrame:
    """The frame the desk cameras give: one row per perceived object (``DETECTION_COLUMNS``).

    ``known``: object_id, marker (its value in the mask), shape, size_x, size_y, size_z. An
    object is perceived when some view shows at least ``min_visible`` of its top face; its
    position is the one of the view that shows most of it."""
    seen = [measure_view(images, view, known, params, rng) for view, images in shots]
    seen = [s for s in seen if len(s)]
    if not seen:
        return pd.DataFrame(columns=DETECTION_COLUMNS)
    all_views = pd.concat(seen, ignore_index=True)
    best = all_views.sort_values(["visible", "pixels"], ascending=False).drop_duplicates("object_id")
    best = best[best["visible"] >= params.min_visible]
    return best.sort_values("object_id").reset_index(drop=True)


def colours(shots: Sequence[tuple[View, Images]], known: pd.DataFrame, min_pixels: int) -> dict[str, tuple[float, float, float]]:
    """Each object's colour from its own visible pixels: median RGB in the view with most of them
    (the mean below ``min_pixels``). An object seen in no view has none (absent from the result)."""
    best: dict[str, tuple[int, tuple[float, float, float]]] = {}
    for _, images in shots:
        seg = np.where(images.seg >= 0, images.seg & ((1 << 24) - 1), -1)
        for obj in known.itertuples(index=False):
            mask = seg == obj.marker
            n = int(mask.sum())
            if n == 0 or (obj.object_id in best and best[obj.object_id][0] >= n):
                continue
            px = images.rgb[mask].astype(float) / 255.0
            c = np.median(px, axis=0) if n >= min_pixels else px.mean(axis=0)
            best[obj.object_id] = (n, tuple(float(v) for v in np.clip(c, 0, 1)))
    return {k: v[1] for k, v in best.items()}
