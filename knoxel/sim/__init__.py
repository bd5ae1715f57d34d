"""The simulated world (pybullet): desks, objects, a mobile manipulator, a noisy camera.

Pure library code: no orchestration and no file paths.

- ``World`` (world.py): one pybullet DIRECT client with desks and objects; relations on true poses.
- ``Robot`` (robot.py): Panda arm on a mobile base; skills ``drive_to``, ``pick``, ``place_on``,
  ``place_in``, ``place_at`` returning ``SkillResult``.
- ``simulate_demonstrations`` (demonstrate.py): the demonstrating robot; returns a ``SimRecord``.
- ``Body`` (body.py): all the learning robot's executor gets of the world: camera, own state,
  skills aimed where it perceives things; no true pose.
- ``observe`` (camera.py): eq. (2) noise on true poses.
- ``build_reproduction``, ``perceive_scene``, ``true_scene`` (reproduction.py).
"""

from knoxel.sim._quiet import import_pybullet_quietly

import_pybullet_quietly()

from knoxel.sim.body import Act, Body  # noqa: E402
from knoxel.sim.camera import observe  # noqa: E402
from knoxel.sim.demonstrate import SimRecord, build_demo_world, run_step, simulate_demonstration, simulate_demonstrations
from knoxel.sim.params import SimParams, derive_seed
from knoxel.sim.reproduction import build_reproduction, perceive_scene, true_scene
from knoxel.sim.robot import Robot, SkillResult
from knoxel.sim.world import Pose, SimObject, World

__all__ = [
    "World", "SimObject", "Pose", "Robot", "SkillResult", "Body", "Act", "SimParams", "derive_seed", "SimRecord",
    "simulate_demonstrations", "simulate_demonstration", "build_demo_world", "run_step", "observe",
    "build_reproduction", "perceive_scene", "true_scene",
]
