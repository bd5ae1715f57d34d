"""Stage knoxels' code: one point in the conceptual space per key event (4.6-4.7)."""

from __future__ import annotations

from knoxel.blindfold import BlindContext


def run(ctx: BlindContext) -> dict:
    from knoxel.perception.knoxels import build_knoxels

    origins = {k: tuple(v) for k, v in ctx.params["desk_origins"].items()}
    return {"knoxels": build_knoxels(ctx.load("keyframes"), ctx.load("objects"), origins)}
