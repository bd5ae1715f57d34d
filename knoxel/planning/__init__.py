"""The PDDL layer (paper sections 4.2 and 4.10): world model, problem from perception, goals, planners.

Pure library code: functions return PDDL text and tables; the caller stores them.

    task = build_task(scene, concepts, robot_desk, params, desk_origins)
    task.domain_pddl, task.problem_pddl   # plain PDDL2.1, goals in the paper's quantified form
    task.goals_table                      # schemas.planning.Goals: formula F3/F4 per concept
    plan = solve(task)                    # schemas.planning.Plan, validated; or PlanningError

Imported lazily (PEP 562): ``knoxel.planning.params`` and the other light modules are read by
the config and the CLI, which must not pay for unified-planning's import when nothing plans.
"""

from importlib import import_module

_WHERE = {
    "build_model": "domain", "domain_pddl": "domain", "PlanningError": "errors", "ActionCosts": "params",
    "PlanningParams": "params", "PLANNERS": "planners", "solve": "planners", "PlanningTask": "task",
    "build_task": "task",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_WHERE[name]}"), name)
