"""Stage concepts' code: ground kept clusters to symbols and words (4.9)."""

from __future__ import annotations

from knoxel.blindfold import BlindContext


def run(ctx: BlindContext) -> dict:
    from knoxel.figures.concepts import concept_figure
    from knoxel.learn.grounding import ground_concepts

    clusters = ctx.load("clusters")
    figure = concept_figure(ctx.load("knoxels"), ctx.load("memberships"), clusters, ctx.load("projections"))
    return {"concepts": ground_concepts(clusters, ctx.config.learn), "concept_plot": figure}
