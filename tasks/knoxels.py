"""Stage `knoxels`: one point in the conceptual space per key event (4.6-4.7)."""

from knoxel.learn.sealed import knoxels as code
from knoxel.tasks._blind import Known
from knoxel.tasks._stage import Stage


def params(known: Known) -> dict:
    # The workdesk origins are the virtual targets; they are known geometry, not perception.
    top = known.config.sim.desk_height
    return {"desk_origins": {desk: [xy[0], xy[1], top] for desk, xy in known.desks}}


STAGE = Stage(
    name="knoxels", inputs=("keyframes", "objects"), outputs=("knoxels",), config=("sim.desk_height",), params=params,
    run=code.run, sealed=True, module=__name__,  # its code runs in the sealed learner
    description="knoxels: source/target properties and their spatial relation",
)
