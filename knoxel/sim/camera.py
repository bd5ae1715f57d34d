"""The paper's camera model (eq. 2): true object centres plus Gaussian noise per axis and frame
(``vision.model`` "eq2"; the measured camera is ``knoxel.sim.vision``)."""

from __future__ import annotations

import numpy as np
import pandas as pd

FRAME_COLUMNS = ["demo", "frame", "time", "object_id", "x", "y", "z"]


def observe(true_poses: pd.DataFrame, sigma: float, seed: int, drop_rate: float = 0.0) -> pd.DataFrame:
    """Noisy camera frames from true poses.

    ``drop_rate``: the fraction of frames the camera loses, drawn at random per demonstration
    frame (all objects of a lost frame are missing, as when a real camera skips a frame).

    ``true_poses``: schemas.TruePoses rows (n, 8). Every row gets independent
    eps ~ N(0, sigma^2) on x, y and z (m), drawn from ``numpy.random.default_rng(seed)`` in
    row order, so the same inputs and seed give the same frames. Returns schemas.Frames
    columns only (yaw is dropped: the camera reports positions).
    """
    rng = np.random.default_rng(seed)
    out = true_poses[FRAME_COLUMNS].copy().reset_index(drop=True)
    noise = rng.normal(0.0, sigma, size=(len(out), 3)) if sigma > 0 else np.zeros((len(out), 3))
    out[["x", "y", "z"]] = out[["x", "y", "z"]].to_numpy(dtype=float) + noise
    return drop_frames(out, drop_rate, seed)


def drop_frames(frames: pd.DataFrame, drop_rate: float, seed: int) -> pd.DataFrame:
    """``frames`` without the frames the camera lost, drawn at random per demonstration frame."""
    if drop_rate <= 0:
        return frames
    ids = frames[["demo", "frame"]].drop_duplicates()
    lost = ids[np.random.default_rng([seed, 1]).random(len(ids)) < drop_rate]
    keep = ~frames.set_index(["demo", "frame"]).index.isin(lost.set_index(["demo", "frame"]).index)
    return frames[keep].reset_index(drop=True)
