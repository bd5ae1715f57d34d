"""Stage `scene`: the learning robot's first look at the new situation (reproduction)."""

from knoxel.scenario import scenario_fingerprint
from knoxel.tasks._stage import RunSpec, Stage, StageContext, scenario_vision


def params(spec: RunSpec) -> dict:
    s = scenario_fingerprint(spec.scenario)
    reproduction = {k: v for k, v in s["reproduction"].items() if k != "expect"}
    return {
        "desks": s["desks"], "reproduction": reproduction, "seed": s["seed"], "scenario_vision": scenario_vision(spec),
    }


def run(ctx: StageContext) -> dict:
    # The simulator builds the world from the scenario; the stage passes on only what the
    # robot's camera and its object knowledge give.
    from knoxel.execution.params import frames_per_look
    from knoxel.sim import Body, build_reproduction, derive_seed

    p = ctx.params
    world = build_reproduction(ctx.scenario, ctx.config.sim)
    try:
        body = Body(world, world.robot, ctx.config.vision)
        frames = frames_per_look(ctx.config.execution.n_frames, ctx.config.vision.model)
        scene = body.look(p["scenario_vision"].get("sigma", 0.0), derive_seed(p["seed"], "scene"), frames,
                          p["scenario_vision"]["fps"])
    finally:
        world.close()
    return {"scene": scene}


STAGE = Stage(
    name="scene", inputs=(), outputs=("scene",), config=("sim", "execution.n_frames", "vision"), params=params, run=run, reads_scenario=True,
    description="the learning robot perceives the reproduction scene",
)
