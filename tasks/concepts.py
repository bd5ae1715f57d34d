"""Stage `concepts`: ground kept clusters to symbols and words (4.9)."""

from knoxel.tasks._blind import BlindContext
from knoxel.tasks._stage import Stage


def run(ctx: BlindContext) -> dict:
    from knoxel.figures.concepts import concept_figure
    from knoxel.learn.grounding import ground_concepts

    clusters = ctx.load("clusters")
    figure = concept_figure(ctx.load("knoxels"), ctx.load("memberships"), clusters, ctx.load("projections"))
    return {"concepts": ground_concepts(clusters, ctx.config.learn), "concept_plot": figure}


STAGE = Stage(
    name="concepts", inputs=("knoxels", "projections", "memberships", "clusters"),
    outputs=("concepts", "concept_plot"), config=("learn.place_decimals",), run=run,
    description="grounded concepts with their wording, and the knoxel/cluster figure",
)
