"""The simulated camera: true object centres plus Gaussian noise per axis and frame (eq. 2)."""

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
    if drop_rate > 0:
        frames = out[["demo", "frame"]].drop_duplicates()
        lost = frames[np.random.default_rng([seed, 1]).random(len(frames)) < drop_rate]
        keep = ~out.set_index(["demo", "frame"]).index.isin(lost.set_index(["demo", "frame"]).index)
        out = out[keep].reset_index(drop=True)
    return out
