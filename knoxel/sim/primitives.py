"""Motion primitives of the Panda hand on poses, after ravens' ``tasks/primitives.py``.

A primitive is a callable on world poses: it moves the hand, opens or closes the gripper
(``knoxel.sim.gripper``), and reports what the gripper felt; it knows nothing of scenes,
desks or beliefs (the skills of ``knoxel.sim.robot`` choose the poses). The robot it moves is
a ``knoxel.sim.robot.Robot`` (its hand lines, its gripper).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from knoxel.sim.arm import FINGER_OPEN


@dataclass(frozen=True)
class GraspPose:
    """A top-down grasp: the TCP at ``at`` (world xyz), from ``above`` (world xyz), the fingers opened
    to ``opening`` (m, each from the centre) around an object ``width`` (m) across."""

    at: np.ndarray
    above: np.ndarray
    opening: float
    width: float


def pick(robot, pose: GraspPose) -> tuple[str | None, np.ndarray]:
    """Approach from above, descend, close until both pads touch (or the fingers shut), lift.

    Returns the object the gripper holds afterwards (from its pads; None for a miss: the
    fingers open again, so the hand lifts empty) and the TCP where the fingers closed."""
    pr = robot.params
    # open at least as wide as a finger still stands from the last grasp, so that none is left
    # behind (it would jump inward when the close starts)
    opening = max([pose.opening] + [s for s in robot.gripper.stops if s is not None])
    robot._hand_line(pose.above, pr.approach_speed, finger=opening)
    robot._hand_line(pose.at, pr.approach_speed * pr.grasp_descent_factor)
    robot.gripper.start_closing()
    # close fully: each finger stops where it touches, so an object off-centre is still met by both
    robot._hand_line(robot.tcp(), pr.approach_speed, finger=0.0)
    closed_at = robot.tcp()
    held = robot._attach(pose.width)
    if held is None:
        robot.gripper.open()
        robot._hand_line(robot.tcp(), pr.approach_speed, finger=min(FINGER_OPEN, opening))
    robot._hand_line(pose.above, pr.carry_speed)
    return robot.holding, closed_at


def place(robot, release_at: Callable[[], np.ndarray], pause: float, loosen: float, stop: Callable[[float], bool] | None = None,
          turn: float = 0.0, above=None) -> tuple[bool, float]:
    """Carry to ``above`` (turning the hand by ``turn``), set down at ``release_at()`` (asked after the
    carry), open each finger by ``loosen``.

    ``stop(s)`` may end the carry early (an injected drop: the grasp is released there).
    Returns (the carry ended early or the grasp let go by itself, the release time)."""
    pr = robot.params
    dropped = False
    if above is not None:
        def stopped(s: float) -> bool:
            return robot.holding is None or (stop is not None and stop(s))
        dropped = not robot._hand_line(above, pr.carry_speed, on_progress=stopped, turn=turn)
    if not dropped and robot.holding is not None:
        robot._hand_line(release_at(), pr.carry_speed)
        robot._hold_still(pause)
    dropped = dropped or robot.holding is None
    t_release = robot._release()
    robot._loosen(loosen)
    return dropped, t_release
