"""The desk cameras of a live ``World``: render RGB-D images (with an exact render cache) and measure.

The simulator's side of the camera: it renders what the cameras see (pybullet's TinyRenderer,
no display) and hands the images, masks and matrices to ``knoxel.sim.vision.measure``, which
computes the frame from them and the known-objects table alone.

The cache: a desk camera is rendered again only when what its objects' pixels depend on
changed: an object in its view moved (compared by base pose to ``STATE_RESOLUTION``), or
another body (the robot) moved while one of its links' bounding boxes overlaps an object's in
the image, or such a body came into or left that overlap. The renderer is deterministic and
casts no shadows, so the objects' pixels of a cached image (all the measurement and the
colours read) are those a render would give to that resolution; the robot's own pixels in
it may be stale. Depth noise is drawn afresh for each frame.

The desks are left out of a render (drawn transparent, which TinyRenderer skips) while every
object lies wholly above the desk tops: the cameras are above them too, so no line of sight to
an object passes through a desk, no object's pixel depends on one, and a desk covered half of
each image (the renderer's cost is per pixel a body covers: 17 ms a frame with them, 8 without).
An object that fell below a desk top is hidden by the desks as any camera would have it.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from knoxel.sim._quiet import pybullet as p
from knoxel.sim.vision import Images, View, colours, known_objects, measure, perceived
from knoxel.sim.vision_params import VisionParams
from knoxel.sim.world import DESK_RGBA, World


STATE_RESOLUTION = 1e-4  # m, and rad or quaternion units: the render cache's comparison step
# m: how far a resting object's box may reach below the desk top it stands on: its contact's
# penetration and its box's margin (a prism's mesh: 2.0 mm). Its top, all the measurement reads,
# is centimetres above; what a desk could hide is a strip at the foot of its sides.
DESK_CONTACT = 0.005


def known_table(world: World) -> pd.DataFrame:
    """The known-objects table: id, marker (its value in the segmentation mask), shape, class, extent."""
    rows = [dict(object_id=oid, marker=o.body, shape=o.spec.shape, instance_of=o.spec.instance_of,
                 size_x=o.extent[0], size_y=o.extent[1], size_z=o.extent[2]) for oid, o in world.objects.items()]
    return pd.DataFrame(rows, columns=["object_id", "marker", "shape", "instance_of", "size_x", "size_y", "size_z"])


class DeskCameras:
    """Every desk camera of ``world`` at ``params``' image size; ``shots()`` renders (or reuses) them."""

    def __init__(self, world: World, params: VisionParams | None = None, whole: bool = False):
        """``whole``: draw the desks in every render (images for people to look at, ``knoxel view``)."""
        self.world = world
        self.params = params or VisionParams()
        self.whole = whole
        self.views = {d: world.desk_view(d, self.params.width, self.params.height) for d in world.desks}
        self.known = known_table(world)
        self._objects = known_objects(self.known)
        self._markers = {o.marker for o in self._objects}
        self._cache: dict[str, tuple[tuple, Images]] = {}
        self.renders = 0
        self.render_seconds = 0.0
        self.frames = 0
        bodies = range(p.getNumBodies(physicsClientId=world.client))
        static = {world.floor, *world.desk_bodies.values()}
        self._bodies = [p.getBodyUniqueId(i, physicsClientId=world.client) for i in bodies]
        self._bodies = [b for b in self._bodies if b not in static]

    def _state(self, body: int) -> tuple:
        cid = self.world.client
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        n = p.getNumJoints(body, physicsClientId=cid)
        joints = tuple(s[0] for s in p.getJointStates(body, range(n), physicsClientId=cid)) if n else ()
        # a held pose still drifts by ~1e-6 under the joint motors and the solver; a change below
        # STATE_RESOLUTION (0.1 mm at ~1 m from the camera: a fortieth of a pixel) re-renders nothing
        return (body, *np.round(np.array([*pos, *orn, *joints]) / STATE_RESOLUTION).astype(np.int64).tolist())

    def _boxes(self, body: int) -> np.ndarray:
        """(k, 8, 4) homogeneous corners of the world bounding boxes of the body's links."""
        cid = self.world.client
        boxes = np.array([p.getAABB(body, link, physicsClientId=cid)
                          for link in range(-1, p.getNumJoints(body, physicsClientId=cid))])  # (k, 2, 3)
        pick = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])  # (8, 3): lo or hi per axis
        corners = boxes[:, pick, [0, 1, 2]]  # (k, 8, 3)
        return np.concatenate([corners, np.ones((*corners.shape[:2], 1))], axis=2)

    @staticmethod
    def _rects(corners: np.ndarray, view: View) -> np.ndarray:
        """Image rectangles (NDC x0, y0, x1, y1) of the boxes (``_boxes``) that reach into the image."""
        clip = corners @ (view.proj @ view.view).T  # (k, 8, 4)
        behind = (clip[:, :, 3] <= 1e-6).any(axis=1)
        ndc = clip[:, :, :2] / np.where(behind[:, None, None], 1.0, clip[:, :, 3:4])
        r = np.concatenate([ndc.min(axis=1), ndc.max(axis=1)], axis=1)
        r[behind] = [-np.inf, -np.inf, np.inf, np.inf]  # behind the camera: be safe
        return r[behind | ((r[:, 2:] >= -1).all(axis=1) & (r[:, :2] <= 1).all(axis=1))]

    def _key(self, view: View, states: dict[int, tuple], boxes: dict[int, np.ndarray]) -> tuple:
        """What the measured pixels of this view depend on: the objects in it, and any other body
        (the robot) only while one of its links overlaps an object in the image: elsewhere it
        covers no object's pixel (the renderer casts no shadows)."""
        rects = {b: self._rects(boxes[b], view) for b in self._bodies}
        seen = np.concatenate([rects[b] for b in self._bodies if b in self._markers] or [np.zeros((0, 4))])

        def overlaps(r: np.ndarray) -> bool:
            return bool(((r[:, None, 0] <= seen[None, :, 2]) & (seen[None, :, 0] <= r[:, None, 2])
                         & (r[:, None, 1] <= seen[None, :, 3]) & (seen[None, :, 1] <= r[:, None, 3])).any())

        return tuple(states[b] for b in self._bodies
                     if len(rects[b]) and (b in self._markers or overlaps(rects[b])))

    def _render(self, view: View) -> Images:
        t0 = time.perf_counter()
        w, h, rgb, depth, seg = p.getCameraImage(
            view.width, view.height, view.view.T.ravel().tolist(), view.proj.T.ravel().tolist(),
            renderer=p.ER_TINY_RENDERER, lightDirection=[0.4, -0.6, 1.0], physicsClientId=self.world.client)
        self.render_seconds += time.perf_counter() - t0
        self.renders += 1
        return Images(rgb=np.asarray(rgb, dtype=np.uint8).reshape(h, w, 4)[:, :, :3],
                      depth=np.asarray(depth, dtype=float).reshape(h, w), seg=np.asarray(seg).reshape(h, w))

    def shots(self) -> list[tuple[View, Images]]:
        """Each desk camera's (view, images) now."""
        if self.world.robot is not None:
            self.world.robot.sync()  # the camera sees the robot where it is
        states = {b: self._state(b) for b in self._bodies} if self.params.cache else {}
        boxes = {b: self._boxes(b) for b in self._bodies} if self.params.cache else {}
        out, hidden = [], None
        for desk, view in self.views.items():
            key = self._key(view, states, boxes) if self.params.cache else None
            cached = self._cache.get(desk)
            if cached is not None and key is not None and cached[0] == key:
                images = cached[1]
            else:
                if hidden is None:
                    hidden = not self.whole and self._show_desks(not self._above_desks())
                images = self._render(view)
                if key is not None:
                    self._cache[desk] = (key, images)
            out.append((view, images))
        if hidden:
            self._show_desks(True)
        self.frames += 1
        return out

    def _above_desks(self) -> bool:
        """Whether every object lies wholly above the desk tops (but for where it stands on one)."""
        cid, top = self.world.client, self.world.desk_top - DESK_CONTACT
        return all(p.getAABB(o.body, physicsClientId=cid)[0][2] >= top for o in self.world.objects.values())

    def _show_desks(self, show: bool) -> bool:
        """Draw the desks or leave them out of the renders; whether they are left out."""
        rgba = DESK_RGBA if show else (*DESK_RGBA[:3], 0.0)
        for body in self.world.desk_bodies.values():
            p.changeVisualShape(body, -1, rgbaColor=rgba, physicsClientId=self.world.client)
        return not show

    def frame(self, rng: np.random.Generator) -> pd.DataFrame:
        """The objects perceived now (``knoxel.sim.vision.DETECTION_COLUMNS``)."""
        return measure(self.shots(), self._objects, self.params, rng)

    def perceived(self, rng: np.random.Generator) -> list[dict]:
        """``frame`` as records (``knoxel.sim.vision.perceived``)."""
        return perceived(self.shots(), self._objects, self.params, rng)

    def colours(self) -> dict[str, tuple[float, float, float]]:
        """Colours of the objects visible now, from their own pixels (unseen ones are absent)."""
        return colours(self.shots(), self._objects, self.params.min_colour_pixels)
