"""A mobile manipulator: a Franka Panda arm on a box base that drives between desks.

The base and the arm joints are driven kinematically along smooth (minimum-jerk)
trajectories; the arm follows Cartesian paths solved with pybullet's IK. A grasped object
is held by a fixed constraint and moves only through the physics; after release it comes
to rest on its own. Skills return a ``SkillResult`` whose truth value says whether the
skill's effect holds afterwards, judged from the simulator's true poses.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import pybullet as p

from knoxel.sim.world import GROUP_OBJECT, GROUP_ROBOT, World

ARM = [0, 1, 2, 3, 4, 5, 6]
FINGERS = [9, 10]
IK_JOINTS = ARM + FINGERS
TCP = 11  # panda_grasptarget: between the finger pads
HOME = [0.0, -0.5, 0.0, -2.6, 0.0, 2.1, math.pi / 4]
# Posture for driving and after a put-down: the hand folded back high over the base, every link
# from the elbow on within 0.23 m ahead of the base centre and above 1.13 m, so clear of every
# desk (the base stands 0.25 m off) and of a five-level tower. At HOME the hand reaches 0.13 m
# over a desk edge at 0.97 m: it knocked towers down while the base turned, and when the hand
# collided again with the object it had just set down.
TUCK = [0.0, -1.2, 0.0, -2.6, 0.0, 1.6, math.pi / 4]
REST = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, math.pi / 4, 0.02, 0.02]
FINGER_OPEN = 0.04  # the Panda's widest finger opening, each finger from the centre (m)
MIN_JERK_PEAK = 1.875  # peak speed of a minimum-jerk profile over its mean speed


def _min_jerk(tau: float) -> float:
    tau = min(1.0, max(0.0, tau))
    return tau ** 3 * (10 - 15 * tau + 6 * tau * tau)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class SkillResult:
    """What a skill did. ``bool(result)`` is ``ok``: the effect holds per the true poses."""

    ok: bool
    action: str
    obj: str | None = None
    target: str | None = None
    t_start: float = 0.0
    t_end: float = 0.0
    t_grasp: float | None = None
    t_release: float | None = None
    t_rest: float | None = None
    dropped: bool = False
    note: str = ""

    def __bool__(self) -> bool:
        return self.ok


@dataclass
class _Settle:
    """Watches an object after release: when it became still (and stayed still)."""

    obj: str
    since: float | None = None


@dataclass
class BasePose:
    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass
class _Held:
    obj: str
    constraint: int
    width: float


class Robot:
    """The demonstrating or learning robot of one ``World``.

    Skills: ``drive_to(desk)``, ``pick(obj)``, ``place_on(obj, target)``,
    ``place_in(obj, pallet)``, ``place_at(obj, desk, xy)``, ``park()``. ``jitter`` is the
    std dev of a random xy offset added to placements (the demonstrator's imprecision),
    drawn from the world's seeded generator.

    ``pick`` and the ``place_*`` skills reposition the base around a desk (or drive to the
    object's / goal's desk) as needed. ``drop_at_fraction`` (0..1) on a ``place_*`` skill
    injects a real fault: the grasp constraint is removed at that fraction of the carry
    above the desk (the horizontal transfer at carry height), and the object falls through
    the physics; the result then has ``dropped=True`` and, normally, ``ok=False``.
    A skill that cannot apply (not holding the object, pallet full, ...) returns ``ok=False``
    with a ``note`` and moves nothing.
    """

    def __init__(self, world: World, desk: str, jitter: float | None = None):
        self.world = world
        self.params = pr = world.params
        self.cid = world.client
        self.jitter = pr.placement_jitter if jitter is None else jitter
        cid = self.cid
        half = pr.base_size / 2
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half, half, pr.arm_mount_height / 2], physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[half, half, pr.arm_mount_height / 2],
                                  rgbaColor=[0.25, 0.25, 0.3, 1], physicsClientId=cid)
        self.base_body = p.createMultiBody(0, col, vis, basePosition=[0, 0, pr.arm_mount_height / 2],
                                           physicsClientId=cid)
        self.arm = p.loadURDF("franka_panda/panda.urdf", [0, 0, pr.arm_mount_height], useFixedBase=True,
                              flags=p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES, physicsClientId=cid)
        self.n_links = p.getNumJoints(self.arm, physicsClientId=cid)
        mask = GROUP_OBJECT if pr.robot_hits_objects else 0
        p.setCollisionFilterGroupMask(self.base_body, -1, GROUP_ROBOT, 0, physicsClientId=cid)
        for link in range(-1, self.n_links):
            # the upper arm stays high above the desks; only the wrist, hand and fingers may touch objects
            p.setCollisionFilterGroupMask(self.arm, link, GROUP_ROBOT, mask if link >= 6 else 0, physicsClientId=cid)
            p.changeDynamics(self.arm, link, lateralFriction=pr.friction, physicsClientId=cid)
        info = [p.getJointInfo(self.arm, j, physicsClientId=cid) for j in IK_JOINTS]
        self._lower = [i[8] for i in info]
        self._upper = [i[9] for i in info]
        self._ranges = [u - lo for u, lo in zip(self._upper, self._lower)]
        self.q = np.array(HOME, dtype=float)
        self.finger = FINGER_OPEN
        self.held: _Held | None = None
        self._grasp_offset: np.ndarray | None = None  # TCP - believed object centre, for a perceived grasp
        self._watch: list[_Settle] = []
        self.desk = desk
        self.base = self.park_pose(desk)
        self._hand_yaw = self.base.yaw
        self._still = False
        self._apply(self.base, self.q, self.finger, zero_velocity=True)
        world.robot = self

    # ------------------------------------------------------------------ state
    @property
    def holding(self) -> str | None:
        return self.held.obj if self.held else None

    def tcp(self) -> np.ndarray:
        return np.array(p.getLinkState(self.arm, TCP, computeForwardKinematics=True, physicsClientId=self.cid)[4])

    def _tcp_orn(self):
        return p.getLinkState(self.arm, TCP, computeForwardKinematics=True, physicsClientId=self.cid)[5]

    def _apply(self, base: BasePose, q, finger: float, zero_velocity: bool = False) -> None:
        cid, pr = self.cid, self.params
        dt = self.world.dt
        orn = p.getQuaternionFromEuler([0, 0, base.yaw])
        prev = getattr(self, "_last_base", None)
        p.resetBasePositionAndOrientation(self.arm, [base.x, base.y, pr.arm_mount_height], orn, physicsClientId=cid)
        p.resetBasePositionAndOrientation(self.base_body, [base.x, base.y, pr.arm_mount_height / 2], orn,
                                          physicsClientId=cid)
        if prev is not None and not zero_velocity:
            v = [(base.x - prev.x) / dt, (base.y - prev.y) / dt, 0]
            w = [0, 0, _wrap(base.yaw - prev.yaw) / dt]
            p.resetBaseVelocity(self.arm, v, w, physicsClientId=cid)
        self._last_base = BasePose(base.x, base.y, base.yaw)
        last_q = getattr(self, "_last_q", None)
        targets = [float(v) for v in q] + [finger, finger]
        if zero_velocity or last_q is None:
            vels = [0.0] * len(targets)
        else:
            vels = [(a - b) / dt for a, b in zip(targets, last_q)]
        p.resetJointStatesMultiDof(self.arm, IK_JOINTS, [[v] for v in targets], [[v] for v in vels],
                                   physicsClientId=cid)
        p.setJointMotorControlArray(self.arm, IK_JOINTS, p.POSITION_CONTROL, targetPositions=targets,
                                    forces=[500.0] * 7 + [100.0, 100.0], physicsClientId=cid)
        self._last_q = targets
        self.base, self.q, self.finger = base, np.array(q, dtype=float), finger

    def _step(self, base: BasePose, q, finger: float) -> None:
        moved = (base.x, base.y, base.yaw) != (self.base.x, self.base.y, self.base.yaw) \
            or finger != self.finger or not np.array_equal(np.asarray(q, dtype=float), self.q)
        if moved or not self._still:
            # a still robot was set once with zero velocity; its position motors hold it
            self._apply(base, q, finger, zero_velocity=not moved)
        self._still = not moved
        self.world.step()
        for w in self._watch:
            if self.world.is_still(w.obj):
                if w.since is None:
                    w.since = self.world.time
            else:
                w.since = None

    def _hold_still(self, seconds: float) -> None:
        for _ in range(int(round(seconds * self.params.physics_hz))):
            self._step(self.base, self.q, self.finger)

    # ------------------------------------------------------------------ kinematics
    def _ik(self, pos, orn, base: BasePose, q_seed, tol: float = 3e-4) -> np.ndarray:
        """Joint angles putting the TCP at ``pos`` (world) with orientation ``orn``; error-corrected."""
        cid = self.cid
        save_base = self.base
        orn_b = p.getQuaternionFromEuler([0, 0, base.yaw])
        p.resetBasePositionAndOrientation(self.arm, [base.x, base.y, self.params.arm_mount_height], orn_b,
                                          physicsClientId=cid)
        self._set_arm(q_seed)
        target = np.asarray(pos, dtype=float)
        aim = target.copy()
        q = np.asarray(q_seed, dtype=float)
        for _ in range(4):
            sol = p.calculateInverseKinematics(self.arm, TCP, aim.tolist(), orn, self._lower, self._upper,
                                               self._ranges, REST, maxNumIterations=30, residualThreshold=1e-6,
                                               physicsClientId=cid)
            q = np.array(sol[:7])
            self._set_arm(q)
            err = target - np.array(p.getLinkState(self.arm, TCP, computeForwardKinematics=True,
                                                   physicsClientId=cid)[4])
            if np.linalg.norm(err) < tol:
                break
            aim = aim + err
        # restore the commanded state (the caller applies q on the next step)
        orn_s = p.getQuaternionFromEuler([0, 0, save_base.yaw])
        p.resetBasePositionAndOrientation(self.arm, [save_base.x, save_base.y, self.params.arm_mount_height], orn_s,
                                          physicsClientId=cid)
        self._set_arm(self.q)
        return q

    def _set_arm(self, q) -> None:
        p.resetJointStatesMultiDof(self.arm, ARM, [[float(v)] for v in q], physicsClientId=self.cid)

    def _hand_line(self, goal, speed: float, finger: float | None = None,
                   on_progress: Callable[[float], bool] | None = None) -> bool:
        """Move the TCP along a straight line to ``goal`` with a min-jerk speed profile.

        ``on_progress(s)`` is called every step with the path fraction; returning True stops it.
        Returns False if stopped early.
        """
        pr = self.params
        start = self.tcp()
        goal = np.asarray(goal, dtype=float)
        orn = self._down_orn()
        dist = float(np.linalg.norm(goal - start))
        f0 = self.finger
        f1 = f0 if finger is None else finger
        duration = max(MIN_JERK_PEAK * dist / speed, pr.min_motion_time if dist > 1e-4 else 0.0,
                       pr.grip_time if f1 != f0 else 0.0)
        n = int(math.ceil(duration * pr.physics_hz))
        if n == 0:
            return True
        per_tick = max(1, int(round(pr.physics_hz / pr.ik_hz)))
        q_prev = self.q.copy()
        q_next, k_next = q_prev, 0
        for k in range(1, n + 1):
            if k > k_next:
                k_prev, q_prev = k_next, q_next
                k_next = min(n, k_prev + per_tick)
                s = _min_jerk(k_next / n)
                q_next = q_prev if dist < 1e-6 else self._ik(start + (goal - start) * s, orn, self.base, q_prev,
                                                              tol=2e-4 if k_next == n else 1.5e-3)
            a = (k - k_prev) / (k_next - k_prev)
            q = q_prev + (q_next - q_prev) * a
            self._step(self.base, q, f0 + (f1 - f0) * _min_jerk(k / n))
            if on_progress is not None and on_progress(_min_jerk(k / n)):
                return False
        return True

    def _joint_move(self, q_goal, finger: float | None = None) -> None:
        q0 = self.q.copy()
        q_goal = np.asarray(q_goal, dtype=float)
        f0 = self.finger
        f1 = f0 if finger is None else finger
        pr = self.params
        duration = max(MIN_JERK_PEAK * float(np.max(np.abs(q_goal - q0))) / pr.joint_speed, pr.min_joint_time)
        n = int(math.ceil(duration * self.params.physics_hz))
        for k in range(1, n + 1):
            s = _min_jerk(k / n)
            self._step(self.base, q0 + (q_goal - q0) * s, f0 + (f1 - f0) * s)

    def _down_orn(self):
        return p.getQuaternionFromEuler([math.pi, 0, self._hand_yaw])

    # ------------------------------------------------------------------ base
    def park_pose(self, desk_id: str) -> BasePose:
        """Where the robot waits at a desk: beyond its far (+y) edge, away from the camera."""
        d = self.world.desks[desk_id]
        return BasePose(d.xy[0], d.xy[1] + d.size[1] / 2 + self.params.park_off, -math.pi / 2)

    def stand_poses(self, desk_id: str, xy) -> list[BasePose]:
        """Working poses along the four sides of the desk, facing it, nearest to ``xy`` first."""
        d = self.world.desks[desk_id]
        cx, cy = d.xy
        hx, hy = d.size[0] / 2, d.size[1] / 2
        so = self.params.stand_off
        poses = []
        step = self.params.stand_spacing
        for u in np.linspace(-hx, hx, max(2, int(2 * hx / step) + 1)):
            poses += [BasePose(cx + u, cy - hy - so, math.pi / 2), BasePose(cx + u, cy + hy + so, -math.pi / 2)]
        for v in np.linspace(-hy, hy, max(2, int(2 * hy / step) + 1)):
            poses += [BasePose(cx - hx - so, cy + v, 0.0), BasePose(cx + hx + so, cy + v, math.pi)]
        return sorted(poses, key=lambda b: math.dist((b.x, b.y), xy))

    def choose_stand(self, desk_id: str, xys: Sequence) -> BasePose:
        """The working pose at ``desk_id`` that reaches every point of ``xys`` (else the first)
        with the shortest base path from where the robot is."""
        for need in (xys, xys[:1]):
            ok = [b for b in self.stand_poses(desk_id, need[0]) if all(self.reaches(xy, b) for xy in need)]
            if ok:
                def cost(b: BasePose) -> float:
                    path = self._plan_path(self.base.xy, b.xy)
                    length = sum(float(np.linalg.norm(q - p_)) for p_, q in zip(path, path[1:]))
                    return length + self.params.turn_cost * abs(_wrap(b.yaw - self.base.yaw))
                return min(ok, key=cost)
        return self.stand_poses(desk_id, xys[0])[0]

    def reaches(self, xy, base: BasePose | None = None) -> bool:
        b = base or self.base
        d = np.asarray(xy[:2]) - b.xy
        r = float(np.linalg.norm(d))
        ang = abs(_wrap(math.atan2(d[1], d[0]) - b.yaw))
        pr = self.params
        return pr.reach_min <= r <= pr.reach_max and ang < math.radians(pr.reach_angle)

    def _plan_path(self, a, b) -> list[np.ndarray]:
        """A base path from a to b around the desks (shortest over desk-ring corners)."""
        w, pr = self.world, self.params
        grow = pr.base_size / 2 + pr.path_margin
        if w.path_clear(a, b, grow):
            return [np.asarray(a), np.asarray(b)]
        nodes = [np.asarray(a, float), np.asarray(b, float)]
        for did in w.desks:
            lo, hi = w.desk_rect(did, pr.stand_off + pr.path_margin / 2)
            nodes += [np.array(c) for c in ((lo[0], lo[1]), (lo[0], hi[1]), (hi[0], lo[1]), (hi[0], hi[1]))]
        dist = {0: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, 0)]
        while heap:
            dd, i = heapq.heappop(heap)
            if i == 1:
                break
            if dd > dist.get(i, math.inf):
                continue
            for j in range(len(nodes)):
                if j != i and w.path_clear(nodes[i], nodes[j], grow):
                    nd = dd + float(np.linalg.norm(nodes[i] - nodes[j]))
                    if nd < dist.get(j, math.inf):
                        dist[j], prev[j] = nd, i
                        heapq.heappush(heap, (nd, j))
        if 1 not in prev:
            return [nodes[0], nodes[1]]
        path, i = [nodes[1]], 1
        while i != 0:
            i = prev[i]
            path.append(nodes[i])
        return path[::-1]

    def _drive(self, goal: BasePose) -> None:
        pr = self.params
        start = self.base
        path = self._plan_path(start.xy, goal.xy)
        seg = [float(np.linalg.norm(b - a)) for a, b in zip(path, path[1:])]
        length = sum(seg)
        dyaw = _wrap(goal.yaw - start.yaw)
        speed = pr.carry_speed if self.held else pr.drive_speed
        reach = float(np.linalg.norm((self.tcp() - np.array([start.x, start.y, 0]))[:2]))
        # the hand, not only the base centre, keeps to the speed limit while the base turns
        duration = max(MIN_JERK_PEAK * length / speed, MIN_JERK_PEAK * abs(dyaw) * max(reach, pr.reach_min) / speed,
                       MIN_JERK_PEAK * (length + abs(dyaw) * reach) / (speed * 1.5), pr.min_joint_time)
        n = int(math.ceil(duration * pr.physics_hz))
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        for k in range(1, n + 1):
            s = _min_jerk(k / n)
            d = s * length
            i = min(int(np.searchsorted(cum, d, side="right")) - 1, len(seg) - 1)
            frac = 0.0 if seg[i] < 1e-9 else (d - cum[i]) / seg[i]
            xy = path[i] + (path[i + 1] - path[i]) * frac
            self._step(BasePose(float(xy[0]), float(xy[1]), start.yaw + dyaw * s), self.q, self.finger)
        self.base = goal

    def _go_stand(self, xy, then=None) -> None:
        """Reposition (around the current desk, or to another desk) to reach world ``xy``
        (and ``then`` too, where one pose reaches both)."""
        desk = self.world.desk_at(xy) or self.world.nearest_desk(xy)
        need = [np.asarray(xy[:2])]
        if then is not None and (self.world.desk_at(then) or self.world.nearest_desk(then)) == desk:
            need.append(np.asarray(then[:2]))
        if desk == self.desk and all(self.reaches(q) for q in need):
            return
        best = self.choose_stand(desk, need)
        if not self.held:
            self._joint_move(TUCK)
        self._drive(best)
        self.desk = desk

    # ------------------------------------------------------------------ collisions with the carried object
    def _robot_collides_with(self, obj: str, enable: bool) -> None:
        body = self.world.objects[obj].body
        for link in range(-1, self.n_links):
            p.setCollisionFilterPair(self.arm, body, link, -1, int(enable), physicsClientId=self.cid)
        p.setCollisionFilterPair(self.base_body, body, -1, -1, int(enable), physicsClientId=self.cid)

    def _clear_top(self, desk: str, exclude: str | None) -> float:
        """The highest top of any object on ``desk`` (world z)."""
        tops = [self.world.top_of(i) for i in self.world.objects
                if i != exclude and self.world.object_desk(i) == desk]
        return max(tops, default=self.world.desk_top)

    # ------------------------------------------------------------------ skills
    def drive_to(self, desk: str) -> SkillResult:
        """Drive to ``desk`` and wait at its park pose (arm home, or still holding)."""
        t0 = self.world.time
        if not self.held:
            self._joint_move(TUCK)
        self._drive(self.park_pose(desk))
        self.desk = desk
        return SkillResult(True, "drive_to", target=desk, t_start=t0, t_end=self.world.time)

    def park(self) -> SkillResult:
        """Drive to the park pose of the current desk with the arm home."""
        return self.drive_to(self.desk)

    def pick(self, obj: str, then: Sequence[float] | str | None = None, at: Sequence[float] | None = None,
             clear_top: float | None = None) -> SkillResult:
        """Grasp ``obj`` from above and lift it clear of everything on its desk.

        ``then`` (a world xy, or an object id) is where the object will go next: the robot
        prefers a working pose that reaches both, so that it need not drive while carrying.
        ``at`` (world xyz) is where the robot believes the object's centre is, and
        ``clear_top`` (world z) the highest top on its desk, as its camera perceives them; the
        hand then goes there, square to the desk (the camera gives no yaw), and the later
        ``place_*`` keep steering by that belief. Without them the robot aims by the
        simulator's truth (the demonstrating robot).
        """
        w, pr = self.world, self.params
        t0 = w.time
        if self.held:
            return SkillResult(False, "pick", obj, t_start=t0, t_end=t0, note=f"already holding {self.held.obj}")
        o = w.objects[obj]
        if o.spec.shape == "pallet":
            return SkillResult(False, "pick", obj, t_start=t0, t_end=t0, note="the robot does not carry pallets")
        if isinstance(then, str):
            then = w.pose(then).xy if then in w.objects else None
        believed = at is not None
        c = np.asarray(at, dtype=float) if believed else self._centre(obj)
        self._go_stand(c[:2], then)
        if not believed:
            c = self._centre(obj)
        desk = w.desk_at(c[:2]) or w.nearest_desk(c[:2])
        # hand yaw: the object's face direction nearest to the arm's heading (believed: square to the desk)
        yaw = 0.0 if believed else w.pose(obj).yaw
        k = round(_wrap(self.base.yaw - yaw) / (math.pi / 2))
        self._hand_yaw = _wrap(yaw + k * math.pi / 2)
        width = min(o.extent[0], o.extent[1])
        grasp_dz = max(0.0, o.half_height - pr.grasp_below_top)
        top = clear_top if clear_top is not None else self._clear_top(desk, exclude=obj)
        z_carry = max(top + pr.clearance + o.half_height, c[2] + pr.lift_min)
        above = np.array([c[0], c[1], z_carry + grasp_dz])
        self._robot_collides_with(obj, False)
        self._hand_line(above, pr.approach_speed, finger=min(FINGER_OPEN, width / 2 + pr.finger_play))
        self._hand_line([c[0], c[1], c[2] + grasp_dz], pr.approach_speed * pr.grasp_descent_factor)
        self._hand_line(self.tcp(), pr.approach_speed, finger=width / 2 - pr.finger_squeeze)  # close the gripper
        t_grasp = w.time
        self._attach(obj, width)
        self._grasp_offset = self.tcp() - c if believed else None
        self._hand_line(above, pr.carry_speed)
        ok = self.held is not None and w.pose(obj).z > c[2] + pr.lift_min / 4
        return SkillResult(bool(ok), "pick", obj, t_start=t0, t_end=w.time, t_grasp=t_grasp)

    def _attach(self, obj: str, width: float) -> None:
        cid = self.cid
        body = self.world.objects[obj].body
        ls = p.getLinkState(self.arm, TCP, computeForwardKinematics=True, physicsClientId=cid)
        ppos, porn = ls[0], ls[1]
        cpos, corn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        inv_pos, inv_orn = p.invertTransform(ppos, porn)
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, cpos, corn)
        c = p.createConstraint(self.arm, TCP, body, -1, p.JOINT_FIXED, [0, 0, 0], rel_pos, [0, 0, 0],
                               parentFrameOrientation=rel_orn, childFrameOrientation=[0, 0, 0, 1],
                               physicsClientId=cid)
        p.changeConstraint(c, maxForce=self.params.grasp_force, physicsClientId=cid)
        self.held = _Held(obj=obj, constraint=c, width=width)

    def _centre(self, obj: str) -> np.ndarray:
        ps = self.world.pose(obj)
        return np.array([ps.x, ps.y, ps.z])

    def _carried_offset(self, obj: str) -> np.ndarray:
        """The TCP relative to the carried object's centre: as believed at the grasp, else by truth."""
        return self._grasp_offset if self._grasp_offset is not None else self.tcp() - self._centre(obj)

    def _release(self) -> float:
        p.removeConstraint(self.held.constraint, physicsClientId=self.cid)
        self.held = None
        self._grasp_offset = None
        return self.world.time

    def place_on(self, obj: str, target: str, drop_at_fraction: float | None = None,
                 support: tuple[Sequence[float], float] | None = None, clear_top: float | None = None) -> SkillResult:
        """Put the held ``obj`` down on top of ``target``, centred on it.

        ``support``: (world xy, top z) of the target as perceived; else the simulator's truth."""
        w = self.world
        if target not in w.objects:
            return self._fail("place_on", obj, target, f"unknown target {target!r}")
        if support is not None:
            goal_xy = np.asarray(support[0], dtype=float) + self._jitter()
            goal_z = float(support[1]) + w.objects[obj].half_height
        else:
            # the face centroids meet (a prism's is not its bounding-box centre): the carried object's
            # weight bears on the middle of the support, where a tower tolerates the most error
            own = w.face_centre(obj) - w.pose(obj).xy
            goal_xy = w.face_centre(target) - own + self._jitter()
            goal_z = w.top_of(target) + w.objects[obj].half_height
        return self._place("place_on", obj, target, goal_xy, goal_z, lambda: w.is_on(obj, target), drop_at_fraction,
                           clear_top)

    def place_in(self, obj: str, pallet: str, drop_at_fraction: float | None = None,
                 slot: tuple[Sequence[float], float] | None = None, clear_top: float | None = None) -> SkillResult:
        """Put the held ``obj`` into a free slot of ``pallet``.

        ``slot``: (world xy, floor z) of a slot the robot perceives free; else the simulator's truth."""
        w = self.world
        if pallet not in w.objects or w.objects[pallet].spec.shape != "pallet":
            return self._fail("place_in", obj, pallet, f"{pallet!r} is not a pallet")
        if slot is not None:
            xy, floor = np.asarray(slot[0], dtype=float), float(slot[1])
        else:
            xy, floor = w.free_slot(pallet, ignore=[obj]), w.pallet_interior(pallet)[2]
            if xy is None:
                return self._fail("place_in", obj, pallet, f"pallet {pallet!r} is full")
        goal_z = floor + w.objects[obj].half_height
        return self._place("place_in", obj, pallet, xy + self._jitter(), goal_z, lambda: w.is_in(obj, pallet),
                           drop_at_fraction, clear_top)

    def place_at(self, obj: str, desk: str, xy: Sequence[float], drop_at_fraction: float | None = None,
                 clear_top: float | None = None) -> SkillResult:
        """Put the held ``obj`` down on ``desk`` at desk-relative ``xy``."""
        w = self.world
        d = w.desks[desk]
        goal_xy = np.array([d.xy[0] + xy[0], d.xy[1] + xy[1]]) + self._jitter()
        goal_z = w.desk_top + w.objects[obj].half_height
        return self._place("place_at", obj, desk, goal_xy, goal_z, lambda: w.is_at(obj, desk, xy), drop_at_fraction,
                           clear_top)

    def _jitter(self) -> np.ndarray:
        if self.jitter <= 0:
            return np.zeros(2)
        return np.clip(self.world.rng.normal(0.0, self.jitter, 2), -3 * self.jitter, 3 * self.jitter)

    def _fail(self, action, obj, target, note) -> SkillResult:
        t = self.world.time
        return SkillResult(False, action, obj, target, t_start=t, t_end=t, note=note)

    def _place(self, action: str, obj: str, target: str, goal_xy, goal_z: float, holds: Callable[[], bool],
               drop_at_fraction: float | None, clear_top: float | None = None) -> SkillResult:
        w, pr = self.world, self.params
        t0 = w.time
        if not self.held or self.held.obj != obj:
            return self._fail(action, obj, target, f"not holding {obj!r}")
        o = w.objects[obj]
        self._go_stand(goal_xy)
        desk = w.desk_at(goal_xy) or w.nearest_desk(goal_xy)
        offset = self._carried_offset(obj)
        top = clear_top if clear_top is not None else self._clear_top(desk, exclude=obj)
        carry_bottom = max(top + pr.clearance, self.tcp()[2] - offset[2] - o.half_height)
        z_carry = carry_bottom + o.half_height
        above = np.array([goal_xy[0], goal_xy[1], z_carry]) + offset
        dropped = False

        def maybe_drop(s: float) -> bool:
            return drop_at_fraction is not None and s >= drop_at_fraction

        self._hand_line([self.tcp()[0], self.tcp()[1], above[2]], pr.carry_speed)  # to the carry height
        if not self._hand_line(above, pr.carry_speed, on_progress=maybe_drop):
            dropped = True
        if not dropped:
            offset = self._carried_offset(obj)
            release = np.array([goal_xy[0], goal_xy[1], goal_z + pr.release_gap]) + offset
            # Set down at carry speed: a slow descent (< 0.07 m/s) would read as rest to the
            # camera, and the key frame would catch the object still hovering.
            self._hand_line(release, pr.carry_speed)
            self._hold_still(pr.pause_before_release)
        t_release = self._release()
        self._watch = [_Settle(obj)]
        self._hand_line(self.tcp(), pr.approach_speed, finger=min(FINGER_OPEN, self.finger + pr.grip_loosen))
        top = self.tcp()
        self._hand_line([top[0], top[1], max(top[2] + pr.retreat_rise, z_carry + pr.retreat_above_carry)],
                        pr.approach_speed)
        self._joint_move(TUCK)  # clear of the object before it collides with the hand again
        self._robot_collides_with(obj, True)
        t_end = w.time + pr.max_settle
        need = pr.rest_confirm
        while w.time < t_end:
            s = self._watch[0].since
            if s is not None and w.time - s >= need:
                break
            self._hold_still(1.0 / pr.physics_hz)
        t_rest = self._watch[0].since if self._watch[0].since is not None else w.time
        self._watch = []
        self._hold_still(max(0.0, pr.rest_time - (w.time - t_rest)))
        ok = holds()
        note = "dropped mid-carry" if dropped else ("" if ok else "effect does not hold")
        return SkillResult(bool(ok), action, obj, target, t_start=t0, t_end=w.time, t_release=t_release,
                           t_rest=t_rest, dropped=dropped, note=note)
