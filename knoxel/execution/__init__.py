"""The learning robot executes a plan in the simulator, checks it by perception and replans.

Pure library code: no orchestration and no file paths.

- ``execute_plan`` (executor.py): PDDL plan steps -> robot skills, effects checked on the
  perceived scene, replanning on what was not seen; returns an ``ExecutionResult``.
- ``ExecParams`` (params.py): replan budget, frames per look, fault injection.
- ``scene_png`` / ``scene_image`` (render.py): the desk camera views side by side.

Names are imported on first use (``knoxel._lazy``): the config reads ``ExecParams`` without
importing the executor and, through it, the planner and the simulator.
"""

from typing import TYPE_CHECKING

from knoxel._lazy import lazy_exports

if TYPE_CHECKING:
    from knoxel.execution.executor import ExecutionResult, execute_plan, free_spot, not_upright, on_floor, parse_place
    from knoxel.execution.params import ExecParams
    from knoxel.execution.render import scene_image, scene_png

__getattr__, __dir__, __all__ = lazy_exports(__name__, __file__)
