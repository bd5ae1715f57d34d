"""Stage `camera`: what the desk cameras report of the demonstrations.

``vision.model`` "rendered" (the default): the recorded physics re-rendered as RGB-D images and
measured (``knoxel.sim.recorded_camera``); "eq2": the true positions plus Gaussian noise of
the scenario's sigma (the paper's eq. 2).
"""

from knoxel.scenario import scenario_fingerprint
from knoxel.tasks._stage import RunSpec, Stage, StageContext, scenario_vision


def params(spec: RunSpec) -> dict:
    s = scenario_fingerprint(spec.scenario)
    v = scenario_vision(spec)
    # the camera's parameters and the simulator's (it rebuilds the world to render it) are declared
    # in ``config``; the scene it films is the scenario's
    out = {k: v[k] for k in ("drop_rate", "sigma") if k in v} | {"seed": spec.scenario.seed}
    if spec.config.vision.model == "rendered":
        out.update(desks=s["desks"], demonstrations=s["demonstrations"])
    return out


def run(ctx: StageContext) -> dict:
    from knoxel.sim.camera import drop_frames, observe

    p = ctx.params
    if ctx.config.vision.model == "eq2":
        return {"frames": observe(ctx.load("true_poses"), p["sigma"], p["seed"], p["drop_rate"])}
    from knoxel.sim.recorded_camera import film_demonstrations

    frames = film_demonstrations(ctx.scenario, ctx.load("body_states"), ctx.config.sim, ctx.config.vision, p["seed"])
    return {"frames": drop_frames(frames, p["drop_rate"], p["seed"])}


STAGE = Stage(
    name="camera", inputs=("true_poses", "body_states"), outputs=("frames",), config=("vision", "sim"),
    params=params, run=run, reads_truth=True, reads_scenario=True,
    description="the desk cameras: positions measured in rendered depth images (or eq. 2 noise)",
)
