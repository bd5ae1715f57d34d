"""Stage `keyframes`: object manipulation units and key frames from the camera frames (4.5)."""

from knoxel.tasks._blind import BlindContext
from knoxel.tasks._stage import Stage


def run(ctx: BlindContext) -> dict:
    from knoxel.figures.speeds import speed_figure
    from knoxel.perception.keyframes import extract_keyframes, object_speeds

    p = ctx.config.keyframes
    frames, objects = ctx.load("frames"), ctx.load("objects")
    omus, keyframes = extract_keyframes(frames, p, objects)  # extents: a carry paused in mid-air is one OMU
    figure = speed_figure(object_speeds(frames, p, objects), omus, p)
    return {"omus": omus, "keyframes": keyframes, "speed_plot": figure}


STAGE = Stage(
    name="keyframes", inputs=("frames", "objects"), outputs=("omus", "keyframes", "speed_plot"),
    config=("keyframes",), run=run,
    description="speeds, OMUs and key frames with averaged positions",
)
