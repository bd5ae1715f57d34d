"""Stand choice from one shortest-path tree picks what a path search per candidate pose picks."""

from __future__ import annotations

import math

import numpy as np

from knoxel.sim import SimParams, build_reproduction
from knoxel.sim.base import _wrap


def _length(path) -> float:
    return sum(float(np.linalg.norm(q - p)) for p, q in zip(path, path[1:]))


def test_path_lengths_from_one_tree_equal_one_search_per_goal(exp2):
    with build_reproduction(exp2, SimParams()) as world:
        robot = world.robot
        for start in (robot.base.xy, np.array([3.0, -1.2]), np.array([-0.9, 0.0])):
            length = robot._path_lengths(start)
            for desk in world.desks:
                for pose in robot.stand_poses(desk, world.desks[desk].xy):
                    assert math.isclose(length(pose.xy), _length(robot._plan_path(start, pose.xy)), abs_tol=1e-9)


def test_the_chosen_stand_is_the_cheapest_by_a_search_per_candidate(exp2):
    with build_reproduction(exp2, SimParams()) as world:
        robot = world.robot
        pr = world.params
        for desk in world.desks:
            for obj in world.objects:
                xy = world.pose(obj).xy
                if world.object_desk(obj) != desk:
                    continue
                ok = [b for b in robot.stand_poses(desk, xy) if robot.reaches(xy, b)]
                best = min(ok, key=lambda b: _length(robot._plan_path(robot.base.xy, b.xy))
                           + pr.turn_cost * abs(_wrap(b.yaw - robot.base.yaw)))
                assert robot.choose_stand(desk, [xy]) == best
