"""Stage `execute`: the learning robot carries out the plan in the simulated reproduction.

After every step it looks with its own noisy camera and checks the step's effect; when an
effect did not happen it re-perceives and replans (the same planning code as stage `plan`).
"""

from knoxel.scenario import scenario_fingerprint
from knoxel.tasks import problem as problem_stage
from knoxel.tasks._stage import RunSpec, Stage, StageContext, scenario_vision


def params(spec: RunSpec) -> dict:
    s = scenario_fingerprint(spec.scenario)
    reproduction = {k: v for k, v in s["reproduction"].items() if k != "expect"}
    return {
        "desks": s["desks"], "reproduction": reproduction, "seed": s["seed"], "scenario_vision": scenario_vision(spec),
        **problem_stage.params(spec.known()),
    }


def run(ctx: StageContext) -> dict:
    from knoxel.execution import execute_plan, scene_png
    from knoxel.planning.planners import solve
    from knoxel.planning.task import build_task
    from knoxel.sim import Body, build_reproduction, derive_seed, true_scene

    p = ctx.params
    concepts = ctx.load("concepts")

    def replan(scene, robot_desk, holding):
        task = build_task(scene, concepts, robot_desk, ctx.config.planning, desk_origins=p["desk_origins"], name=p["name"])
        return solve(task, ctx.config.planning)

    world = build_reproduction(ctx.scenario, ctx.config.sim)
    try:
        before = scene_png(world)
        world.start_state_log(p["scenario_vision"]["fps"])  # for knoxel view: at the camera's frame rate
        # the executor gets the robot's body only; the exact final scene is taken here, for evaluation
        result = execute_plan(Body(world, world.robot, ctx.config.vision), ctx.load("plan"), replan, ctx.config.execution,
                              sigma=p["scenario_vision"].get("sigma", 0.0), seed=derive_seed(p["seed"], "execute"), fps=p["scenario_vision"]["fps"])
        states = world.stop_state_log()
        final_truth = true_scene(world)
        after = scene_png(world)
    finally:
        world.close()
    return {
        "execution_log": result.log, "final_scene": result.final_scene, "final_truth": final_truth,
        "scene_before": before, "scene_after": after, "reproduction_states": states,
    }


STAGE = Stage(
    name="execute", inputs=("plan", "concepts"),
    outputs=("execution_log", "final_scene", "final_truth", "scene_before", "scene_after", "reproduction_states"),
    config=("sim", "execution", "planning", "vision"),  # replanning uses the planner; looks use the camera
    params=params, run=run, reads_scenario=True,
    description="the learning robot executes the plan, checking each effect by perception, replanning",
)
