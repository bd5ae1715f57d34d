"""Checks on true-pose tables shared by the sim tests."""

from __future__ import annotations

import numpy as np
import pandas as pd


def track(poses: pd.DataFrame, demo: int, obj: str) -> pd.DataFrame:
    return poses[(poses.demo == demo) & (poses.object_id == obj)].sort_values("frame")


def speeds(poses: pd.DataFrame, demo: int, obj: str) -> tuple[np.ndarray, np.ndarray]:
    """Frame-to-frame speed (m/s) of an object, with the time of the later frame."""
    g = track(poses, demo, obj)
    xyz = g[["x", "y", "z"]].to_numpy()
    t = g["time"].to_numpy()
    return t[1:], np.linalg.norm(np.diff(xyz, axis=0), axis=1) / np.diff(t)


def at_time(poses: pd.DataFrame, demo: int, t: float) -> pd.DataFrame:
    """Every object's true pose at the last frame not after ``t``."""
    d = poses[poses.demo == demo]
    frame = d.loc[d.time <= t + 1e-9, "frame"].max()
    return d[d.frame == frame].set_index("object_id")


def still_intervals(poses: pd.DataFrame, demo: int, threshold: float = 0.01) -> list[tuple[float, float]]:
    """Maximal time intervals during which every object moves slower than ``threshold``."""
    d = poses[poses.demo == demo]
    t = None
    moving = None
    for obj in d.object_id.unique():
        tt, v = speeds(poses, demo, obj)
        t = tt
        moving = v > threshold if moving is None else (moving | (v > threshold))
    out, start = [], None
    t0 = d.time.min()
    times = np.concatenate([[t0], t])
    flags = np.concatenate([[False], moving])
    for ti, m in zip(times, flags):
        if not m and start is None:
            start = ti
        elif m and start is not None:
            out.append((start, ti))
            start = None
    if start is not None:
        out.append((start, times[-1]))
    return out
