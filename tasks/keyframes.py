"""Stage `keyframes`: object manipulation units and key frames from the camera frames (4.5)."""

from knoxel.learn.sealed import keyframes as code
from knoxel.tasks._stage import Stage

STAGE = Stage(
    name="keyframes", inputs=("frames", "objects"), outputs=("omus", "keyframes", "speed_plot"),
    config=("keyframes",),
    run=code.run, sealed=True, module=__name__,  # its code runs in the sealed learner
    description="speeds, OMUs and key frames with averaged positions",
)
