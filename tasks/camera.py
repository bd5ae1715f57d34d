"""Stage `camera`: what the simulated camera reports of the demonstrations (eq. 2 noise)."""

from tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    return {"sigma": spec.scenario.vision.sigma, "seed": spec.scenario.seed}


def run(ctx: StageContext) -> dict:
    from knoxel.sim.camera import observe

    return {"frames": observe(ctx.load("true_poses"), ctx.params["sigma"], ctx.params["seed"])}


STAGE = Stage(
    name="camera", inputs=("true_poses",), params=params, run=run, reads_truth=True,
    code=("knoxel.sim.camera",),
    description="the simulated camera: true positions plus Gaussian noise per axis",
)
