"""Stage `keyframes`: object manipulation units and key frames from the camera frames (4.5)."""

from knoxel.tasks._blind import BlindContext, Known
from knoxel.tasks._stage import Stage


def params(known: Known) -> dict:
    return known.config.section_dict("keyframes")


def run(ctx: BlindContext) -> dict:
    from knoxel.figures.speeds import speed_figure
    from knoxel.keyframes import extract_keyframes, object_speeds

    p = ctx.config.keyframes
    frames = ctx.load("frames")
    omus, keyframes = extract_keyframes(frames, p)
    figure = speed_figure(object_speeds(frames, p), omus, p)
    return {"omus": omus, "keyframes": keyframes, "speed_plot": figure}


STAGE = Stage(
    name="keyframes", inputs=("frames",), params=params, run=run,
    description="speeds, OMUs and key frames with averaged positions",
)
