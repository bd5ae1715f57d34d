"""The Panda's two-finger gripper: it closes until its pads touch, and holds only while both do.

Why a contact-gated constraint and not friction alone: the arm is driven kinematically (its
joint states are reset every physics step, ``knoxel.sim.arm``), so a finger has no force
limit the solver could balance against friction; a pure friction grip either crushes through
the object or lets it slide out, whichever way the penetration happens to resolve. So each
finger closes until it touches an object and stops there (it is never driven through it), a
fixed constraint between the hand and the object forms only when BOTH pads touch the same
object, and it is removed as soon as either pad stops touching (checked after every physics
step while holding). Hand-object collisions stay on throughout: a bad approach pushes the
object, and fingers that close on nothing hold nothing.

Touch is pybullet's closest distance between a finger link's collision shape and an object's,
computed on demand (``getClosestPoints``): the same narrow phase as ``getContactPoints``,
but not tied to the last solved step, which ``knoxel.sim.rest`` may skip for bodies at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

from knoxel.sim._quiet import pybullet as p  # not `import pybullet`: its banner would precede the CLI's one-line errors

FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
FINGER_LINKS = ("panda_leftfinger", "panda_rightfinger")


@dataclass
class Held:
    """What the gripper holds: the object's id, the constraint, the grip width (m) and the
    object's centre-of-mass frame in the hand's frame the constraint holds it at."""

    obj: str
    constraint: int
    width: float
    in_hand: tuple  # (position, quaternion)


class Gripper:
    """The fingers of one arm (``body`` in pybullet client ``cid``), holding by contact.

    ``objects`` maps object ids to their pybullet bodies (what the pads may touch);
    ``tcp_link`` is the link the grasp constraint ties the object to; ``touch`` (m) the
    largest pad-object distance that counts as still touching while holding (a closing finger
    stops at real contact, distance 0); ``max_force`` (N) the constraint's
    strength (pulled harder, it slips, the pads lose touch and it breaks).
    """

    def __init__(self, body: int, cid: int, finger_links: tuple[int, int], tcp_link: int,
                 objects: Callable[[], Mapping[str, int]], touch: float, max_force: float):
        self.body, self.cid = body, cid
        self.links, self.tcp_link = finger_links, tcp_link
        self.objects, self.touch, self.max_force = objects, touch, max_force
        self.stops: list[float | None] = [None, None]  # where each finger stopped at a touch (joint value)
        self.on: list[str | None] = [None, None]  # what each finger stopped on in the last close
        self.closing = False
        self.held: Held | None = None
        self.lost: str | None = None  # the object the grasp last let go of by itself
        self.riding = False  # the held object follows the hand rigidly, unsimulated (``carry_rider``)

    # ------------------------------------------------------------------ what the pads feel
    def penetration(self, finger: int) -> tuple[str, float] | None:
        """The object finger ``finger`` is in contact with and how deep (m, >= 0); None if none."""
        link = self.links[finger]
        hits = [(-q[8], i) for i, b in self.objects().items()
                for q in p.getClosestPoints(self.body, b, 0.0, linkIndexA=link, physicsClientId=self.cid)]
        if not hits:
            return None
        depth, obj = max(hits)
        return obj, max(0.0, depth)

    def pad_touches(self, finger: int, obj: str) -> bool:
        b = self.objects()[obj]
        return bool(p.getClosestPoints(self.body, b, self.touch, linkIndexA=self.links[finger],
                                       physicsClientId=self.cid))

    # ------------------------------------------------------------------ commands
    def fingers(self, opening: float) -> tuple[float, float]:
        """The joint targets of both fingers for a commanded ``opening``: a finger that touched stays there."""
        return tuple(opening if s is None else max(opening, s) for s in self.stops)  # type: ignore[return-value]

    def start_closing(self) -> None:
        self.stops, self.on, self.closing = [None, None], [None, None], True

    def open(self) -> None:
        """Let go (if holding) and stop closing; each finger stays where it stopped until the
        commanded opening passes it (it is never snapped through what it touched)."""
        self.release()
        self.closing = False

    def after_step(self, opening: float) -> None:
        """After a physics step: a closing finger that now touches stops; a grasp whose pad lost touch breaks."""
        if self.closing:
            for k in (0, 1):
                if self.stops[k] is None:
                    hit = self.penetration(k)
                    if hit is not None:  # stop at the surface: a finger driven in would push the object away
                        self.on[k], depth = hit
                        self.stops[k] = opening + depth
        elif self.held is None:
            # a finger opened past where it stopped follows the command again
            self.stops = [None if s is None or opening >= s else s for s in self.stops]
        if self.held is not None and not all(self.pad_touches(k, self.held.obj) for k in (0, 1)):
            self.lost = self.held.obj
            self.release()

    def grasp(self, width: float) -> str | None:
        """At the end of a close: tie the object both pads touch to the hand; None if there is none."""
        self.closing = False
        # both fingers must have stopped on the same object by contact while closing (not merely be near it)
        obj = self.on[0]
        if obj is None or self.on[1] != obj or not all(self.pad_touches(k, obj) for k in (0, 1)):
            return None
        cid, body = self.cid, self.objects()[obj]
        ls = p.getLinkState(self.body, self.tcp_link, computeForwardKinematics=True, physicsClientId=cid)
        cpos, corn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        inv_pos, inv_orn = p.invertTransform(ls[0], ls[1])
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, cpos, corn)
        c = p.createConstraint(self.body, self.tcp_link, body, -1, p.JOINT_FIXED, [0, 0, 0], rel_pos, [0, 0, 0],
                               parentFrameOrientation=rel_orn, childFrameOrientation=[0, 0, 0, 1],
                               physicsClientId=cid)
        p.changeConstraint(c, maxForce=self.max_force, physicsClientId=cid)
        self.held, self.lost = Held(obj=obj, constraint=c, width=width, in_hand=(rel_pos, rel_orn)), None
        return obj

    def release(self) -> None:
        """Remove the grasp constraint (the fingers stay where they are)."""
        if self.held is not None:
            p.removeConstraint(self.held.constraint, physicsClientId=self.cid)
            self.held = None
        self.riding = False

    # ------------------------------------------------------------------ an unsimulated carry
    def load(self) -> float:
        """The force (N) the grasp constraint applied in the last simulated step."""
        f = p.getConstraintState(self.held.constraint, physicsClientId=self.cid)
        return (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) ** 0.5

    def carry_rider(self) -> None:
        """Put the riding object where the constraint holds it in the hand, moving with the hand.

        Called whenever the arm's state is written into pybullet (``Arm.sync``), so the object is
        wherever the hand is when anything reads either. The velocity is the hand frame's at the
        object's centre of mass, so a simulated step after the ride goes on from the carry's motion."""
        if not self.riding or self.held is None:
            return
        cid = self.cid
        ls = p.getLinkState(self.body, self.tcp_link, computeLinkVelocity=True, computeForwardKinematics=True,
                            physicsClientId=cid)
        pos, orn = p.multiplyTransforms(ls[0], ls[1], *self.held.in_hand)
        v, w = ls[6], ls[7]
        r = (pos[0] - ls[0][0], pos[1] - ls[0][1], pos[2] - ls[0][2])
        lin = (v[0] + w[1] * r[2] - w[2] * r[1], v[1] + w[2] * r[0] - w[0] * r[2], v[2] + w[0] * r[1] - w[1] * r[0])
        body = self.objects()[self.held.obj]
        p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=cid)
        p.resetBaseVelocity(body, lin, w, physicsClientId=cid)

    @property
    def holding(self) -> str | None:
        return self.held.obj if self.held else None


def joints_by_name(body: int, cid: int) -> tuple[dict[str, int], dict[str, int]]:
    """(joint name -> index, child link name -> index) of a loaded URDF."""
    joints, links = {}, {}
    for j in range(p.getNumJoints(body, physicsClientId=cid)):
        info = p.getJointInfo(body, j, physicsClientId=cid)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    return joints, links
