"""The learning robot's body: all it has of the simulated world, and nothing that gives a true pose.

The executor (``knoxel.execution``) gets a ``Body``, never the ``World`` or the ``Robot``:
its camera (``look``), its own state (desk, base position, what the gripper holds, the
clock), the fixed furniture it was told about (desks, desk height, pallet wall), and its
skills, each of which takes *where* to act from the caller, as the camera perceived it. A
skill reports only what the robot itself knows: whether it could start, whether the grasp
let go, and why not. Whether its effect holds is for the caller to see with the camera.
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
from knoxel.sim.reproduction import Memory, perceive_scene
from knoxel.sim.robot import Robot
from knoxel.sim.vision_params import VisionParams
from knoxel.sim.world import World


@dataclass(frozen=True)
class Act:
    """What the robot knows of a skill it ran: it could not start (``note``), or the grasp let go."""

    started: bool
    dropped: bool = False
    note: str = ""


def _act(result) -> Act:
    # the skill's truth verdict (``result.ok``) stays here: the robot does not know it
    started = not result.note or result.note in ("effect does not hold", "dropped mid-carry")
    note = "" if result.note in ("effect does not hold",) else result.note
    return Act(started=started, dropped=bool(result.dropped), note=note)


class Body:
    """The learning robot's sensors, state and skills in one ``World`` (held privately)."""

    def __init__(self, world: World, robot: Robot, vision: VisionParams | None = None):
        """``vision``: the camera (default: the measured one); ``model="eq2"``: true centres plus noise."""
        vision = vision or VisionParams()
        self.__cameras = DeskCameras(world, vision) if vision.model == "rendered" else None
        self.__memory = Memory()
        self.__world = world
        self.__robot = robot
        self.desks: dict[str, Desk] = dict(world.desks)
        self.desk_top: float = world.desk_top
        self.pallet_wall: float = world.params.pallet_wall
        self.__colours: dict | None = None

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
        """Let time pass (everything keeps moving through the physics)."""
        self.__world.wait(seconds)

    # ------------------------------------------------------------------ skills
    def drive_to(self, desk: str) -> Act:
        return _act(self.__robot.drive_to(desk))

    def park(self) -> Act:
        return _act(self.__robot.park())

    def pick(self, obj: str, at: Sequence[float], clear_top: float, neighbours: Sequence[Obstacle],
             then: Sequence[float] | None = None) -> Act:
        """Grasp ``obj`` perceived centred at ``at`` (xyz), beside the perceived ``neighbours``;
        ``then``: the xy it goes to next."""
        return _act(self.__robot.pick(obj, then=then, at=at, clear_top=clear_top, neighbours=neighbours))

    def place_on(self, obj: str, target: str, support_xy: Sequence[float], support_top: float, clear_top: float,
                 drop_at_fraction: float | None = None) -> Act:
        return _act(self.__robot.place_on(obj, target, drop_at_fraction, support=(support_xy, support_top),
                                          clear_top=clear_top))

    def place_in(self, obj: str, pallet: str, slot_xy: Sequence[float], floor_z: float, clear_top: float,
                 drop_at_fraction: float | None = None) -> Act:
        return _act(self.__robot.place_in(obj, pallet, drop_at_fraction, slot=(slot_xy, floor_z), clear_top=clear_top))

    def place_at(self, obj: str, desk: str, xy: Sequence[float], clear_top: float,
                 drop_at_fraction: float | None = None) -> Act:
        return _act(self.__robot.place_at(obj, desk, xy, drop_at_fraction, clear_top=clear_top))
