"""Stage `problem`: the initial state from perception and one goal per concept (F3 or F4)."""

from tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    # Where the robot stands and where the desks are is the robot's own knowledge.
    return {
        "name": spec.scenario.name,
        "robot_desk": spec.scenario.reproduction.robot.desk,
        "desk_origins": {d.id: list(d.xy) for d in spec.scenario.desks},
        # the action costs are part of the written problem; the planner's choice and time limit are not
        "costs": spec.config.section_dict("planning")["costs"],
    }


def build(ctx: StageContext):
    """The planning task of this run (also used by the plan stage: building it is cheap)."""
    from knoxel.planning.task import build_task

    return build_task(ctx.load("scene"), ctx.load("concepts"), ctx.params["robot_desk"], ctx.config.planning,
                      desk_origins=ctx.params["desk_origins"], name=ctx.params["name"])


def run(ctx: StageContext) -> dict:
    task = build(ctx)
    return {"problem": task.problem_pddl, "goals": task.goals_table}


STAGE = Stage(
    name="problem", inputs=("scene", "concepts"), params=params, run=run,
    description="problem.pddl from the perceived scene and the concepts; the formula chosen per concept",
)
