"""Stage keyframes' code: object manipulation units and key frames from the camera frames (4.5)."""

from __future__ import annotations

from knoxel.blindfold import BlindContext


def run(ctx: BlindContext) -> dict:
    from knoxel.figures.speeds import speed_figure
    from knoxel.perception.keyframes import extract_keyframes, object_speeds

    p = ctx.config.keyframes
    frames, objects = ctx.load("frames"), ctx.load("objects")
    omus, keyframes = extract_keyframes(frames, p, objects)  # extents: a carry paused in mid-air is one OMU
    figure = speed_figure(object_speeds(frames, p, objects), omus, p)
    return {"omus": omus, "keyframes": keyframes, "speed_plot": figure}
