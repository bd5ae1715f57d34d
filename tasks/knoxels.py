"""Stage `knoxels`: one point in the conceptual space per key event (4.6-4.7)."""

from knoxel.tasks._blind import BlindContext, Known
from knoxel.tasks._stage import Stage


def params(known: Known) -> dict:
    # The workdesk origins are the virtual targets; they are known geometry, not perception.
    top = known.config.sim.desk_height
    return {"desk_origins": {desk: [xy[0], xy[1], top] for desk, xy in known.desks}}


def run(ctx: BlindContext) -> dict:
    from knoxel.perception.knoxels import build_knoxels

    origins = {k: tuple(v) for k, v in ctx.params["desk_origins"].items()}
    return {"knoxels": build_knoxels(ctx.load("keyframes"), ctx.load("objects"), origins)}


STAGE = Stage(
    name="knoxels", inputs=("keyframes", "objects"), outputs=("knoxels",), config=("sim.desk_height",), params=params, run=run,
    description="knoxels: source/target properties and their spatial relation",
)
