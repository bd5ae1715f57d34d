"""Stage projections' code: search projections from concrete to general for clusters (4.7)."""

from __future__ import annotations

from knoxel.blindfold import BlindContext


def run(ctx: BlindContext) -> dict:
    from knoxel.learn.stages import search_tables

    projections, memberships = search_tables(ctx.load("knoxels"), ctx.config.learn)
    return {"projections": projections, "memberships": memberships}
