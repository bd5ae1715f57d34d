"""Stage keyframes' code: object manipulation units and key frames from the camera frames (4.5)."""

from __future__ import annotations

from knoxel.blindfold import BlindContext


def run(ctx: BlindContext) -> dict:
    from knoxel.figures.speeds import speed_figure
    from knoxel.perception.keyframes import speeds_and_keyframes

    p = ctx.config.keyframes
    frames, objects = ctx.load("frames"), ctx.load("objects")
    # extents: a carry paused in mid-air is one OMU
    speeds, omus, keyframes = speeds_and_keyframes(frames, p, objects)
    figure = speed_figure(speeds, omus, p)
    return {"omus": omus, "keyframes": keyframes, "speed_plot": figure}
