"""The mobile base: where to stand at a desk, and paths around the desks.

Working poses lie along the four sides of a desk, ``SimParams.stand_off`` from its edge and
facing it; the robot picks one that reaches every point it needs (both ends of a carry when
one does), with the shortest base path. Paths go around the desks' grown footprints over
their corners (Dijkstra); the base follows them with a minimum-jerk profile.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

@dataclass
class BasePose:
    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


MIN_JERK_PEAK = 1.875  # peak speed of a minimum-jerk profile over its mean speed


def _min_jerk(tau: float) -> float:
    tau = min(1.0, max(0.0, tau))
    return tau ** 3 * (10 - 15 * tau + 6 * tau * tau)


def _turn_xy(v, angle: float) -> np.ndarray:
    """``v`` (xyz) with its xy turned by ``angle`` (rad) about the vertical."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]], dtype=float)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class BaseMotion:
    """Base motion and stand choice of a ``Robot`` (a mixin: the robot holds the state it uses)."""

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
        with the shortest base path from where the robot is.

        The paths from here to every candidate come from one shortest-path tree (``_path_lengths``),
        not one search per candidate."""
        for need in (xys, xys[:1]):
            ok = [b for b in self.stand_poses(desk_id, need[0]) if all(self.reaches(xy, b) for xy in need)]
            if ok:
                length = self._path_lengths(self.base.xy)

                def cost(b: BasePose) -> float:
                    return length(b.xy) + self.params.turn_cost * abs(_wrap(b.yaw - self.base.yaw))
                return min(ok, key=cost)
        return self.stand_poses(desk_id, xys[0])[0]

    def reaches(self, xy, base: BasePose | None = None) -> bool:
        b = base or self.base
        d = np.asarray(xy[:2]) - b.xy
        r = float(np.linalg.norm(d))
        ang = abs(_wrap(math.atan2(d[1], d[0]) - b.yaw))
        pr = self.params
        return pr.reach_min <= r <= pr.reach_max and ang < math.radians(pr.reach_angle)

    def _corners(self) -> list[np.ndarray]:
        """The waypoints of base paths: the corners of every desk's ring, grown by the base's margin."""
        w, pr = self.world, self.params
        out = []
        for did in w.desks:
            lo, hi = w.desk_rect(did, pr.stand_off + pr.path_margin / 2)
            out += [np.array(c) for c in ((lo[0], lo[1]), (lo[0], hi[1]), (hi[0], lo[1]), (hi[0], hi[1]))]
        return out

    def _tree(self, a, goal=None) -> tuple[list[np.ndarray], dict[int, float], dict[int, int]]:
        """Dijkstra from ``a`` (node 0) over the corners; with a ``goal`` (node 1), it stops there."""
        w, pr = self.world, self.params
        grow = pr.base_size / 2 + pr.path_margin
        nodes = [np.asarray(a, float), *([] if goal is None else [np.asarray(goal, float)]), *self._corners()]
        target = None if goal is None else 1
        dist = {0: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, 0)]
        while heap:
            dd, i = heapq.heappop(heap)
            if i == target:
                break
            if dd > dist.get(i, math.inf):
                continue
            for j in range(len(nodes)):
                if j != i and w.path_clear(nodes[i], nodes[j], grow):
                    nd = dd + float(np.linalg.norm(nodes[i] - nodes[j]))
                    if nd < dist.get(j, math.inf):
                        dist[j], prev[j] = nd, i
                        heapq.heappush(heap, (nd, j))
        return nodes, dist, prev

    def _path_lengths(self, a) -> Callable[[Sequence[float]], float]:
        """Length of the shortest base path from ``a`` to any goal, from one tree of paths from ``a``:
        a goal joins the tree at the node it sees with the least length in all (straight when
        nothing sees it, as ``_plan_path`` goes)."""
        w, pr = self.world, self.params
        grow = pr.base_size / 2 + pr.path_margin
        nodes, dist, _ = self._tree(a)
        a = nodes[0]

        def length(b) -> float:
            b = np.asarray(b, float)
            if w.path_clear(a, b, grow):
                return float(np.linalg.norm(b - a))
            best = math.inf
            for i, d in dist.items():
                if i and w.path_clear(nodes[i], b, grow):
                    best = min(best, d + float(np.linalg.norm(b - nodes[i])))
            return best if best < math.inf else float(np.linalg.norm(b - a))
        return length

    def _plan_path(self, a, b) -> list[np.ndarray]:
        """A base path from a to b around the desks (shortest over desk-ring corners)."""
        w, pr = self.world, self.params
        grow = pr.base_size / 2 + pr.path_margin
        if w.path_clear(a, b, grow):
            return [np.asarray(a), np.asarray(b)]
        nodes, _, prev = self._tree(a, goal=b)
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
        # the arm's joints stayed put, so the hand (and what it holds) turned with the base. Left
        # at its old world yaw, the next hand line asked for a turn the held-hand IK refuses, went
        # position-only and carried the object with the hand tilted (a prism fell on its side)
        self._hand_yaw = _wrap(self._hand_yaw + dyaw)
        if self._grasp_offset is not None:
            self._grasp_offset = _turn_xy(self._grasp_offset, dyaw)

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
            self._stow()
        self._drive(best)
        self.desk = desk
