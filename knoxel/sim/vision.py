"""The measured RGB-D camera: object positions and colours computed from rendered images.

A frame is measured from the desk cameras' images alone (``measure``): the RGB image, the
depth buffer, the segmentation mask (which pixels belong to which object, as a tag or marker
would tell; its values are the objects' ``marker``) and the camera's view and projection
matrices, with the known-objects table (shape, class, extent per marker). Nothing else of
the simulator enters: ``measure`` is a pure function of those inputs and a noise generator.

Position: the centre of the object's top face, fitted to the visible part of it. Every pixel
of the object is back-projected to a world point (depth noise and quantisation applied to its
depth along the camera axis); the points within ``top_band`` of its highest point form its
top (with the upper edges of the side faces the camera sees: those lie on the outline in xy).
Where the whole top is in view, the centre of its outline is what any estimate gives; a top
that is partly hidden (a tower's lower block under the one above, a pallet under the arm or
behind the objects in it) is where estimates differ. The hull centroid of the visible points
moves toward the visible part (1 to 4 cm, measured); so the known footprint is fitted
instead: along each direction (the four sides of a box, turned as the minimum-area rectangle
of the points; sixteen for a cylinder) the outermost visible points are the outline's edge
unless they border a body nearer the camera (an occluder) or the image border, and the centre
follows from the edges found and the known half extents. A prism's centre is the area
centroid of its points' convex hull (the triangle centroid: an equilateral triangle looks the
same turned by 120 degrees, so its bounding box cannot be placed). The height is the median
of the top points' minus half the known height.

Visibility: the area of the convex hull of the top's upward-facing points (normals from the
back-projected points) over the face's known area. Below ``min_visible`` the object
is not perceived in that view (out of view, under another object of a tower, behind the
arm); the view showing most of it is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np
import pandas as pd
from scipy.ndimage import minimum_filter
from scipy.spatial import ConvexHull, QhullError

from knoxel.sim.vision_params import VisionParams

DETECTION_COLUMNS = ["object_id", "x", "y", "z", "visible", "pixels"]


class KnownObject(NamedTuple):
    """One row of the known-objects table (``knoxel.sim.desk_cameras.known_table``)."""

    object_id: str
    marker: int
    shape: str
    instance_of: str
    size_x: float
    size_y: float
    size_z: float


KnownTable = pd.DataFrame | tuple[KnownObject, ...]


def known_objects(known: KnownTable) -> tuple[KnownObject, ...]:
    """The known-objects table as records (a camera converts it once: pandas rows cost ~2 ms a frame)."""
    if isinstance(known, tuple):
        return known
    return tuple(KnownObject(str(r.object_id), int(r.marker), str(r.shape), str(r.instance_of), float(r.size_x),
                             float(r.size_y), float(r.size_z)) for r in known.itertuples(index=False))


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


def eye_depths(depth: np.ndarray, view: View, params: VisionParams, rng: np.random.Generator) -> np.ndarray:
    """(h, w) depth along the camera axis (m) of every pixel of the depth buffer, noise and quantisation applied."""
    p = view.proj
    eye = p[2, 3] / ((2.0 * depth - 1.0) + p[2, 2])
    if params.depth_noise > 0:
        eye = eye + rng.normal(0.0, params.depth_noise, size=eye.shape)
    if params.depth_quantum > 0:
        eye = np.round(eye / params.depth_quantum) * params.depth_quantum
    return eye


def back_project(depths: np.ndarray, rows: np.ndarray, cols: np.ndarray, view: View) -> np.ndarray:
    """(n, 3) world points of the pixels (rows, cols) of the full image at camera-axis ``depths`` (m)."""
    p = view.proj
    # TinyRenderer samples pixel (row i, column j) at the corner x = j, y = i + 1 of its cell
    # (rows counted from the top): pixel centres (+0.5) put every point half a pixel off (2 mm
    # at 320x240, measured against the truth in tests/perception/test_measured_camera.py).
    x_ndc = 2.0 * cols / view.width - 1.0
    y_ndc = 1.0 - 2.0 * (rows + 1.0) / view.height
    ex, ey, ez = x_ndc * depths / p[0, 0], y_ndc * depths / p[1, 1], -depths
    m = np.linalg.inv(view.view)
    # written out rather than a (n, 4) @ (4, 4) product: BLAS threads only cost at this size
    return np.stack([m[k, 0] * ex + m[k, 1] * ey + m[k, 2] * ez + m[k, 3] for k in range(3)], axis=-1)


def world_points(depth: np.ndarray, rows: np.ndarray, cols: np.ndarray, view: View, params: VisionParams,
                 rng: np.random.Generator) -> np.ndarray:
    """(n, 3) world points of the depth buffer's pixels (rows, cols), depth noise and quantisation applied."""
    return back_project(eye_depths(depth, view, params, rng)[rows, cols], rows, cols, view)


def up_facing(world: np.ndarray, rows: np.ndarray, cols: np.ndarray, step: int, min_up: float) -> np.ndarray:
    """Per pixel (rows, cols) of the (h, w, 3) world-point image: whether its surface faces up (the
    normal's vertical component at least ``min_up``). The normal is the cross product of one-sided
    differences ``step`` pixels along a row and a column; of the four sides the most upward one is
    kept, so a pixel at a face's edge takes its normal from the face and not from what lies beyond."""
    h, w = world.shape[:2]
    here = world[rows, cols]
    along = [world[rows, np.clip(cols + dc, 0, w - 1)] - here for dc in (step, -step)]
    down = [world[np.clip(rows + dr, 0, h - 1), cols] - here for dr in (step, -step)]
    best = np.zeros(len(rows))
    for a in along:
        for b in down:
            # a x b, written out (np.cross's generality cost as much as the rest of this function)
            nx = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
            ny = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
            nz = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
            best = np.maximum(best, np.abs(nz) / (np.sqrt(nx * nx + ny * ny + nz * nz) + 1e-12))
    return best >= min_up


def near_occluder(eye: np.ndarray, rows: np.ndarray, cols: np.ndarray, margin: float, reach: int) -> np.ndarray:
    """Per pixel (rows, cols) of ``eye``: whether a pixel within ``reach`` pixels is nearer the camera by more
    than ``margin`` (m), or lies outside the image: an object's outline may go on behind it there, so an
    edge of its visible part found there is not its edge. (An object's own pixels are never that much
    nearer than its top, the only pixels this is asked of.)"""
    nearest = minimum_filter(eye, size=2 * reach + 1, mode="constant", cval=-np.inf)
    return nearest[rows, cols] < eye[rows, cols] - margin


def object_pixels(seg: np.ndarray, markers: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(marker, row, col) of every pixel showing a known marker, grouped by marker (sorted)."""
    ids = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
    rows, cols = np.nonzero(np.isin(ids, markers))
    which = ids[rows, cols]
    order = np.argsort(which, kind="stable")
    return which[order], rows[order], cols[order]


def _hull(xy: np.ndarray) -> np.ndarray | None:
    """Vertices (k, 2) of the convex hull of 2-D points, counter-clockwise (None: fewer than a triangle)."""
    if len(xy) < 3:
        return None
    try:
        return xy[ConvexHull(xy).vertices]
    except QhullError:
        return None


def _polygon_centroid(v: np.ndarray | None) -> tuple[np.ndarray, float] | None:
    """Area centroid and area of a convex polygon given counter-clockwise (None: no area)."""
    if v is None:
        return None
    b = np.concatenate([v[1:], v[:1]])
    cross = v[:, 0] * b[:, 1] - b[:, 0] * v[:, 1]
    area = cross.sum() / 2
    if area <= 0:
        return None
    return ((v + b) * cross[:, None]).sum(axis=0) / (6 * area), float(area)


def _hull_centroid(xy: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Area centroid and area of the convex hull of 2-D points (None: fewer than a triangle)."""
    return _polygon_centroid(_hull(xy))


def _min_area_axes(v: np.ndarray) -> np.ndarray:
    """Unit axes (2, 2) of the minimum-area rectangle around a convex polygon ``v`` (an edge of it is one side)."""
    edges = np.concatenate([v[1:], v[:1]]) - v
    angles = np.unique(np.round(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2), 4))
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (k, 2): one side's direction per candidate
    along, across = v @ u.T, v @ np.stack([-u[:, 1], u[:, 0]], axis=1).T
    best = u[int(np.argmin(np.ptp(along, axis=0) * np.ptp(across, axis=0)))]
    return np.array([best, [-best[1], best[0]]])


def _edges(proj: np.ndarray, hidden: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Per column of ``proj`` (n, k): the outermost value and whether that is the outline's edge: some
    of the points there (within ``tol``) border no occluder."""
    e = proj.max(axis=0)
    at = proj >= e - tol
    return e, (at & ~hidden[:, None]).any(axis=0)


def _fit_box(xy: np.ndarray, hull: np.ndarray, hidden: np.ndarray, half: tuple[float, float],
             tol: float) -> np.ndarray:
    """Centre of a box of known half extents from its visible points (``hull``: theirs): per axis, the
    midpoint of the two edges where both are seen (or neither), else the seen edge less the half extent."""
    axes = _min_area_axes(hull)
    spans = np.ptp(hull @ axes.T, axis=0)
    # which known side lies along which axis: the assignment closer to the visible spans
    if abs(spans[0] - 2 * half[1]) + abs(spans[1] - 2 * half[0]) < abs(spans[0] - 2 * half[0]) + abs(spans[1] - 2 * half[1]):
        half = (half[1], half[0])
    proj = xy @ axes.T
    hi, hi_ok = _edges(proj, hidden, tol)
    lo, lo_ok = _edges(-proj, hidden, tol)
    lo = -lo
    centre = np.zeros(2)
    for k, h in enumerate(half):
        c = (hi[k] + lo[k]) / 2 if hi_ok[k] == lo_ok[k] else (hi[k] - h if hi_ok[k] else lo[k] + h)
        centre += c * axes[k]
    return centre


_DIRECTIONS = np.stack([np.cos(np.arange(16) * (np.pi / 8)), np.sin(np.arange(16) * (np.pi / 8))], axis=1)


def _fit_circle(xy: np.ndarray, hidden: np.ndarray, radius: float, tol: float) -> np.ndarray | None:
    """Centre of a circle of known radius: least squares over the directions whose outermost visible
    points are its edge (d . c = edge - r); None when those do not fix both coordinates."""
    e, ok = _edges(xy @ _DIRECTIONS.T, hidden, tol)
    if ok.sum() < 2:
        return None
    a = _DIRECTIONS[ok]
    if np.linalg.matrix_rank(a, tol=0.3) < 2:
        return None
    return np.linalg.lstsq(a, e[ok] - radius, rcond=None)[0]


def _quantile(z: np.ndarray, q: float) -> float:
    """``np.quantile(z, q)`` (linear) by a partial sort: the whole sort cost more than the rest of a fit."""
    pos = q * (len(z) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(z) - 1)
    part = np.partition(z, [lo, hi])
    a, b, t = part[lo], part[hi], pos - lo
    # numpy's own interpolation, to the last bit
    return float(b - (b - a) * (1 - t) if t >= 0.5 else a + (b - a) * t)


def _top_face(points: np.ndarray, hidden: np.ndarray, up: np.ndarray, obj: KnownObject,
              params: VisionParams) -> dict | None:
    """Centre and visible fraction of one object's top face from its world points (``hidden``: per
    point, whether it borders an occluder; ``up``: whether its surface faces up)."""
    z = points[:, 2]
    top_z = _quantile(z, 0.98)
    on_top = z >= top_z - (params.top_band + 3 * params.depth_noise)
    face, face_hidden = points[on_top], hidden[on_top]
    xy = face[:, :2]
    # the visible part of the top: the upward-facing points of the band (the upper edges of the side
    # faces are in the band too; a tower's lower block shows nothing else)
    seen = _hull_centroid(xy[up[on_top]])
    hull = _hull(xy)
    found = _polygon_centroid(hull)
    if found is None or seen is None:
        return None
    centre, area = found[0], seen[1]
    if obj.shape in ("cube", "pallet"):
        centre = _fit_box(xy, hull, face_hidden, (obj.size_x / 2, obj.size_y / 2), params.edge_tolerance)
    elif obj.shape == "cylinder":
        fitted = _fit_circle(xy, face_hidden, obj.size_x / 2, params.edge_tolerance)
        centre = centre if fitted is None else fitted
    visible = area / top_area(obj.shape, obj.size_x, obj.size_y)
    return dict(object_id=obj.object_id, x=float(centre[0]), y=float(centre[1]),
                z=float(np.median(face[:, 2]) - obj.size_z / 2), visible=float(min(visible, 1.0)),
                pixels=int(len(points)))


def view_detections(images: Images, view: View, known: KnownTable, params: VisionParams,
                    rng: np.random.Generator) -> list[dict]:
    """Every known object seen in one view: centre, visible fraction and pixel count (perceived or not),
    as ``DETECTION_COLUMNS`` records."""
    objects = known_objects(known)
    markers = np.array([o.marker for o in objects], dtype=np.int64)
    which, rows, cols = object_pixels(images.seg, markers)
    if len(rows) < 3:
        return []
    # only the window around the objects' pixels is back-projected (normals and occluders look a few pixels out)
    h, w = images.depth.shape
    pad = max(params.normal_step, params.occluder_reach)
    r0, c0 = max(int(rows.min()) - pad, 0), max(int(cols.min()) - pad, 0)
    r1, c1 = min(int(rows.max()) + pad + 1, h), min(int(cols.max()) + pad + 1, w)
    # (an object's pixel is at least ``pad`` from the window's edge unless the image ends there, so the
    # occluder filter's "outside" is the image's)
    eye = eye_depths(images.depth[r0:r1, c0:c1], view, params, rng)
    grid_r, grid_c = np.divmod(np.arange(eye.size), eye.shape[1])
    world = back_project(eye.ravel(), grid_r + r0, grid_c + c0, view).reshape(*eye.shape, 3)
    lr, lc = rows - r0, cols - c0
    points = world[lr, lc]
    up = up_facing(world, lr, lc, params.normal_step, params.min_up)
    hidden = near_occluder(eye, lr, lc, params.occluder_margin, params.occluder_reach)
    lows, highs = np.searchsorted(which, markers), np.searchsorted(which, markers, "right")
    found = (_top_face(points[lo:hi], hidden[lo:hi], up[lo:hi], obj, params)
             for obj, lo, hi in zip(objects, lows, highs) if hi - lo >= 3)
    return [f for f in found if f is not None]


def measure_view(images: Images, view: View, known: KnownTable, params: VisionParams,
                 rng: np.random.Generator) -> pd.DataFrame:
    """``view_detections`` as a table (``DETECTION_COLUMNS``)."""
    return pd.DataFrame(view_detections(images, view, known, params, rng), columns=DETECTION_COLUMNS)


def measure(shots: Sequence[tuple[View, Images]], known: KnownTable, params: VisionParams,
            rng: np.random.Generator) -> pd.DataFrame:
    """The frame the desk cameras give: one row per perceived object (``DETECTION_COLUMNS``).

    ``known``: object_id, marker (its value in the mask), shape, size_x, size_y, size_z. An
    object is perceived when some view shows at least ``min_visible`` of its top face; its
    position is the one of the view that shows most of it (the most pixels, then the first view,
    breaking ties)."""
    return pd.DataFrame(perceived(shots, known, params, rng), columns=DETECTION_COLUMNS)


def perceived(shots: Sequence[tuple[View, Images]], known: KnownTable, params: VisionParams,
              rng: np.random.Generator) -> list[dict]:
    """``measure``'s rows as ``DETECTION_COLUMNS`` records, by object id (filming a recording makes
    hundreds of frames: a table each cost as much as a fifth of measuring them)."""
    objects = known_objects(known)
    best: dict[str, dict] = {}
    for view, images in shots:
        for d in view_detections(images, view, objects, params, rng):
            b = best.get(d["object_id"])
            if b is None or (d["visible"], d["pixels"]) > (b["visible"], b["pixels"]):
                best[d["object_id"]] = d
    return sorted((d for d in best.values() if d["visible"] >= params.min_visible), key=lambda d: d["object_id"])


def colours(shots: Sequence[tuple[View, Images]], known: KnownTable, min_pixels: int) -> dict[str, tuple[float, float, float]]:
    """Each object's colour from its own visible pixels: median RGB in the view with most of them
    (the mean below ``min_pixels``). An object seen in no view has none (absent from the result)."""
    objects = known_objects(known)
    best: dict[str, tuple[int, tuple[float, float, float]]] = {}
    for _, images in shots:
        seg = np.where(images.seg >= 0, images.seg & ((1 << 24) - 1), -1)
        for obj in objects:
            mask = seg == obj.marker
            n = int(mask.sum())
            if n == 0 or (obj.object_id in best and best[obj.object_id][0] >= n):
                continue
            px = images.rgb[mask].astype(float) / 255.0
            c = np.median(px, axis=0) if n >= min_pixels else px.mean(axis=0)
            best[obj.object_id] = (n, tuple(float(v) for v in np.clip(c, 0, 1)))
    return {k: v[1] for k, v in best.items()}
