"""The skills of the mobile manipulator: a Franka Panda arm on a box base that drives between desks.

This module holds the skills (pick, place on / in / at, drive, park) and the robot's state;
the arm (joints, IK, hand lines, the grasp) is ``knoxel.sim.arm``, the base (stand choice,
paths around desks) ``knoxel.sim.base``. Timings and offsets are ``SimParams`` fields.

The base and the arm joints are driven kinematically along smooth (minimum-jerk)
trajectories; the arm follows Cartesian paths solved with pybullet's IK. A grasped object
is held by the gripper (``knoxel.sim.gripper``: a constraint that exists only while both
finger pads touch it) and moves only through the physics; a pick aimed beside the object
closes on nothing and holds nothing. After release it comes to rest on its own. Skills
return a ``SkillResult`` whose ``outcome`` (``SkillOutcome``) says how it ended and whose
truth value whether the skill's effect holds afterwards, judged from the simulator's true poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from knoxel.sim._quiet import pybullet as p  # not `import pybullet`: its banner would precede the CLI's one-line errors

from knoxel.sim import primitives
from knoxel.sim.arm import FINGER_OPEN, HOME, PANDA_ARM_JOINTS, TCP_LINK, TUCK, Arm, _Settle
from knoxel.sim.grasp import Obstacle, choose_grasp
from knoxel.sim.gripper import FINGER_JOINTS, FINGER_LINKS, Gripper, Held, joints_by_name
from knoxel.sim.outcome import SkillOutcome
from knoxel.sim.panda_model import panda_urdf
from knoxel.sim.base import BaseMotion, BasePose, _turn_xy, _wrap
from knoxel.sim.world import GROUP_OBJECT, GROUP_ROBOT, World

__all__ = ["Robot", "SkillResult", "SkillOutcome", "BasePose"]

# the yaw turn (rad) that maps an upright shape's footprint onto itself; a cylinder has any
SYMMETRY = {"cube": math.pi / 2, "prism": 2 * math.pi / 3}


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
    outcome: SkillOutcome = SkillOutcome.DONE

    def __bool__(self) -> bool:
        return self.ok


class Robot(Arm, BaseMotion):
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
    with a ``note`` and moves nothing. ``settle`` (s) on a ``place_*`` skill: wait this long
    after the put-down instead of until the object's true speed is low (the learning robot).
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
        self.arm = p.loadURDF(panda_urdf(), [0, 0, pr.arm_mount_height], useFixedBase=True,
                              flags=p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES, physicsClientId=cid)
        self.n_links = p.getNumJoints(self.arm, physicsClientId=cid)
        joints, links = joints_by_name(self.arm, cid)
        self.arm_joints = [joints[n] for n in PANDA_ARM_JOINTS]
        self.ik_joints = self.arm_joints + [joints[n] for n in FINGER_JOINTS]
        self.tcp_link = links[TCP_LINK]
        self.gripper = Gripper(self.arm, cid, (links[FINGER_LINKS[0]], links[FINGER_LINKS[1]]), self.tcp_link,
                               lambda: {i: o.body for i, o in world.objects.items()}, pr.pad_touch, pr.grasp_force)
        p.setCollisionFilterGroupMask(self.base_body, -1, GROUP_ROBOT, 0, physicsClientId=cid)
        # the links that may touch an object (``knoxel.sim.rest`` keeps them clear of resting ones)
        shaped = [link for link in range(self.n_links) if p.getCollisionShapeData(self.arm, link, physicsClientId=cid)]
        self.touch_links = [link for link in shaped if link >= 6]
        self.other_links = [link for link in shaped if link < 6]
        self.travel = 0.0  # bound on the path of any point of the hand and its load so far (m)
        for link in range(-1, self.n_links):
            # the upper arm stays high above the desks; only the wrist, hand and fingers may touch objects
            p.setCollisionFilterGroupMask(self.arm, link, GROUP_ROBOT, GROUP_OBJECT if link >= 6 else 0, physicsClientId=cid)
            p.changeDynamics(self.arm, link, lateralFriction=pr.friction, physicsClientId=cid)
        info = [p.getJointInfo(self.arm, j, physicsClientId=cid) for j in self.ik_joints]
        self._lower = [i[8] for i in info]
        self._upper = [i[9] for i in info]
        self._ranges = [u - lo for u, lo in zip(self._upper, self._lower)]
        self.q = np.array(HOME, dtype=float)
        self.finger = FINGER_OPEN
        self._fingers = (FINGER_OPEN, FINGER_OPEN)  # the joint targets last applied to both fingers
        self._grasp_offset: np.ndarray | None = None  # TCP - believed object centre, for a perceived grasp
        self._grasp_yaw = 0.0  # with it: the believed object yaw minus the hand's (it turns with the hand)
        self._watch: list[_Settle] = []
        self.aim_offset: np.ndarray | None = None  # an injected fault: the next pick aims this far (xy, m) off
        self.desk = desk
        self.base = self.park_pose(desk)
        self._hand_yaw = self.base.yaw
        self._still = False
        self._apply(self.base, self.q, self.finger, zero_velocity=True)
        world.robot = self

    @property
    def held(self) -> Held | None:
        return self.gripper.held

    @property
    def holding(self) -> str | None:
        """What the gripper holds, from its pads' contacts."""
        return self.gripper.holding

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
             clear_top: float | None = None, neighbours: Sequence[Obstacle] | None = None,
             believed_yaw: float = 0.0) -> SkillResult:
        """Grasp ``obj`` from above and lift it clear of everything on its desk.

        ``then`` (a world xy, or an object id) is where the object will go next: the robot
        prefers a working pose that reaches both, so that it need not drive while carrying.
        ``at`` (world xyz) is where the robot believes the object's centre is, and
        ``clear_top`` (world z) the highest top on its desk, and ``neighbours`` what stands on
        that desk, as its camera perceives them; the hand then goes there, square to the desk
        (the camera gives no yaw) or to ``believed_yaw`` (rad, world: the yaw the robot guesses
        after a pick that missed), and the later ``place_*`` keep steering by that belief.
        Without them the robot aims by the simulator's truth (the demonstrating robot).
        """
        w, pr = self.world, self.params
        t0 = w.time
        if self.held:
            return self._fail("pick", obj, None, f"already holding {self.held.obj}")
        o = w.objects[obj]
        if o.spec.shape == "pallet":
            return self._fail("pick", obj, None, "the robot does not carry pallets")
        if isinstance(then, str):
            then = w.pose(then).xy if then in w.objects else None
        believed = at is not None
        c = np.asarray(at, dtype=float) if believed else self._centre(obj)
        self._go_stand(c[:2], then)
        if not believed:
            c = self._centre(obj)
        desk = w.desk_at(c[:2]) or w.nearest_desk(c[:2])
        yaw = float(believed_yaw) if believed else w.pose(obj).yaw
        width = min(o.extent[0], o.extent[1])
        grasp_dz = max(0.0, o.half_height - pr.grasp_below_top)
        hand = self._choose_hand(obj, yaw, c, grasp_dz, width, desk, neighbours)
        top = clear_top if clear_top is not None else self._clear_top(desk, exclude=obj)
        z_carry = max(top + pr.clearance + o.half_height, c[2] + pr.lift_min)
        above = np.array([c[0], c[1], z_carry + grasp_dz])
        at = np.array([c[0], c[1], c[2] + grasp_dz])
        if self.aim_offset is not None:  # an injected fault: this pick is aimed beside where the robot meant
            at[:2] += self.aim_offset
            above[:2] += self.aim_offset
            self.aim_offset = None
        held, closed_at = primitives.pick(self, primitives.GraspPose(at, above, hand.opening, width))
        t_grasp = w.time
        self._grasp_offset = closed_at - c if believed and held is not None else None
        self._grasp_yaw = _wrap(yaw - self._hand_yaw)  # the believed object yaw, relative to the hand
        ok = held == obj and w.pose(obj).z > c[2] + pr.lift_min / 4
        outcome = SkillOutcome.MISSED if held is None else (SkillOutcome.DONE if ok else SkillOutcome.EFFECT_NOT_HELD)
        note = {SkillOutcome.MISSED: "the fingers closed on nothing to hold",
                SkillOutcome.EFFECT_NOT_HELD: f"holding {held}, not {obj} lifted"}.get(outcome, "")
        return SkillResult(bool(ok), "pick", obj, outcome=outcome, t_start=t0, t_end=w.time, t_grasp=t_grasp, note=note)

    def _choose_hand(self, obj: str, yaw: float, c: np.ndarray, grasp_dz: float, width: float, desk: str,
                     neighbours: Sequence[Obstacle] | None):
        """The hand's yaw and opening for a grasp of ``obj`` (believed at ``c``, turned ``yaw``); sets ``_hand_yaw``."""
        o, pr = self.world.objects[obj], self.params
        # the object's face direction nearest to the arm's heading (believed: square to the desk)
        k = round(_wrap(self.base.yaw - yaw) / (math.pi / 2))
        if neighbours is None:
            neighbours = self._neighbours(desk, exclude=obj)
        hand = choose_grasp(_wrap(yaw + k * math.pi / 2), abs(o.extent[0] - o.extent[1]) < 1e-3, c[:2], c[2] + grasp_dz,
                            width, neighbours, pr.hand_margin, pr.finger_margin, (pr.finger_play, pr.finger_play_min),
                            FINGER_OPEN)
        # the two fingers grip alike turned a half turn: keep the hand within a quarter turn of the
        # base's heading. Turned further, the wrist ran into its joint limit, IK left the hand line
        # for another arm branch and swung the hand 10 cm in a step, flinging the held object out
        self._hand_yaw = self.base.yaw + (_wrap(hand.yaw - self.base.yaw) + math.pi / 2) % math.pi - math.pi / 2
        return hand

    def _centre(self, obj: str) -> np.ndarray:
        ps = self.world.pose(obj)
        return np.array([ps.x, ps.y, ps.z])

    def _carried_offset(self, obj: str) -> np.ndarray:
        """The TCP relative to the carried object's centre: as believed at the grasp, else by truth."""
        return self._grasp_offset if self._grasp_offset is not None else self.tcp() - self._centre(obj)

    def place_on(self, obj: str, target: str, drop_at_fraction: float | None = None,
                 support: tuple[Sequence[float], float] | None = None, clear_top: float | None = None,
                 settle: float | None = None) -> SkillResult:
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
                           clear_top, settle=settle)

    def place_in(self, obj: str, pallet: str, drop_at_fraction: float | None = None,
                 slot: tuple[Sequence[float], float] | None = None, clear_top: float | None = None,
                 settle: float | None = None) -> SkillResult:
        """Put the held ``obj`` into a free slot of ``pallet``, turned in the hand to the pallet's axes.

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
        # a pallet cell is barely wider than the largest object: a 5.5 cm cube turned 45 degrees is
        # 7.8 cm across, so the object is squared to the pallet's axes while carried (the camera
        # gives no yaw: the learning robot's slots lie in the desk's axes, as do its pallets)
        axes = w.pose(pallet).yaw if slot is None else 0.0
        return self._place("place_in", obj, pallet, xy + self._jitter(), goal_z, lambda: w.is_in(obj, pallet),
                           drop_at_fraction, clear_top, square_to=axes, settle=settle)

    def place_at(self, obj: str, desk: str, xy: Sequence[float], drop_at_fraction: float | None = None,
                 clear_top: float | None = None, settle: float | None = None) -> SkillResult:
        """Put the held ``obj`` down on ``desk`` at desk-relative ``xy``."""
        w = self.world
        d = w.desks[desk]
        goal_xy = np.array([d.xy[0] + xy[0], d.xy[1] + xy[1]]) + self._jitter()
        goal_z = w.desk_top + w.objects[obj].half_height
        return self._place("place_at", obj, desk, goal_xy, goal_z, lambda: w.is_at(obj, desk, xy), drop_at_fraction,
                           clear_top, settle=settle)

    def _jitter(self) -> np.ndarray:
        if self.jitter <= 0:
            return np.zeros(2)
        return np.clip(self.world.rng.normal(0.0, self.jitter, 2), -3 * self.jitter, 3 * self.jitter)

    def _fail(self, action, obj, target, note) -> SkillResult:
        t = self.world.time
        return SkillResult(False, action, obj, target, t_start=t, t_end=t, note=note, outcome=SkillOutcome.NOT_STARTED)

    def _square_turn(self, obj: str, axes: float) -> float:
        """The hand turn (rad) that squares the held ``obj`` to ``axes`` (a yaw), modulo its symmetry.

        The demonstrator knows the object's yaw; the learning robot perceives none and believes
        the object as it guessed at the grasp (square to the desk, or its ``believed_yaw``), turned
        since with the hand, so it turns only by what it believes."""
        sym = SYMMETRY.get(self.world.objects[obj].spec.shape)
        if sym is None:
            return 0.0
        yaw = self.world.pose(obj).yaw if self._grasp_offset is None else self._hand_yaw + self._grasp_yaw
        return float((axes - yaw + sym / 2) % sym - sym / 2)

    def _place(self, action: str, obj: str, target: str, goal_xy, goal_z: float, holds: Callable[[], bool],
               drop_at_fraction: float | None, clear_top: float | None = None,
               square_to: float | None = None, settle: float | None = None) -> SkillResult:
        w, pr = self.world, self.params
        t0 = w.time
        if not self.held or self.held.obj != obj:
            return self._fail(action, obj, target, f"not holding {obj!r}")
        o = w.objects[obj]
        self._go_stand(goal_xy)
        desk = w.desk_at(goal_xy) or w.nearest_desk(goal_xy)
        offset = self._carried_offset(obj)
        turn = 0.0 if square_to is None else self._square_turn(obj, square_to)
        top = clear_top if clear_top is not None else self._clear_top(desk, exclude=obj)
        carry_bottom = max(top + pr.clearance, self.tcp()[2] - offset[2] - o.half_height)
        z_carry = carry_bottom + o.half_height
        turned = _turn_xy(offset, turn)  # the offset turns with the hand about the TCP
        above = np.array([goal_xy[0], goal_xy[1], z_carry]) + turned

        def maybe_drop(s: float) -> bool:
            return drop_at_fraction is not None and s >= drop_at_fraction

        def release_at() -> np.ndarray:
            # Set down at carry speed: a slow descent (< 0.07 m/s) would read as rest to the
            # camera, and the key frame would catch the object still hovering.
            return np.array([goal_xy[0], goal_xy[1], goal_z + pr.release_gap]) + self._carried_offset(obj)

        self._hand_line([self.tcp()[0], self.tcp()[1], above[2]], pr.carry_speed)  # to the carry height
        dropped, t_release = primitives.place(self, release_at, pr.pause_before_release, pr.grip_loosen,
                                              stop=maybe_drop, turn=turn, above=above)
        self._watch = [] if settle is not None else [_Settle(obj)]
        top = self.tcp()
        self._hand_line([top[0], top[1], max(top[2] + pr.retreat_rise, z_carry + pr.retreat_above_carry)],
                        pr.approach_speed)
        self._joint_move(TUCK)  # clear of the object before it collides with the hand again
        t_rest = self._wait_rest(settle)
        ok = holds()
        outcome = SkillOutcome.DROPPED if dropped else (SkillOutcome.DONE if ok else SkillOutcome.EFFECT_NOT_HELD)
        note = {SkillOutcome.DROPPED: "dropped mid-carry", SkillOutcome.EFFECT_NOT_HELD: "effect does not hold"}.get(
            outcome, "")
        return SkillResult(bool(ok), action, obj, target, outcome=outcome, t_start=t0, t_end=w.time, t_release=t_release,
                           t_rest=t_rest, dropped=dropped, note=note)

    def _wait_rest(self, settle: float | None) -> float:
        """Wait for the released object to rest; the time it came to rest.

        ``settle`` (s): the learning robot's wait, a fixed time (it reads no speed from the
        simulator). None: the demonstrator's, judged by the object's true speed (it is the
        teacher, and its key frames need the true moment of rest)."""
        w, pr = self.world, self.params
        if settle is not None:
            t_rest = w.time
            self._hold_still(settle)
            return t_rest
        t_end = w.time + pr.max_settle
        while w.time < t_end:
            s = self._watch[0].since
            if s is not None and w.time - s >= pr.rest_confirm:
                break
            self._hold_still(1.0 / pr.physics_hz)
        t_rest = self._watch[0].since if self._watch[0].since is not None else w.time
        self._watch = []
        self._hold_still(max(0.0, pr.rest_time - (w.time - t_rest)))
        return t_rest

    def _neighbours(self, desk: str, exclude: str | None) -> list[Obstacle]:
        """What stands on ``desk`` by the simulator's truth (the demonstrator's view)."""
        out = []
        for i, o in self.world.objects.items():
            if i != exclude and self.world.object_desk(i) == desk:
                ps = self.world.pose(i)
                wall = self.params.pallet_wall if o.spec.shape == "pallet" else 0.0
                out.append(Obstacle.around(ps.x, ps.y, self.world.top_of(i), o.extent[0], o.extent[1], wall, ps.yaw))
        return out

    def _clear_top(self, desk: str, exclude: str | None) -> float:
        """The highest top of any object on ``desk`` (world z)."""
        tops = [self.world.top_of(i) for i in self.world.objects
                if i != exclude and self.world.object_desk(i) == desk]
        return max(tops, default=self.world.desk_top)
