"""Stage clusters' code: cluster knoxels checked against the relation prototypes (4.8)."""

from __future__ import annotations

from knoxel.blindfold import BlindContext


def run(ctx: BlindContext) -> dict:
    from knoxel.learn.stages import clusters_table

    return {"clusters": clusters_table(ctx.load("knoxels"), ctx.load("projections"), ctx.load("memberships"))}
