"""Stage `projections`: search projections from concrete to general for clusters (4.7)."""

from tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    return spec.config.section_dict("learn")


def run(ctx: StageContext) -> dict:
    from knoxel.learn.stages import search_tables

    projections, memberships = search_tables(ctx.load("knoxels"), ctx.config.learn)
    return {"projections": projections, "memberships": memberships}


STAGE = Stage(
    name="projections", inputs=("knoxels",), params=params, run=run,
    description="the projection search: which projections yield clusters, and their members",
)
