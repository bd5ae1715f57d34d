"""Stage `plan`: a real planner through unified-planning; the plan is validated before it is kept."""

from knoxel.errors import StageError
from knoxel.tasks import problem as problem_stage
from knoxel.tasks._blind import BlindContext, Known
from knoxel.tasks._stage import Stage


def params(known: Known) -> dict:
    return problem_stage.params(known)


def run(ctx: BlindContext) -> dict:
    from knoxel.planning.planners import solve

    task = problem_stage.build(ctx)
    if task.problem_pddl != ctx.load("problem"):
        raise StageError("plan", "the stored problem.pddl is not the one its inputs give; rerun stage problem")
    return {"plan": solve(task, ctx.config.planning)}


STAGE = Stage(
    name="plan", inputs=("scene", "concepts", "problem", "domain"), outputs=("plan",), config=("planning",),
    params=params, run=run,
    description="plan with the chosen planner and validate the plan against domain and problem",
)
