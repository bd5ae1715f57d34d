"""Stage `projections`: search projections from concrete to general for clusters (4.7)."""

from knoxel.tasks._blind import BlindContext
from knoxel.tasks._stage import Stage


def run(ctx: BlindContext) -> dict:
    from knoxel.learn.stages import search_tables

    projections, memberships = search_tables(ctx.load("knoxels"), ctx.config.learn)
    return {"projections": projections, "memberships": memberships}


STAGE = Stage(
    name="projections", inputs=("knoxels",), outputs=("projections", "memberships"),
    config=("learn.distance_threshold", "learn.linkage", "learn.min_events", "learn.discrete_weight"), run=run,
    description="the projection search: which projections yield clusters, and their members",
)
