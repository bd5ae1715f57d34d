"""Stage `projections`: search projections from concrete to general for clusters (4.7)."""

from knoxel.learn.sealed import projections as code
from knoxel.tasks._stage import Stage

STAGE = Stage(
    name="projections", inputs=("knoxels",), outputs=("projections", "memberships"),
    config=("learn.distance_threshold", "learn.linkage", "learn.min_events", "learn.discrete_weight"),
    run=code.run, sealed=True, module=__name__,  # its code runs in the sealed learner
    description="the projection search: which projections yield clusters, and their members",
)
