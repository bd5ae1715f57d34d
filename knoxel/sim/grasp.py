"""How the hand is set for a top-down grasp: its yaw and opening, clear of the neighbours.

The Panda hand is 21 cm long along the fingers' axis and 7 cm across, and at a grasp its
underside is only 1.5 cm above the grasped object's top. An object standing 10 cm from a tower
was grasped with the fingers pointing at the tower; the hand's end caught the tower's top and
knocked it over. The fingers hang below the hand, their tips 3 cm below the object's top: a
cylinder standing 4 cm from a pallet as tall as itself was approached with a finger over the
pallet's wall; the finger landed on the wall and the hand closed on nothing. So both are
checked: the hand's footprint against what is taller than its underside, the fingers' (at the
approach opening) against what is taller than their tips. A cube or a cylinder can be gripped
both ways, so the robot turns the hand a quarter where that keeps it clear, and opens the fingers
less (down to a smaller play) where neither way is clear at the full opening. Pure functions of
positions and extents: the learning robot passes what its camera perceives, the demonstrator the
simulator's truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

# Measured with pybullet on franka_panda/panda.urdf, hand pointing down, about the TCP
# (panda_grasptarget); tests/sim/test_grasp.py measures them again from the links' AABBs.
# The panda_hand link: +-0.108 m along the finger axis, +-0.036 m across, underside 0.035 m above the TCP.
HAND_HALF_SPAN = 0.108
HAND_HALF_WIDTH = 0.036
HAND_BOTTOM_ABOVE_TCP = 0.035
# Each finger link (panda_leftfinger / panda_rightfinger): its outer face 0.0304 m beyond the finger
# joint's opening along the finger axis, +-0.0145 m across, its tip 0.0112 m below the TCP.
FINGER_OUTER_BEYOND_OPENING = 0.0304
FINGER_HALF_WIDTH = 0.0145
FINGER_TIP_BELOW_TCP = 0.0112


@dataclass(frozen=True)
class Obstacle:
    """Something standing near a grasp: its centre (world xy), top (world z) and a radius that
    contains its footprint whatever its yaw (half its horizontal diagonal).

    A pallet (``wall`` > 0, its wall thickness) is hollow: only its four walls, of half extents
    ``half_x`` x ``half_y`` turned by ``yaw``, stand up; the fingers may reach inside them."""

    x: float
    y: float
    top: float
    radius: float
    half_x: float = 0.0
    half_y: float = 0.0
    yaw: float = 0.0
    wall: float = 0.0

    @classmethod
    def around(cls, x: float, y: float, top: float, size_x: float, size_y: float, wall: float = 0.0,
               yaw: float = 0.0) -> "Obstacle":
        """An object of horizontal extent ``size_x`` x ``size_y`` centred at (x, y); solid
        (``wall`` 0: yaw unknown, its circle) or a pallet of that wall thickness turned by ``yaw``."""
        return cls(float(x), float(y), float(top), math.hypot(size_x, size_y) / 2, size_x / 2, size_y / 2,
                   float(yaw), float(wall))


def finger_axis(hand_yaw: float) -> tuple[float, float]:
    """The world direction the fingers open along for a hand turned by ``hand_yaw`` (pointing down:
    Euler (pi, 0, yaw) maps the hand's y axis to (sin yaw, -cos yaw))."""
    return math.sin(hand_yaw), -math.cos(hand_yaw)


def _rect(cx: float, cy: float, ux: float, uy: float, half_u: float, half_v: float) -> np.ndarray:
    """The corners of a rectangle centred at (cx, cy), ``half_u`` along unit (ux, uy), ``half_v`` across."""
    u, v = np.array([ux, uy]) * half_u, np.array([-uy, ux]) * half_v
    c = np.array([cx, cy])
    return np.array([c + u + v, c - u + v, c - u - v, c + u - v])


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-18), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def convex_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The gap (m) between two convex polygons (corners in order); when they overlap, minus the
    least depth by which one would have to move out of the other (the separating axes' overlap)."""
    overlap = math.inf
    for poly in (a, b):
        for k in range(len(poly)):
            edge = poly[(k + 1) % len(poly)] - poly[k]
            n = np.array([-edge[1], edge[0]]) / max(float(np.linalg.norm(edge)), 1e-18)
            pa, pb = a @ n, b @ n
            sep = max(pb.min() - pa.max(), pa.min() - pb.max())
            if sep > 0:  # disjoint: the exact gap is between a corner of one and an edge of the other
                return _disjoint_gap(a, b)
            overlap = min(overlap, -sep)
    return -overlap


def _disjoint_gap(a: np.ndarray, b: np.ndarray) -> float:
    return min(_point_segment(p, q[k], q[(k + 1) % len(q)])
               for p, q in [*((p, b) for p in a), *((p, a) for p in b)] for k in range(len(q)))


def _walls(o: Obstacle) -> list[np.ndarray]:
    """A pallet's four walls as world rectangles."""
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    hx, hy, w = o.half_x, o.half_y, o.wall
    out = []
    for (u, v), (au, av) in (((hx - w / 2, 0.0), (w / 2, hy)), ((-hx + w / 2, 0.0), (w / 2, hy)),
                             ((0.0, hy - w / 2), (hx, w / 2)), ((0.0, -hy + w / 2), (hx, w / 2))):
        out.append(_rect(o.x + c * u - s * v, o.y + s * u + c * v, c, s, au, av))
    return out


def _gap(footprint: np.ndarray, o: Obstacle) -> float:
    """The gap between a footprint (rectangle corners) and an obstacle: its walls, or its circle."""
    if o.wall > 0:
        return min(convex_gap(footprint, w) for w in _walls(o))
    centre = np.array([o.x, o.y])
    edges = [(footprint[(k + 1) % 4] - footprint[k], centre - footprint[k]) for k in range(4)]
    sides = [e[0] * d[1] - e[1] * d[0] for e, d in edges]  # which side of each edge the centre lies on
    inside = all(s >= 0 for s in sides) or all(s <= 0 for s in sides)
    d = min(_point_segment(centre, footprint[k], footprint[(k + 1) % 4]) for k in range(4))
    return (-d if inside else d) - o.radius


def clearance(centre: Sequence[float], hand_yaw: float, half_span: float, half_width: float, floor: float,
              obstacles: Iterable[Obstacle]) -> float:
    """The least horizontal gap (m) between a footprint ``half_span`` along the finger axis and
    ``half_width`` across, at ``centre``, and any obstacle whose top is above ``floor`` (world z);
    negative when they overlap, inf when none is that high."""
    ux, uy = finger_axis(hand_yaw)
    footprint = _rect(float(centre[0]), float(centre[1]), ux, uy, half_span, half_width)
    return min((_gap(footprint, o) for o in obstacles if o.top > floor), default=math.inf)


def hand_clearance(centre: Sequence[float], hand_yaw: float, hand_bottom: float, obstacles: Iterable[Obstacle]) -> float:
    """The hand's clearance (``clearance``) from what is taller than its underside ``hand_bottom``."""
    return clearance(centre, hand_yaw, HAND_HALF_SPAN, HAND_HALF_WIDTH, hand_bottom, obstacles)


def finger_clearance(centre: Sequence[float], hand_yaw: float, opening: float, tcp_z: float,
                     obstacles: Iterable[Obstacle]) -> float:
    """The open fingers' clearance (both fingers and the gap between them, at ``opening`` per
    finger) from what is taller than their tips, with the TCP at height ``tcp_z``."""
    return clearance(centre, hand_yaw, opening + FINGER_OUTER_BEYOND_OPENING, FINGER_HALF_WIDTH,
                     tcp_z - FINGER_TIP_BELOW_TCP, obstacles)


@dataclass(frozen=True)
class HandSetting:
    """The hand's yaw (rad) and each finger's opening from the centre (m) for a grasp."""

    yaw: float
    opening: float


def choose_grasp(preferred: float, quarter_turn_ok: bool, centre: Sequence[float], tcp_z: float, width: float,
                 obstacles: Sequence[Obstacle], hand_margin: float, finger_margin: float, plays: Sequence[float],
                 max_opening: float) -> HandSetting:
    """The first setting clear of every obstacle by its margin, in this order: each finger play of
    ``plays`` (largest first), at ``preferred`` and then (for a grip of equal width both ways)
    turned a quarter; where none is clear, the one with the most room.

    ``tcp_z``: the TCP's height at the grasp; ``width``: the grip width (m)."""
    turned = math.atan2(math.cos(preferred), -math.sin(preferred))  # preferred + pi / 2, wrapped
    yaws = [preferred, turned] if quarter_turn_ok else [preferred]
    hand = {y: hand_clearance(centre, y, tcp_z + HAND_BOTTOM_ABOVE_TCP, obstacles) - hand_margin for y in yaws}
    best, best_room = None, -math.inf
    for play in sorted(plays, reverse=True):
        opening = min(max_opening, width / 2 + play)
        for y in yaws:
            room = min(hand[y], finger_clearance(centre, y, opening, tcp_z, obstacles) - finger_margin)
            if room >= 0:
                return HandSetting(y, opening)
            if room > best_room + 1e-9:
                best, best_room = HandSetting(y, opening), room
    return best
