"""Which way the hand turns for a top-down grasp: keep the Panda hand clear of the neighbours.

The Panda hand is 21 cm long along the fingers' axis and 7 cm across, and at a grasp its
underside is only 1.5 cm above the grasped object's top. An object standing 10 cm from a tower
was grasped with the fingers pointing at the tower; the hand's end caught the tower's top and
knocked it over. A cube or a cylinder can be gripped both ways, so the robot turns the hand a
quarter where that keeps it clear. Pure functions of positions and extents: the learning robot
passes what its camera perceives, the demonstrator the simulator's truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

# The panda_hand link's AABB about the TCP (panda_grasptarget), hand pointing down, as pybullet
# reports it for franka_panda/panda.urdf: +-0.108 m along the finger axis, +-0.036 m across,
# its underside 0.035 m above the TCP.
HAND_HALF_SPAN = 0.108
HAND_HALF_WIDTH = 0.036
HAND_BOTTOM_ABOVE_TCP = 0.035


@dataclass(frozen=True)
class Obstacle:
    """Something standing near a grasp: its centre (world xy), top (world z) and a radius that
    contains its footprint whatever its yaw (half its horizontal diagonal)."""

    x: float
    y: float
    top: float
    radius: float

    @classmethod
    def around(cls, x: float, y: float, top: float, size_x: float, size_y: float) -> "Obstacle":
        """An object of horizontal extent ``size_x`` x ``size_y`` centred at (x, y), yaw unknown."""
        return cls(float(x), float(y), float(top), math.hypot(size_x, size_y) / 2)


def finger_axis(hand_yaw: float) -> tuple[float, float]:
    """The world direction the fingers open along for a hand turned by ``hand_yaw`` (pointing down:
    Euler (pi, 0, yaw) maps the hand's y axis to (sin yaw, -cos yaw))."""
    return math.sin(hand_yaw), -math.cos(hand_yaw)


def hand_clearance(centre: Sequence[float], hand_yaw: float, hand_bottom: float, obstacles: Iterable[Obstacle]) -> float:
    """The least horizontal gap (m) between the hand's footprint at ``centre`` and any obstacle
    whose top is above the hand's underside; negative when they overlap, inf when none is that high."""
    ux, uy = finger_axis(hand_yaw)
    best = math.inf
    for o in obstacles:
        if o.top <= hand_bottom:
            continue
        dx, dy = o.x - centre[0], o.y - centre[1]
        along, across = abs(dx * ux + dy * uy), abs(-dx * uy + dy * ux)
        gap = math.hypot(max(along - HAND_HALF_SPAN, 0.0), max(across - HAND_HALF_WIDTH, 0.0))
        if along <= HAND_HALF_SPAN and across <= HAND_HALF_WIDTH:
            gap = -min(HAND_HALF_SPAN - along, HAND_HALF_WIDTH - across)
        best = min(best, gap - o.radius)
    return best


def choose_hand_yaw(preferred: float, quarter_turn_ok: bool, centre: Sequence[float], hand_bottom: float,
                    obstacles: Sequence[Obstacle], margin: float) -> float:
    """``preferred`` unless the hand would come within ``margin`` of an obstacle there and a quarter
    turn (allowed for a grip of equal width both ways) leaves it more room."""
    if not quarter_turn_ok:
        return preferred
    here = hand_clearance(centre, preferred, hand_bottom, obstacles)
    if here >= margin:
        return preferred
    turned = preferred + math.pi / 2
    turned = math.atan2(math.sin(turned), math.cos(turned))
    return turned if hand_clearance(centre, turned, hand_bottom, obstacles) > here else preferred
