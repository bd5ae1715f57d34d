"""The simulated world (pybullet): desks, objects, a mobile manipulator, a noisy camera.

Pure library code: no orchestration and no file paths.

- ``World`` (world.py): one pybullet DIRECT client with desks and objects; relations on true poses.
- ``Robot`` (robot.py): Panda arm on a mobile base; skills ``drive_to``, ``pick``, ``place_on``,
  ``place_in``, ``place_at`` returning ``SkillResult`` (its ``SkillOutcome``: outcome.py), built
  from a ``Gripper`` that holds only while both pads touch (gripper.py) and motion primitives
  on poses (primitives.py).
- ``simulate_demonstrations`` (demonstrate.py): the demonstrating robot; returns a ``SimRecord``.
- ``Body`` (body.py): all the learning robot's executor gets of the world: camera, own state,
  skills aimed where it perceives things; no true pose.
- ``observe`` (camera.py): eq. (2) noise on true poses.
- ``build_reproduction``, ``perceive_scene``, ``true_scene`` (reproduction.py).

Names are imported on first use (``knoxel._lazy``): the config reads ``knoxel.sim.params``
without importing pybullet. The modules that import pybullet silence its banner themselves
(``knoxel.sim._quiet``).
"""

from typing import TYPE_CHECKING

from knoxel._lazy import lazy_exports

if TYPE_CHECKING:
    from knoxel.sim.body import Act, Body
    from knoxel.sim.camera import observe
    from knoxel.sim.demonstrate import SimRecord, build_demo_world, run_step, simulate_demonstration, simulate_demonstrations
    from knoxel.sim.params import SimParams, derive_seed
    from knoxel.sim.reproduction import build_reproduction, perceive_scene, true_scene
    from knoxel.sim.robot import Robot, SkillOutcome, SkillResult
    from knoxel.sim.world import Pose, SimObject, World

__getattr__, __dir__, __all__ = lazy_exports(__name__, __file__)
