"""Stage `knoxels`: one point in the conceptual space per key event (4.6-4.7)."""

from tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    # The workdesk origins are the virtual targets; they are known geometry, not perception.
    top = spec.config.sim.desk_height
    return {"desk_origins": {d.id: [d.xy[0], d.xy[1], top] for d in spec.scenario.desks}}


def run(ctx: StageContext) -> dict:
    from knoxel.knoxels import build_knoxels

    origins = {k: tuple(v) for k, v in ctx.params["desk_origins"].items()}
    return {"knoxels": build_knoxels(ctx.load("keyframes"), ctx.load("objects"), origins)}


STAGE = Stage(
    name="knoxels", inputs=("keyframes", "objects"), params=params, run=run,
    description="knoxels: source/target properties and their spatial relation",
)
