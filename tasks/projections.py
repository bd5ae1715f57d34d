"""Stage `projections`: search projections from concrete to general for clusters (4.7)."""

from knoxel.tasks._blind import BlindContext, Known
from knoxel.tasks._stage import Stage


def params(known: Known) -> dict:
    return known.config.section_dict("learn")


def run(ctx: BlindContext) -> dict:
    from knoxel.learn.stages import search_tables

    projections, memberships = search_tables(ctx.load("knoxels"), ctx.config.learn)
    return {"projections": projections, "memberships": memberships}


STAGE = Stage(
    name="projections", inputs=("knoxels",), params=params, run=run,
    description="the projection search: which projections yield clusters, and their members",
)
