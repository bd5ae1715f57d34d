"""When the physics may rest: objects at rest and clear of the robot need no contact solving.

The robot is driven kinematically (its joints are set every step, ``knoxel.sim.arm``), so the
physics only matters for the objects. Each world step is one of these kinds (``RestGuard.mode``):

- ``FULL``: every body is simulated: something moves near everything else, or the robot's
  hand (with its load) is within ``SimParams.rest_margin`` of every object.
- ``PART``: what moves, what the hand or its load comes within the margin of, and every object
  within the margin of those (a tower, a pallet and its contents wake together) is simulated;
  the other objects rest asleep. Anything that touches or moves gets the full physics.
- ``CARRY``: the robot carries an object clear of every other object, all of them at rest: those
  are put to sleep (Bullet solves no contact of theirs, and they do not creep), the robot and
  its load are simulated.
- ``RIDE``: a carry that has gone on for ``SimParams.rest_after`` seconds of simulated physics
  with the grasp constraint's force below ``SimParams.ride_load`` of its limit: no physics
  step; the load is held where the constraint holds it in the hand and moves with the hand
  (``Gripper.carry_rider``). Clear of everything, nothing but the constraint and the pads act on
  the load, and a constraint far below its limit neither slips nor lets the pads lose touch;
  what the simulated carry adds is the constraint's softness, the load trailing the kinematic
  hand by up to ~5 mm at carry speed (4.6 mm measured) and closing up when the hand stops. The first step that
  is not clear (or the release) simulates again from there, at the hand's velocity.
- ``SKIP``: nothing held, every object at rest and clear of the robot: no physics step at all.
  The clock, the robot's kinematic motion and the camera's recording go on as before, so the
  camera still records a frame at every ``1/fps`` of simulated time.

An object is at rest once its speed (and its rim's spin speed) stayed below
``SimParams.rest_speed`` for ``SimParams.rest_after`` seconds of simulated physics. The
margin is tested on axis-aligned bounding boxes, again whenever the hand may have moved by the
slack left beyond it (``Robot.travel`` bounds the hand's path), so the hand and its load never
come within the margin of a resting object unseen.
``SimParams.fast_rest = False`` is the reference: every step at full physics.
"""

from __future__ import annotations

import enum
from collections import Counter

import numpy as np

from knoxel.sim._quiet import pybullet as p  # not `import pybullet`: its banner would precede the CLI's one-line errors


class Mode(enum.Enum):
    FULL = "full"
    PART = "part"
    CARRY = "carry"
    RIDE = "ride"
    SKIP = "skip"


UNSIMULATED = (Mode.SKIP, Mode.RIDE)  # the steps with no physics step


class RestGuard:
    """Decides the kind of every step of one ``World`` and keeps resting objects asleep or frozen."""

    def __init__(self, world):
        self.world = world
        pr = world.params
        self.enabled = pr.fast_rest
        self.need = max(1, int(round(pr.rest_after * pr.physics_hz)))
        self.speed = pr.rest_speed
        self.margin = pr.rest_margin
        self.still: dict[int, int] = {}  # body -> consecutive simulated steps at rest
        self.resting: set[int] = set()  # bodies at rest for ``need`` steps or more
        self.asleep: set[int] = set()
        self._box: dict[int, tuple] = {}  # body -> its AABB (lo, hi), current unless _stale (asleep: always)
        self._stale = True
        self._clear: tuple | None = None  # (held body, Robot.travel, slack) when last found clear
        self.ride_load = pr.ride_load * pr.grasp_force  # N
        self._quiet: tuple[int | None, int] = (None, 0)  # (load, its consecutive simulated CARRY steps with
        # the grasp's force below ride_load)
        self.counts: Counter = Counter()  # steps per Mode, for the benchmarks
        self.last: Mode | None = None
        self._rim2: list[tuple[int, float]] = []

    def forget(self) -> None:
        """Count no object at rest any more (every body simulated until it is again): after a body
        was moved from outside the physics (``resetBasePositionAndOrientation``), which no
        simulated step has seen, or pushed by a force from outside the physics."""
        self.still.clear()
        self.resting.clear()
        self._quiet = (None, 0)
        self._stale = True
        self._clear = None
        self._sleep_all_but(None)

    def skipping(self) -> bool:
        """Whether the last step had no physics step (the next one likely has none either: the
        robot's state may wait until something reads it)."""
        return self.last in UNSIMULATED

    # ------------------------------------------------------------------ the decision
    def mode(self) -> Mode:
        if not self.enabled:
            return Mode.FULL
        w = self.world
        robot = w.robot
        held = w.objects[robot.held.obj].body if robot is not None and robot.held is not None else None
        moving = len(w.objects) - len(self.resting) - (1 if held is not None and held not in self.resting else 0)
        if moving == 0 and not self._near(robot, held):
            if held is None:
                self._quiet = (None, 0)
                return Mode.SKIP
            if self._quiet[0] == held and self._quiet[1] >= self.need:
                return Mode.RIDE
            self._sleep_all_but({held})
            return Mode.CARRY
        self._sleep_all_but(self._awake(robot, held))
        return Mode.PART if self.asleep else Mode.FULL

    def after_step(self, mode: Mode) -> None:
        """Count the step; after a simulated step, update which objects are at rest."""
        self.counts[mode] += 1
        self.last = mode
        if mode is Mode.RIDE:
            self._stale = True  # the load's box moves with the hand
        if mode in UNSIMULATED or not self.enabled:
            return
        cid = self.world.client
        self._stale = True  # the awake objects may have moved
        if mode is Mode.CARRY:
            g = self.world.robot.gripper
            held = self.world.objects[g.held.obj].body if g.held is not None else None
            if held is not None and g.load() < self.ride_load:
                self._quiet = (held, self._quiet[1] + 1 if self._quiet[0] == held else 1)
            else:
                self._quiet = (None, 0)
        else:
            self._clear = None
            self._quiet = (None, 0)
        speed2 = self.speed * self.speed
        asleep = self.asleep
        for b, rim2 in self._rims():
            if b in asleep:
                continue
            lin, ang = p.getBaseVelocity(b, physicsClientId=cid)
            at_rest = lin[0] ** 2 + lin[1] ** 2 + lin[2] ** 2 < speed2 \
                and (ang[0] ** 2 + ang[1] ** 2 + ang[2] ** 2) * rim2 < speed2
            n = self.still[b] = self.still.get(b, 0) + 1 if at_rest else 0
            if n >= self.need:
                self.resting.add(b)
            else:
                self.resting.discard(b)

    def _rims(self) -> list[tuple[int, float]]:
        """(body, squared half of its largest extent) of every object: its rim's lever for spin."""
        if len(self._rim2) != len(self.world.objects):
            self._rim2 = [(o.body, (max(o.extent) / 2) ** 2) for o in self.world.objects.values()]
        return self._rim2

    # ------------------------------------------------------------------ geometry
    def _boxes(self) -> dict[int, tuple]:
        """Every object's AABB; a sleeping object's has not changed since it fell asleep."""
        if self._stale or len(self._box) != len(self.world.objects):
            cid = self.world.client
            if self.world.robot is not None:
                self.world.robot.sync()  # a riding load is where the hand is
            for o in self.world.objects.values():
                if o.body not in self.asleep or o.body not in self._box:
                    self._box[o.body] = p.getAABB(o.body, physicsClientId=cid)
            self._stale = False
        return self._box

    def _robot_boxes(self, robot, held: int | None) -> list[tuple]:
        """AABBs of the robot: one around the links that grasp and what they hold, one per other
        link and the base (they touch nothing by their collision groups, but a grasped-then-placed
        object's collision pairs with them are enabled again)."""
        cid = self.world.client
        robot.sync()
        boxes = [p.getAABB(robot.arm, link, physicsClientId=cid) for link in robot.touch_links]
        if held is not None:
            boxes.append(p.getAABB(held, physicsClientId=cid))
        hand = ([min(b[0][k] for b in boxes) for k in range(3)], [max(b[1][k] for b in boxes) for k in range(3)])
        rest = [p.getAABB(robot.arm, link, physicsClientId=cid) for link in robot.other_links]
        return [hand, p.getAABB(robot.base_body, physicsClientId=cid), *rest]

    def _near(self, robot, held: int | None) -> bool:
        """Whether the robot (its hand, its load, any link, its base) comes within the margin of another object's box.

        The boxes are measured again only once the hand may have moved (``Robot.travel``, a bound
        on its path) by the slack they had beyond the margin when last measured."""
        if robot is None:
            return False
        if self._clear is not None and self._clear[0] == held and robot.travel - self._clear[1] < self._clear[2]:
            return False
        r = np.array(self._robot_boxes(robot, held))  # (m, 2, 3): lo, hi
        o = np.array([box for body, box in self._boxes().items() if body != held]).reshape(-1, 2, 3)
        # per pair, the largest separation along some axis, a lower bound of their distance; the least over pairs
        sep = np.maximum(o[:, None, 0] - r[None, :, 1], r[None, :, 0] - o[:, None, 1]).max(axis=2)
        gap = float(sep.min()) if sep.size else float("inf")
        if gap < self.margin:
            self._clear = None
            return True
        self._clear = (held, robot.travel, gap - self.margin)
        return False

    def _awake(self, robot, held: int | None) -> set[int]:
        """The objects to simulate: every one not at rest, the load, and every object within the
        margin of the hand or of another awake object (a chain of touching boxes: a tower, a
        pallet and what is in it wake together)."""
        if not self.resting:  # every object is awake anyway: no box need be measured
            return {o.body for o in self.world.objects.values()}
        boxes = self._boxes()
        awake = {b for b in boxes if b not in self.resting}
        queue = [boxes[b] for b in awake]
        if held is not None:
            awake.add(held)
        if robot is not None:
            queue += self._robot_boxes(robot, held)
        m = self.margin
        others = [b for b in boxes if b not in awake]
        while queue and others:
            lo, hi = queue.pop()
            keep = []
            for b in others:
                olo, ohi = boxes[b]
                if (olo[0] <= hi[0] + m and ohi[0] >= lo[0] - m and olo[1] <= hi[1] + m and ohi[1] >= lo[1] - m
                        and olo[2] <= hi[2] + m and ohi[2] >= lo[2] - m):
                    awake.add(b)
                    queue.append(boxes[b])
                else:
                    keep.append(b)
            others = keep
        return awake

    # ------------------------------------------------------------------ sleeping objects
    def _sleep_all_but(self, awake: set[int] | None) -> None:
        """Put every object not in ``awake`` to sleep and wake those in it (None: wake all)."""
        cid = self.world.client
        for o in self.world.objects.values():
            b = o.body
            if awake is None or b in awake:
                if b in self.asleep:
                    p.changeDynamics(b, -1, activationState=p.ACTIVATION_STATE_WAKE_UP
                                     | p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
                    self.asleep.discard(b)
            elif b not in self.asleep:
                p.changeDynamics(b, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING | p.ACTIVATION_STATE_SLEEP,
                                 physicsClientId=cid)
                self.asleep.add(b)
