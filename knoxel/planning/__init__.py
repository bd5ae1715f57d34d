"""The PDDL layer (paper sections 4.2 and 4.10): world model, problem from perception, goals, planners.

Pure library code: functions return PDDL text and tables; the caller stores them.

    task = build_task(scene, concepts, robot_desk, params, desk_origins)
    task.domain_pddl, task.problem_pddl   # plain PDDL2.1, goals in the paper's quantified form
    task.goals_table                      # schemas.planning.Goals: formula F3/F4 per concept
    plan = solve(task)                    # schemas.planning.Plan, validated; or PlanningError

Names are imported on first use (``knoxel._lazy``): ``knoxel.planning.params`` and the other
light modules are read by the config and the CLI, which must not pay for unified-planning's
import when nothing plans.
"""

from typing import TYPE_CHECKING

from knoxel._lazy import lazy_exports

if TYPE_CHECKING:
    from knoxel.planning.domain import build_model, domain_pddl
    from knoxel.planning.errors import PlanningError
    from knoxel.planning.params import ActionCosts, PlanningParams
    from knoxel.planning.planners import PLANNERS, solve
    from knoxel.planning.task import PlanningTask, build_task

__getattr__, __dir__, __all__ = lazy_exports(__name__, __file__)
