"""The simulated world: workdesks and objects as pybullet rigid bodies (DIRECT mode).

Every ``World`` owns its own physics client, so several worlds can live in one process.
Object poses are reported at the object's *centre*: the centre of its axis-aligned outer
extent (``SceneObject.extent``) in its own frame, which is also its body frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np
import pandas as pd
from knoxel.sim._quiet import pybullet as p  # not `import pybullet`: its banner would precede the CLI's one-line errors
import pybullet_data

from knoxel.scenario import Desk, SceneObject
from knoxel.sim.params import SimParams
from knoxel.sim.rest import UNSIMULATED, Mode, RestGuard

# collision groups: desks/floor, objects, robot
GROUP_STATIC, GROUP_OBJECT, GROUP_ROBOT = 1, 2, 4

POSE_COLUMNS = ("x", "y", "z", "qx", "qy", "qz", "qw")
STATE_COLUMNS = ["demo", "frame", "time", "body", *POSE_COLUMNS, "joints"]

DESK_RGBA = (0.62, 0.48, 0.33, 1.0)


@dataclass
class SimObject:
    """An object of the world: its scenario description and its pybullet body."""

    spec: SceneObject
    body: int
    start_desk: str
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)  # centre of mass in the body (centre) frame

    @property
    def id(self) -> str:
        return self.spec.id

    @property
    def extent(self) -> tuple[float, float, float]:
        return self.spec.extent

    @property
    def half_height(self) -> float:
        return self.spec.extent[2] / 2


@dataclass
class Pose:
    """An object's centre (m, world frame), yaw (rad) and linear/angular speed."""

    x: float
    y: float
    z: float
    yaw: float
    speed: float = 0.0
    spin: float = 0.0

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass
class _Recording:
    fps: float
    t0: float
    next_t: float
    frame: int = 0
    rows: list = field(default_factory=list)
    bodies: bool = False  # also every movable body's full state (for the camera stage's re-render)
    states: list = field(default_factory=list)


def pallet_layout(extent: tuple[float, float, float], capacity: int, wall: float) -> list[tuple[float, float]]:
    """Slot centres of a pallet in its own frame: the grid of ``capacity`` cells with the largest cells."""
    ix, iy = extent[0] - 2 * wall, extent[1] - 2 * wall
    best = None
    for nc in range(1, capacity + 1):
        nr = math.ceil(capacity / nc)
        cell = min(ix / nc, iy / nr)
        if best is None or cell > best[0] + 1e-12:
            best = (cell, nc, nr)
    _, nc, nr = best
    slots = []
    for r in range(nr):
        for c in range(nc):
            if len(slots) < capacity:
                slots.append((-ix / 2 + ix / nc * (c + 0.5), iy / 2 - iy / nr * (r + 0.5)))
    return slots


def _prism_mesh(s: float) -> tuple[list, list, list]:
    """Vertices, indices and normals of an upright equilateral prism, centred on its bbox centre.

    Every face has its own vertices so that flat shading renders correctly.
    """
    h = s * math.sqrt(3) / 2
    tri = [(-s / 2, -h / 2), (s / 2, -h / 2), (0.0, h / 2)]
    lo, hi = -s / 2, s / 2
    verts, idx, norms = [], [], []

    def face(points, normal):
        base = len(verts)
        verts.extend(points)
        norms.extend([normal] * len(points))
        for k in range(1, len(points) - 1):
            idx.extend([base, base + k, base + k + 1])

    face([(x, y, hi) for x, y in tri], (0, 0, 1))
    face([(x, y, lo) for x, y in reversed(tri)], (0, 0, -1))
    for a, b in zip(tri, tri[1:] + tri[:1]):
        nx, ny = b[1] - a[1], -(b[0] - a[0])
        n = math.hypot(nx, ny)
        face([(a[0], a[1], lo), (b[0], b[1], lo), (b[0], b[1], hi), (a[0], a[1], hi)], (nx / n, ny / n, 0))
    return verts, idx, norms


def _segment_hits_rect(a, b, lo, hi) -> bool:
    """Whether segment a-b meets the open axis-aligned rectangle (lo, hi) (Liang-Barsky)."""
    t0, t1 = 0.0, 1.0
    d = (b[0] - a[0], b[1] - a[1])
    for k in range(2):
        for pk, qk in ((-d[k], a[k] - lo[k]), (d[k], hi[k] - a[k])):
            if abs(pk) < 1e-12:
                if qk <= 0:
                    return False
            else:
                t = qk / pk
                if pk < 0:
                    t0 = max(t0, t)
                else:
                    t1 = min(t1, t)
                if t0 >= t1:
                    return False
    return True


class World:
    """Desks and objects in their own pybullet physics client.

    Use as a context manager, or call ``close()``. ``step()`` advances the physics and samples
    object poses for any active recording (``start_recording``).
    """

    def __init__(self, desks: Iterable[Desk], params: SimParams | None = None, seed: int = 0):
        self.params = params or SimParams()
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.client = p.connect(p.DIRECT)
        self.time = 0.0
        self.steps = 0
        self.desks: dict[str, Desk] = {d.id: d for d in desks}
        self.objects: dict[str, SimObject] = {}
        self._by_body: dict[int, str] = {}
        self._recording: _Recording | None = None
        self._state_log: _Recording | None = None  # body states only, beside any recording (start_state_log)
        self._movable: tuple[int, list] | None = None  # (bodies in pybullet, [(name, body, joint indices)])
        self.robot = None  # set by knoxel.sim.robot.Robot
        self.rest = RestGuard(self)
        cid = self.client
        pr = self.params
        p.setTimeStep(1.0 / pr.physics_hz, physicsClientId=cid)
        p.setGravity(0, 0, -pr.gravity, physicsClientId=cid)
        p.setPhysicsEngineParameter(numSolverIterations=pr.solver_iterations, deterministicOverlappingPairs=1,
                                    physicsClientId=cid)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
        floor_c = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        # The floor is drawn fully transparent, which TinyRenderer skips: it lies below every object, so
        # it hides none and no object's pixel depends on it, while the renderer's cost is per pixel a
        # body covers and the floor covered half of every desk camera's image (a frame took 32 ms with
        # it, 13 ms without). (A body with no visual shape is drawn from its collision shape instead.)
        floor_v = p.createVisualShape(p.GEOM_BOX, halfExtents=[15, 15, 0.001], visualFramePosition=[0, 0, -0.001],
                                      rgbaColor=(0.55, 0.55, 0.55, 0.0), physicsClientId=cid)
        self.floor = p.createMultiBody(0, floor_c, floor_v, physicsClientId=cid)
        self._static_filter(self.floor)
        self.desk_bodies = {d.id: self._make_desk(d) for d in self.desks.values()}

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        if self.client is not None and self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = None

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):  # a safety net; close() is the contract
        try:
            self.close()
        except Exception:
            pass

    # ------------------------------------------------------------------ building
    @property
    def desk_top(self) -> float:
        return self.params.desk_height

    def _static_filter(self, body: int) -> None:
        p.setCollisionFilterGroupMask(body, -1, GROUP_STATIC, GROUP_OBJECT, physicsClientId=self.client)

    def _make_desk(self, desk: Desk) -> int:
        cid, pr = self.client, self.params
        sx, sy = desk.size
        t = pr.desk_thickness
        leg, lh = 0.05, pr.desk_height - t
        halves = [[sx / 2, sy / 2, t / 2]]
        pos = [[0, 0, 0]]
        for ex in (-1, 1):
            for ey in (-1, 1):
                halves.append([leg / 2, leg / 2, lh / 2])
                pos.append([ex * (sx / 2 - leg), ey * (sy / 2 - leg), -t / 2 - lh / 2])
        n = len(halves)
        col = p.createCollisionShapeArray([p.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=pos,
                                          physicsClientId=cid)
        vis = p.createVisualShapeArray([p.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=pos,
                                       rgbaColors=[DESK_RGBA] * n, physicsClientId=cid)
        body = p.createMultiBody(0, col, vis, basePosition=[desk.xy[0], desk.xy[1], pr.desk_height - t / 2],
                                 physicsClientId=cid)
        p.changeDynamics(body, -1, lateralFriction=pr.friction, physicsClientId=cid)
        self._static_filter(body)
        return body

    def add_object(self, spec: SceneObject, desk_id: str) -> SimObject:
        """Create ``spec`` as a rigid body resting on desk ``desk_id`` at its desk-relative xy."""
        cid, pr = self.client, self.params
        desk = self.desks[desk_id]
        ex, ey, ez = spec.extent
        rgba = [*spec.rgb, 1.0]
        com = [0.0, 0.0, 0.0]
        if spec.shape == "cube":
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[ex / 2, ey / 2, ez / 2], physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[ex / 2, ey / 2, ez / 2], rgbaColor=rgba,
                                      physicsClientId=cid)
            mass = pr.object_density * ex * ey * ez
        elif spec.shape == "cylinder":
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=ex / 2, height=ez, physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=ex / 2, length=ez, rgbaColor=rgba,
                                      physicsClientId=cid)
            mass = pr.object_density * math.pi * (ex / 2) ** 2 * ez
        elif spec.shape == "prism":
            s = float(spec.size)
            verts, idx, norms = _prism_mesh(s)
            col = p.createCollisionShape(p.GEOM_MESH, vertices=verts, physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_MESH, vertices=verts, indices=idx, normals=norms, rgbaColor=rgba,
                                      physicsClientId=cid)
            mass = pr.object_density * (math.sqrt(3) / 4 * s * s) * s
            com = [0.0, -ey / 2 + ey / 3, 0.0]  # centroid of the triangle, relative to the bbox centre
        elif spec.shape == "pallet":
            w = pr.pallet_wall
            halves = [[ex / 2, ey / 2, w / 2],
                      [w / 2, ey / 2, ez / 2], [w / 2, ey / 2, ez / 2],
                      [ex / 2 - w, w / 2, ez / 2], [ex / 2 - w, w / 2, ez / 2]]
            pos = [[0, 0, -ez / 2 + w / 2],
                   [-ex / 2 + w / 2, 0, 0], [ex / 2 - w / 2, 0, 0],
                   [0, -ey / 2 + w / 2, 0], [0, ey / 2 - w / 2, 0]]
            col = p.createCollisionShapeArray([p.GEOM_BOX] * 5, halfExtents=halves, collisionFramePositions=pos,
                                              physicsClientId=cid)
            vis = p.createVisualShapeArray([p.GEOM_BOX] * 5, halfExtents=halves, visualFramePositions=pos,
                                           rgbaColors=[rgba] * 5, physicsClientId=cid)
            mass = pr.pallet_mass
            com = [0.0, 0.0, -ez / 2 + w]  # the floor plate carries most of the mass
        else:  # pragma: no cover - the scenario model forbids it
            raise ValueError(f"unknown shape {spec.shape!r}")
        x = desk.xy[0] + spec.xy[0]
        y = desk.xy[1] + spec.xy[1]
        z = pr.desk_height + ez / 2
        body = p.createMultiBody(mass, col, vis, basePosition=[x, y, z],
                                 baseOrientation=p.getQuaternionFromEuler([0, 0, spec.yaw]),
                                 baseInertialFramePosition=com, physicsClientId=cid)
        p.changeDynamics(body, -1, lateralFriction=pr.friction, spinningFriction=0.001, rollingFriction=0.0001,
                         restitution=0.0, linearDamping=0.04, angularDamping=0.04, physicsClientId=cid)
        mask = GROUP_STATIC | GROUP_OBJECT | GROUP_ROBOT
        p.setCollisionFilterGroupMask(body, -1, GROUP_OBJECT, mask, physicsClientId=cid)
        if spec.shape == "prism":
            p.changeDynamics(body, -1, collisionMargin=0.0005, physicsClientId=cid)
        obj = SimObject(spec=spec, body=body, start_desk=desk_id, com=tuple(com))
        self.objects[spec.id] = obj
        self._by_body[body] = spec.id
        return obj

    # ------------------------------------------------------------------ time
    @property
    def dt(self) -> float:
        return 1.0 / self.params.physics_hz

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps, sampling poses for an active recording.

        A step where every object rests clear of the robot solves no contact of theirs
        (``knoxel.sim.rest``); the clock and the recording advance the same. A body moved or
        pushed from outside the physics needs ``self.rest.forget()`` (``settle`` does it)."""
        for _ in range(n):
            mode = self.rest.mode()
            if self.robot is not None:
                self.robot.ride(mode is Mode.RIDE)
            if mode not in UNSIMULATED:
                if self.robot is not None:
                    self.robot.sync()
                p.stepSimulation(physicsClientId=self.client)
            self.rest.after_step(mode)
            self.steps += 1
            self.time = self.steps * self.dt
            rec = self._recording
            if rec is not None and self.time >= rec.next_t - 1e-9:
                self._sample(rec)
            log = self._state_log
            if log is not None and self.time >= log.next_t - 1e-9:
                self._log_states(log)

    def wait(self, seconds: float) -> None:
        self.step(max(0, int(round(seconds * self.params.physics_hz))))

    def settle(self, max_time: float = 5.0, still_for: float = 0.2, ids: Iterable[str] | None = None) -> bool:
        """Step until the objects (all, or ``ids``) have been at rest for ``still_for`` s.

        Every object is simulated from the start (``RestGuard.forget``): a settle follows
        objects put in place from outside the physics."""
        self.rest.forget()
        ids = list(ids) if ids is not None else list(self.objects)
        need = max(1, int(still_for * self.params.physics_hz))
        still, t_end = 0, self.time + max_time
        while self.time < t_end:
            self.step()
            still = still + 1 if all(self.is_still(i) for i in ids) else 0
            if still >= need:
                return True
        return False

    # ------------------------------------------------------------------ poses
    def pose(self, obj_id: str) -> Pose:
        """The object's centre (not its centre of mass), yaw and speeds."""
        o = self.objects[obj_id]
        self._fresh(obj_id)
        pos, orn = p.getBasePositionAndOrientation(o.body, physicsClientId=self.client)
        lin, ang = p.getBaseVelocity(o.body, physicsClientId=self.client)
        if o.com != (0.0, 0.0, 0.0):
            pos, _ = p.multiplyTransforms(pos, orn, [-c for c in o.com], [0, 0, 0, 1])
        yaw = p.getEulerFromQuaternion(orn)[2]
        return Pose(pos[0], pos[1], pos[2], yaw, float(np.linalg.norm(lin)), float(np.linalg.norm(ang)))

    def tilt(self, obj_id: str) -> float:
        """Angle between the object's z axis and world z (rad)."""
        self._fresh(obj_id)
        _, orn = p.getBasePositionAndOrientation(self.objects[obj_id].body, physicsClientId=self.client)
        m = p.getMatrixFromQuaternion(orn)
        return math.acos(max(-1.0, min(1.0, m[8])))

    def _fresh(self, obj_id: str) -> None:
        """A load riding in the hand (``knoxel.sim.rest``, RIDE) is where the hand is once the
        robot's last commanded state is written."""
        r = self.robot
        if r is not None and r.gripper.riding and r.gripper.held.obj == obj_id:
            r.sync()

    def is_still(self, obj_id: str) -> bool:
        ps = self.pose(obj_id)
        ext = max(self.objects[obj_id].extent)
        return ps.speed < self.params.settle_speed and ps.spin * ext / 2 < self.params.settle_speed

    def poses(self) -> dict[str, Pose]:
        return {i: self.pose(i) for i in self.objects}

    def start_recording(self, fps: float, bodies: bool = False) -> None:
        """Sample every object's true pose at ``fps`` Hz of sim time from now (frame 0 = now).

        ``bodies``: also record every movable body's base pose and joint positions (the robot's
        too), returned by ``stop_recording`` in ``self.recorded_states`` (schemas.BodyStates)."""
        rec = _Recording(fps=fps, t0=self.time, next_t=self.time, bodies=bodies)
        self._recording = rec
        self._sample(rec)

    def stop_recording(self, demo: int = 0) -> pd.DataFrame:
        """End the recording; return it as a schemas.TruePoses table."""
        rec, self._recording = self._recording, None
        cols = ["demo", "frame", "time", "object_id", "x", "y", "z", "yaw"]
        self.recorded_states = _states_frame(rec.states if rec is not None else [])
        self.recorded_states.insert(0, "demo", demo)
        if rec is None:
            return pd.DataFrame(columns=cols)
        df = pd.DataFrame(rec.rows, columns=cols[1:])
        df.insert(0, "demo", demo)
        return df

    def start_state_log(self, fps: float) -> None:
        """Record every movable body's state at ``fps`` Hz of sim time from now, independently of
        ``start_recording`` (the learning robot's looks record frames of their own meanwhile)."""
        self._state_log = _Recording(fps=fps, t0=self.time, next_t=self.time, bodies=True)
        self._log_states(self._state_log)

    def stop_state_log(self) -> pd.DataFrame:
        """End the state log; schemas.ReproductionStates rows."""
        log, self._state_log = self._state_log, None
        return _states_frame(log.states if log is not None else [])

    def _log_states(self, log: _Recording) -> None:
        t = round(self.time - log.t0, 9)
        log.states.extend((log.frame, t, *state) for state in self.body_states())
        log.frame += 1
        log.next_t = log.t0 + log.frame / log.fps

    def _sample(self, rec: _Recording) -> None:
        t = round(self.time - rec.t0, 9)
        for oid in self.objects:
            ps = self.pose(oid)
            rec.rows.append((rec.frame, t, oid, ps.x, ps.y, ps.z, ps.yaw))
        if rec.bodies:
            rec.states.extend((rec.frame, t, *state) for state in self.body_states())
        rec.frame += 1
        rec.next_t = rec.t0 + rec.frame / rec.fps

    def movable_bodies(self) -> dict[str, int]:
        """Every body that can move, by name: the objects by id, every other non-static body (the
        robot's base, arm, ...) as ``robot<k>`` in creation order, the same in a world built alike."""
        named = {oid: o.body for oid, o in self.objects.items()}
        static = {self.floor, *self.desk_bodies.values(), *named.values()}
        others = sorted(p.getBodyUniqueId(i, physicsClientId=self.client)
                        for i in range(p.getNumBodies(physicsClientId=self.client)))
        named.update({f"robot{k}": b for k, b in enumerate(b for b in others if b not in static)})
        return named

    def body_states(self) -> list[tuple]:
        """(name, x, y, z, qx, qy, qz, qw, joint positions) of every movable body, as pybullet has it now.

        All tuples: a recording keeps ~10^5 of them, and a tuple of numbers and strings is dropped
        from the garbage collector's lists, while a list is traversed by every full collection
        (with the modules' objects, they took up to 13 % of a stage); ``_states_frame`` makes the
        joints lists again."""
        cid = self.client
        if self.robot is not None:
            self.robot.sync()
        n_bodies = p.getNumBodies(physicsClientId=cid)
        if self._movable is None or self._movable[0] != n_bodies:  # a body was added or removed since
            self._movable = (n_bodies, [(name, body, range(p.getNumJoints(body, physicsClientId=cid)))
                                        for name, body in self.movable_bodies().items()])
        out = []
        for name, body, joints in self._movable[1]:
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
            q = tuple(float(s[0]) for s in p.getJointStates(body, joints, physicsClientId=cid)) if len(joints) else ()
            out.append((name, *pos, *orn, q))
        return out

    def set_body_states(self, states: pd.DataFrame) -> None:
        """Put every named body in a recorded state (``body_states`` rows) without stepping the physics."""
        self.set_body_state_rows(states["body"].tolist(), states[list(POSE_COLUMNS)].to_numpy(float).tolist(),
                                 states["joints"].tolist())

    def set_body_state_rows(self, names: Sequence[str], poses: Sequence[Sequence[float]],
                            joints: Sequence[Sequence[float]]) -> None:
        """``set_body_states`` on the columns taken apart: body names, poses (``POSE_COLUMNS``) and joint
        positions (a camera filming a recording takes the table apart once, not once a frame)."""
        cid, bodies = self.client, self.movable_bodies()
        for name, pose, positions in zip(names, poses, joints):
            body = bodies[name]
            p.resetBasePositionAndOrientation(body, pose[:3], pose[3:], physicsClientId=cid)
            for j, q in enumerate(positions):
                p.resetJointState(body, j, float(q), physicsClientId=cid)

    # ------------------------------------------------------------------ geometry
    def desk_rect(self, desk_id: str, grow: float = 0.0) -> tuple[tuple[float, float], tuple[float, float]]:
        d = self.desks[desk_id]
        return ((d.xy[0] - d.size[0] / 2 - grow, d.xy[1] - d.size[1] / 2 - grow),
                (d.xy[0] + d.size[0] / 2 + grow, d.xy[1] + d.size[1] / 2 + grow))

    def desk_at(self, xy) -> str | None:
        """The desk whose top footprint contains world ``xy``; None if none does."""
        for did in self.desks:
            lo, hi = self.desk_rect(did)
            if lo[0] <= xy[0] <= hi[0] and lo[1] <= xy[1] <= hi[1]:
                return did
        return None

    def nearest_desk(self, xy) -> str:
        return min(self.desks, key=lambda d: math.dist(self.desks[d].xy, xy))

    def object_desk(self, obj_id: str) -> str:
        ps = self.pose(obj_id)
        return self.desk_at((ps.x, ps.y)) or self.nearest_desk((ps.x, ps.y))

    def path_clear(self, a, b, grow: float) -> bool:
        """Whether the straight base path a-b keeps ``grow`` away from every desk footprint."""
        return not any(_segment_hits_rect(a, b, *self.desk_rect(d, grow)) for d in self.desks)

    def face_centre(self, obj_id: str) -> np.ndarray:
        """World xy of the centroid of the object's top (and bottom) face.

        A cube's or cylinder's is its centre; a prism's is the centroid of its triangle, a sixth
        of the triangle's height off the bounding-box centre: where its weight bears and where
        an object set on it is best supported.
        """
        o, ps = self.objects[obj_id], self.pose(obj_id)
        if o.spec.shape != "prism":
            return ps.xy
        c, s = math.cos(ps.yaw), math.sin(ps.yaw)
        u, v = o.com[0], o.com[1]
        return ps.xy + np.array([c * u - s * v, s * u + c * v])

    def top_of(self, obj_id: str) -> float:
        return self.pose(obj_id).z + self.objects[obj_id].half_height

    def bottom_of(self, obj_id: str) -> float:
        return self.pose(obj_id).z - self.objects[obj_id].half_height

    def pallet_interior(self, pallet_id: str) -> tuple[float, float, float]:
        """Interior half extents (x, y) in the pallet frame and the floor top height (world z)."""
        o = self.objects[pallet_id]
        w = self.params.pallet_wall
        ex, ey, _ = o.extent
        return (ex / 2 - w, ey / 2 - w, self.bottom_of(pallet_id) + w)

    def to_local(self, frame_id: str, xy) -> np.ndarray:
        ps = self.pose(frame_id)
        c, s = math.cos(ps.yaw), math.sin(ps.yaw)
        dx, dy = xy[0] - ps.x, xy[1] - ps.y
        return np.array([c * dx + s * dy, -s * dx + c * dy])

    def pallet_slots(self, pallet_id: str) -> list[np.ndarray]:
        """World xy of the pallet's slots (its capacity's cells)."""
        o = self.objects[pallet_id]
        ps = self.pose(pallet_id)
        c, s = math.cos(ps.yaw), math.sin(ps.yaw)
        return [np.array([ps.x + c * u - s * v, ps.y + s * u + c * v])
                for u, v in pallet_layout(o.extent, o.spec.capacity or 1, self.params.pallet_wall)]

    def free_slot(self, pallet_id: str, ignore: Iterable[str] = ()) -> np.ndarray | None:
        """The first slot of the pallet that no object inside it occupies, or None when it is full.

        Each object inside occupies the slot nearest its centre: the cells of ``pallet_layout``
        are not square in general (3 slots lay out as a 2x2 grid), so no fixed radius around a
        slot says whether an object sits in it, but the nearest slot always does.
        """
        skip = set(ignore)
        slots = self.pallet_slots(pallet_id)
        taken = set()
        for i in self.objects:
            if i != pallet_id and i not in skip and self.is_in(i, pallet_id, still=False):
                xy = self.pose(i).xy
                taken.add(min(range(len(slots)), key=lambda k: float(np.linalg.norm(slots[k] - xy))))
        for k, slot in enumerate(slots):
            if k not in taken:
                return slot
        return None

    def contents(self, pallet_id: str) -> list[str]:
        return [i for i in self.objects if i != pallet_id and self.is_in(i, pallet_id, still=False)]

    # ------------------------------------------------------------------ relations (true poses)
    def is_on(self, a: str, b: str, still: bool = True) -> bool:
        """``a`` rests on top of ``b``: face centroids aligned in xy, bottom of a on top of b, upright."""
        pr = self.params
        ok = (np.linalg.norm(self.face_centre(a) - self.face_centre(b)) <= pr.on_xy_tolerance
              and abs(self.bottom_of(a) - self.top_of(b)) <= pr.z_tolerance
              and self.tilt(a) < 0.15)
        return bool(ok and (not still or self.is_still(a)))

    def is_in(self, a: str, pallet: str, still: bool = True) -> bool:
        """``a`` stands inside the pallet's walls: footprint within the interior, bottom on its floor."""
        if self.objects[pallet].spec.shape != "pallet" or a == pallet:
            return False
        hx, hy, floor = self.pallet_interior(pallet)
        u, v = self.to_local(pallet, self.pose(a).xy)
        ex, ey, _ = self.objects[a].extent
        r = 0.5 * min(ex, ey)  # conservative footprint radius (the object may have turned)
        tol = 0.003
        ok = (abs(u) + r <= hx + tol and abs(v) + r <= hy + tol
              and abs(self.bottom_of(a) - floor) <= self.params.z_tolerance)
        return bool(ok and (not still or self.is_still(a)))

    def is_at(self, a: str, desk_id: str, xy, still: bool = True) -> bool:
        """``a`` stands on desk ``desk_id`` at desk-relative ``xy``."""
        d = self.desks[desk_id]
        goal = np.array([d.xy[0] + xy[0], d.xy[1] + xy[1]])
        ok = (np.linalg.norm(self.pose(a).xy - goal) <= self.params.at_tolerance
              and abs(self.bottom_of(a) - self.desk_top) <= self.params.z_tolerance)
        return bool(ok and (not still or self.is_still(a)))

    # ------------------------------------------------------------------ camera
    def desk_view(self, desk_id: str, width: int | None = None, height: int | None = None):
        """The desk camera of ``desk_id`` (``knoxel.sim.vision.View``): in front of the desk, looking down on it."""
        from knoxel.sim.vision import View, matrix

        pr, d = self.params, self.desks[desk_id]
        width, height = width or pr.render_width, height or pr.render_height
        eye = [d.xy[0], d.xy[1] - pr.camera_back, self.desk_top + pr.camera_up]
        target = [d.xy[0], d.xy[1] + 0.05, self.desk_top]
        view = p.computeViewMatrix(eye, target, [0, 0, 1], physicsClientId=self.client)
        proj = p.computeProjectionMatrixFOV(pr.render_fov, width / height, 0.05, 6.0, physicsClientId=self.client)
        return View(desk=desk_id, view=matrix(view), proj=matrix(proj), width=width, height=height)

    def render_desk(self, desk_id: str) -> tuple[np.ndarray, np.ndarray]:
        """RGB image (h, w, 3) uint8 and segmentation mask (h, w) of the desk camera."""
        if self.robot is not None:
            self.robot.sync()  # the camera sees the robot where it is
        v = self.desk_view(desk_id)
        w, h, rgb, _, seg = p.getCameraImage(v.width, v.height, v.view.T.ravel().tolist(), v.proj.T.ravel().tolist(),
                                             renderer=p.ER_TINY_RENDERER, lightDirection=[0.4, -0.6, 1.0],
                                             physicsClientId=self.client)
        rgb = np.asarray(rgb, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]
        seg = np.asarray(seg).reshape(h, w)
        return rgb, seg

    def perceived_colours(self, desk_ids: Iterable[str] | None = None) -> dict[str, tuple[float, float, float]]:
        """Each object's colour as the desk cameras see it: median RGB of its visible pixels.

        Every listed desk is rendered; an object takes its colour from the render where it shows
        the most pixels (the mean when fewer than ``min_pixels``). Unseen objects are absent.
        """
        best: dict[str, tuple[int, tuple[float, float, float]]] = {}
        for did in (desk_ids if desk_ids is not None else self.desks):
            rgb, seg = self.render_desk(did)
            seg_obj = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
            for body, oid in self._by_body.items():
                mask = seg_obj == body
                n = int(mask.sum())
                if n == 0 or (oid in best and best[oid][0] >= n):
                    continue
                px = rgb[mask].astype(float) / 255.0
                c = np.median(px, axis=0) if n >= self.params.min_pixels else px.mean(axis=0)
                best[oid] = (n, tuple(float(v) for v in np.clip(c, 0, 1)))
        return {k: v[1] for k, v in best.items()}


def _states_frame(states: list[tuple]) -> pd.DataFrame:
    """``body_states`` rows (after their frame and time) as a table, the joints as lists (schemas.BodyStates)."""
    df = pd.DataFrame(states, columns=STATE_COLUMNS[1:])
    df["joints"] = pd.Series([list(q) for q in df["joints"]], index=df.index, dtype=object)  # also when empty
    return df


def properties_rows(world: World, colours: dict[str, tuple[float, float, float]]) -> list[dict]:
    """Known properties of every object of the world plus its perceived colour (schema columns of
    Objects/Scene). An object absent from ``colours`` (no camera saw it) has NaN colour: nothing
    falls back to the scenario's declared colour."""
    rows = []
    for oid, o in world.objects.items():
        ex, ey, ez = o.extent
        rgb = colours.get(oid, (math.nan, math.nan, math.nan))
        rows.append(dict(object_id=oid, shape=o.spec.shape, instance_of=o.spec.instance_of,
                         size_x=ex, size_y=ey, size_z=ez,
                         capacity=o.spec.capacity if o.spec.shape == "pallet" else None,
                         r=rgb[0], g=rgb[1], b=rgb[2]))
    return rows
