"""Synthetic demonstrations for the perception tests: true trajectories plus eq. (2) noise.

Objects rest, then one at a time is grasped, lifted, carried and set down along minimum-jerk
segments whose peak speed is the carry speed (0.25 m/s), followed by a rest; noise is
Gaussian per axis. Nothing here uses knoxel's perception code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

DESK_TOP = 0.75
CARRY_SPEED = 0.25
LIFT = 0.08


@dataclass
class Step:
    source: str
    to: tuple[float, float, float]  # final centre (world)
    t_set_down: float = 0.0  # filled in by the generator: when the object comes to rest


def _min_jerk(p0: np.ndarray, p1: np.ndarray, peak: float) -> tuple[float, callable]:
    dist = float(np.linalg.norm(p1 - p0))
    dur = max(1.875 * dist / peak, 0.05)

    def at(tau: np.ndarray) -> np.ndarray:
        s = np.clip(tau / dur, 0, 1)
        b = 10 * s**3 - 15 * s**4 + 6 * s**5
        return p0 + b[:, None] * (p1 - p0)

    return dur, at


def make_demo(start: dict[str, tuple[float, float, float]], moves: list[tuple[str, tuple[float, float, float]]],
              fps: float = 30.0, rest: float = 1.5, start_rest: float = 1.5, grip: float = 0.3,
              pause: float = 0.15, lower_speed: float = CARRY_SPEED,
              lift: float = LIFT) -> tuple[pd.DataFrame, list[Step]]:
    """True poses (demo, frame, time, object_id, x, y, z) and the executed steps with rest times.

    Each move: grip, lift to ``lift`` above the higher of start and goal, carry, lower (peak
    ``lower_speed``), with ``pause`` between the segments; then grip (open) and ``rest``.
    """
    segments = []  # (t0, t1, obj, fn)
    pos = {k: np.array(v, float) for k, v in start.items()}
    t = start_rest
    steps = []
    for obj, to in moves:
        t += grip  # gripper closes: nothing moves
        p0 = pos[obj]
        p1 = np.array(to, float)
        top = max(p0[2], p1[2]) + lift
        waypoints = [p0, np.r_[p0[:2], top], np.r_[p1[:2], top], p1]
        for k, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:])):
            dur, fn = _min_jerk(a, b, lower_speed if k == 2 else CARRY_SPEED)
            segments.append((t, t + dur, obj, fn, a, b))
            t += dur + pause
        t -= pause
        steps.append(Step(obj, tuple(p1), t))
        pos[obj] = p1
        t += grip + rest
    t_total = t
    times = np.arange(0.0, t_total + 1e-9, 1.0 / fps)
    rows = []
    for obj, p_start in start.items():
        traj = np.tile(np.array(p_start, float), (len(times), 1))
        for t0, t1, o, fn, a, b in segments:
            if o != obj:
                continue
            during = (times >= t0) & (times <= t1)
            traj[during] = fn(times[during] - t0)
            traj[times > t1] = b
        rows.append(pd.DataFrame({"frame": np.arange(len(times)), "time": times, "object_id": obj,
                                  "x": traj[:, 0], "y": traj[:, 1], "z": traj[:, 2]}))
    df = pd.concat(rows, ignore_index=True)
    df.insert(0, "demo", 0)
    return df, steps


def add_noise(true: pd.DataFrame, sigma: float, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    out = true.copy()
    for a in ("x", "y", "z"):
        out[a] = out[a] + rng.normal(0.0, sigma, len(out))
    return out


CUBE = 0.05
Z1 = DESK_TOP + CUBE / 2


def traffic_light_demo(fps: float = 30.0, rest: float = 1.5, demo: int = 0):
    """Four cubes; yellow stacked on green, then red on yellow (experiment 1's first demo)."""
    start = {"green": (-0.20, 0.10, Z1), "yellow": (0.00, -0.15, Z1), "red": (0.20, 0.10, Z1), "blue": (0.25, -0.20, Z1)}
    moves = [("yellow", (-0.20, 0.10, Z1 + CUBE)), ("red", (-0.20, 0.10, Z1 + 2 * CUBE))]
    df, steps = make_demo(start, moves, fps=fps, rest=rest)
    df["demo"] = demo
    return df, steps


def pallet_like_demo(fps: float = 30.0, rest: float = 1.5, demo: int = 0):
    """Six objects moved one after another to two areas, including short and long carries."""
    start = {f"o{i}": (-0.3 + 0.12 * i, 0.25, Z1) for i in range(6)}
    start["pa"] = (-0.25, 0.0, DESK_TOP + 0.025)
    start["pb"] = (0.25, 0.0, DESK_TOP + 0.025)
    moves = [("o0", (-0.30, -0.05, Z1 + 0.01)), ("o1", (0.20, -0.05, Z1 + 0.01)), ("o2", (-0.22, 0.03, Z1 + 0.01)),
             ("o3", (0.30, 0.05, Z1 + 0.01)), ("o4", (-0.18, -0.06, Z1 + 0.01)), ("o5", (0.22, 0.06, Z1 + 0.01))]
    df, steps = make_demo(start, moves, fps=fps, rest=rest)
    df["demo"] = demo
    return df, steps
