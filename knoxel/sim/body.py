"""The learning robot's body: all it has of the simulated world, and nothing that gives a true pose.

The executor (``knoxel.execution``) gets a ``Body``, never the ``World`` or the ``Robot``:
its camera (``look``), its own state (desk, base position, what the gripper holds, the
clock), the fixed furniture it was told about (desks, desk height, pallet wall), and its
skills, each of which takes *where* to act from the caller, as the camera perceived it. A
skill reports only what the robot itself knows (an ``Act`` with a ``SkillOutcome``): whether it
could start, whether the fingers closed on nothing (both pads must touch, ``knoxel.sim.gripper``),
whether the grasp let go, and why. Whether its effect holds is for the caller to see with the
camera; after a put-down the body waits a fixed time (``SimParams.blind_settle``), never reading
the simulator's speeds.
The physics world stays behind this interface, on the simulator's side.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from knoxel.scenario import Desk
from knoxel.sim.grasp import Obstacle
from knoxel.sim.desk_cameras import DeskCameras
from knoxel.sim.outcome import SkillOutcome
from knoxel.sim.reproduction import Memory, perceive_scene
from knoxel.sim.robot import Robot
from knoxel.sim.vision_params import VisionParams
from knoxel.sim.world import World


@dataclass(frozen=True)
class Act:
    """What the robot knows of a skill it ran: how it ended (``SkillOutcome``, never
    ``EFFECT_NOT_HELD``: that is the simulator's verdict) and why (``note``)."""

    outcome: SkillOutcome
    note: str = ""

    @property
    def started(self) -> bool:
        return self.outcome is not SkillOutcome.NOT_STARTED

    @property
    def dropped(self) -> bool:
        return self.outcome is SkillOutcome.DROPPED


def _act(result) -> Act:
    # the skill's truth verdict (``result.ok``, ``EFFECT_NOT_HELD``) stays here: the robot does not know it
    if result.outcome is SkillOutcome.EFFECT_NOT_HELD:
        return Act(SkillOutcome.DONE)
    return Act(result.outcome, result.note)


class Body:
    """The learning robot's sensors, state and skills in one ``World`` (held privately)."""

    def __init__(self, world: World, robot: Robot, vision: VisionParams | None = None):
        """``vision``: the camera (default: the measured one); ``model="eq2"``: true centres plus noise."""
        vision = vision or VisionParams()
        self.camera: str = vision.model  # which camera the robot has (VisionParams.model)
        self.__cameras = DeskCameras(world, vision) if vision.model == "rendered" else None
        self.__memory = Memory()
        self.__world = world
        self.__robot = robot
        self.desks: dict[str, Desk] = dict(world.desks)
        self.desk_top: float = world.desk_top
        self.pallet_wall: float = world.params.pallet_wall
        self.__colours: dict | None = None
        self.__settle = world.params.blind_settle

    # ------------------------------------------------------------------ the robot's own state
    @property
    def time(self) -> float:
        return self.__world.time

    @property
    def desk(self) -> str:
        return self.__robot.desk

    @property
    def holding(self) -> str | None:
        return self.__robot.holding

    @property
    def base_xy(self) -> np.ndarray:
        return self.__robot.base.xy.copy()

    # ------------------------------------------------------------------ senses
    def look(self, sigma: float, seed: int, n_frames: int, fps: float, colours: bool = True) -> pd.DataFrame:
        """The scene as the camera perceives it now (``knoxel.sim.perceive_scene``).

        ``colours=False``: positions only are perceived afresh; the colours are those of the last
        look that rendered them (rendering the desk views is most of a look's cost, and a look
        that only checks where things are needs no colour). With the measured camera an object
        not perceived in this look is where it was last seen (``seen`` false, ``last_seen``)."""
        if self.__cameras is not None:
            return perceive_scene(self.__world, sigma, seed, n_frames, fps, colours=None if colours else {},
                                  cameras=self.__cameras, memory=self.__memory)
        if colours or self.__colours is None:
            self.__colours = self.__world.perceived_colours()
        return perceive_scene(self.__world, sigma, seed, n_frames, fps, colours=self.__colours)

    def wait(self, seconds: float) -> None:
        """Let time pass (everything keeps moving through the physics; the gripper keeps feeling)."""
        self.__robot._hold_still(seconds)

    # ------------------------------------------------------------------ skills
    def drive_to(self, desk: str) -> Act:
        return _act(self.__robot.drive_to(desk))

    def park(self) -> Act:
        return _act(self.__robot.park())

    def pick(self, obj: str, at: Sequence[float], clear_top: float, neighbours: Sequence[Obstacle],
             then: Sequence[float] | None = None, aim_offset: Sequence[float] | None = None,
             believed_yaw: float = 0.0) -> Act:
        """Grasp ``obj`` perceived centred at ``at`` (xyz), beside the perceived ``neighbours``;
        ``then``: the xy it goes to next; ``believed_yaw`` (rad): the yaw the robot guesses the
        object has (the camera gives none; square to the desk unless a pick missed). ``aim_offset``
        (xy, m): an injected fault, the hand goes this far beside ``at`` (the robot still believes
        it aimed at ``at``)."""
        if aim_offset is not None:
            self.__robot.aim_offset = np.asarray(aim_offset, dtype=float)
        return _act(self.__robot.pick(obj, then=then, at=at, clear_top=clear_top, neighbours=neighbours,
                                      believed_yaw=believed_yaw))

    # a put-down is followed by a fixed wait (``SimParams.blind_settle``), not by the true speed
    def place_on(self, obj: str, target: str, support_xy: Sequence[float], support_top: float, clear_top: float,
                 drop_at_fraction: float | None = None) -> Act:
        return _act(self.__robot.place_on(obj, target, drop_at_fraction, support=(support_xy, support_top),
                                          clear_top=clear_top, settle=self.__settle))

    def place_in(self, obj: str, pallet: str, slot_xy: Sequence[float], floor_z: float, clear_top: float,
                 drop_at_fraction: float | None = None) -> Act:
        return _act(self.__robot.place_in(obj, pallet, drop_at_fraction, slot=(slot_xy, floor_z), clear_top=clear_top,
                                          settle=self.__settle))

    def place_at(self, obj: str, desk: str, xy: Sequence[float], clear_top: float,
                 drop_at_fraction: float | None = None) -> Act:
        return _act(self.__robot.place_at(obj, desk, xy, drop_at_fraction, clear_top=clear_top, settle=self.__settle))
