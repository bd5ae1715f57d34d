"""Stage `outcome`: the goal judged on the robot's final perception and on the simulator's truth."""

from knoxel.tasks import problem as problem_stage
from knoxel.tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    return problem_stage.params(spec.known())


def run(ctx: StageContext) -> dict:
    from knoxel.evaluation.outcome import outcome

    p = ctx.params
    record = outcome(ctx.load("final_scene"), ctx.load("final_truth"), ctx.load("concepts"), ctx.load("goals"),
                     ctx.load("plan"), ctx.load("execution_log"), p["robot_desk"], ctx.config.planning,
                     p["desk_origins"])
    return {"outcome": record}


STAGE = Stage(
    name="outcome", inputs=("final_scene", "final_truth", "concepts", "goals", "plan", "execution_log"),
    outputs=("outcome",), config=("planning.costs",), params=params, run=run, reads_truth=True,
    description="goal satisfied (perceived and true), relations, plan figures",
)
