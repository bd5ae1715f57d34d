"""Stage `clusters`: cluster knoxels checked against the relation prototypes (4.8)."""

from knoxel.learn.sealed import clusters as code
from knoxel.tasks._stage import Stage

STAGE = Stage(
    name="clusters", inputs=("knoxels", "projections", "memberships"), outputs=("clusters",),
    run=code.run, sealed=True, module=__name__,  # its code runs in the sealed learner
    description="cluster knoxels, prototype membership, kept clusters",
)
