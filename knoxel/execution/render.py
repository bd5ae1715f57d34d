"""Pictures of the reproduction scene (before / after execution) from the desk cameras."""

from __future__ import annotations

import io
from typing import Iterable

import numpy as np
from PIL import Image

from knoxel.sim import World


def scene_image(world: World, desks: Iterable[str] | None = None) -> np.ndarray:
    """The desk camera views side by side: uint8 RGB array (render_height, n * render_width, 3).

    Each desk is rendered by its own camera (``World.render_desk``: pybullet's TinyRenderer,
    headless), left to right in the order given (default: every desk of the world). Park the
    robot first (``Robot.park``) if it should not stand in the picture.
    """
    ids = list(world.desks if desks is None else desks)
    if not ids:
        raise ValueError("no desks to render")
    unknown = [d for d in ids if d not in world.desks]
    if unknown:
        raise ValueError(f"unknown desks {unknown} (the world has {list(world.desks)})")
    return np.concatenate([world.render_desk(d)[0] for d in ids], axis=1)


def scene_png(world: World, desks: Iterable[str] | None = None) -> bytes:
    """``scene_image`` encoded as PNG bytes."""
    buf = io.BytesIO()
    Image.fromarray(scene_image(world, desks), mode="RGB").save(buf, format="PNG")
    return buf.getvalue()
