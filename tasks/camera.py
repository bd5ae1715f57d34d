"""Stage `camera`: what the simulated camera reports of the demonstrations (eq. 2 noise)."""

from knoxel.tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    v = spec.scenario.vision
    return {"sigma": v.sigma, "drop_rate": v.drop_rate, "seed": spec.scenario.seed}


def run(ctx: StageContext) -> dict:
    from knoxel.sim.camera import observe

    return {"frames": observe(ctx.load("true_poses"), ctx.params["sigma"], ctx.params["seed"], ctx.params["drop_rate"])}


STAGE = Stage(
    name="camera", inputs=("true_poses",), outputs=("frames",), params=params, run=run, reads_truth=True,
    description="the simulated camera: true positions plus Gaussian noise per axis",
)
