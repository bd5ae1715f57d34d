"""Stage `concepts`: ground kept clusters to symbols and words (4.9)."""

from knoxel.learn.sealed import concepts as code
from knoxel.tasks._stage import Stage

STAGE = Stage(
    name="concepts", inputs=("knoxels", "projections", "memberships", "clusters"),
    outputs=("concepts", "concept_plot"), config=("learn.place_decimals",),
    run=code.run, sealed=True, module=__name__,  # its code runs in the sealed learner
    description="grounded concepts with their wording, and the knoxel/cluster figure",
)
