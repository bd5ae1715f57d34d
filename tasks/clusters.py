"""Stage `clusters`: cluster knoxels checked against the relation prototypes (4.8)."""

from knoxel.tasks._blind import BlindContext
from knoxel.tasks._stage import Stage


def run(ctx: BlindContext) -> dict:
    from knoxel.learn.stages import clusters_table

    return {"clusters": clusters_table(ctx.load("knoxels"), ctx.load("projections"), ctx.load("memberships"))}


STAGE = Stage(
    name="clusters", inputs=("knoxels", "projections", "memberships"), outputs=("clusters",), run=run,
    description="cluster knoxels, prototype membership, kept clusters",
)
