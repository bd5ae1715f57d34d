"""Stage `problem`: the initial state from perception and one goal per concept (F3 or F4)."""

from knoxel.tasks._blind import BlindContext, Known
from knoxel.tasks._stage import Stage


def params(known: Known) -> dict:
    # Where the robot stands and where the desks are is the robot's own knowledge.
    return {
        "name": known.name,
        "robot_desk": known.robot_desk,
        "desk_origins": {desk: list(xy) for desk, xy in known.desks},
    }


def build(ctx: BlindContext):
    """The planning task of this run (also used by the plan stage: building it is cheap)."""
    from knoxel.planning.task import build_task

    return build_task(ctx.load("scene"), ctx.load("concepts"), ctx.params["robot_desk"], ctx.config.planning,
                      desk_origins=ctx.params["desk_origins"], name=ctx.params["name"])


def run(ctx: BlindContext) -> dict:
    task = build(ctx)
    return {"problem": task.problem_pddl, "goals": task.goals_table}


STAGE = Stage(
    name="problem", inputs=("scene", "concepts"), outputs=("problem", "goals"),
    # the action costs are part of the written problem; the planner's choice and time limit are not
    config=("planning.costs",), params=params, run=run,
    description="problem.pddl from the perceived scene and the concepts; the formula chosen per concept",
)
