"""Where the learning robot acts, from what its camera perceives (a ``schemas.Scene`` table).

Pure functions of the perceived scene and the known object properties (sizes, capacities):
the centre to grasp at, the top to set down on, a pallet slot that looks free, the highest
top on a desk to carry above. The camera gives centres, not orientations: a pallet's slots
are laid out square to the desk, and a prism's support is taken at its bounding-box centre.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from knoxel.sim.grasp import Obstacle
from knoxel.sim.world import pallet_layout


def _row(scene: pd.DataFrame, obj: str) -> pd.Series:
    rows = scene[scene.object_id == obj]
    if rows.empty:
        raise KeyError(f"{obj} not perceived")
    return rows.iloc[0]


def centre(scene: pd.DataFrame, obj: str) -> np.ndarray:
    """The perceived centre (world xyz) of ``obj``."""
    r = _row(scene, obj)
    return np.array([r.x, r.y, r.z], dtype=float)


def top(scene: pd.DataFrame, obj: str) -> float:
    """The perceived height (world z) of the top of ``obj``."""
    r = _row(scene, obj)
    return float(r.z + r.size_z / 2)


def clear_top(scene: pd.DataFrame, desk: str, desk_top: float, exclude: tuple[str, ...] = ()) -> float:
    """The highest perceived top of the objects at ``desk`` (the desk top when there are none)."""
    rows = scene[(scene.desk == desk) & ~scene.object_id.isin(exclude)]
    tops = (rows.z + rows.size_z / 2).to_numpy(float)
    return float(max(desk_top, tops.max())) if len(tops) else float(desk_top)


def neighbours(scene: pd.DataFrame, desk: str, exclude: tuple[str, ...] = (), wall: float = 0.0) -> list[Obstacle]:
    """What the camera sees standing on ``desk``: centre, top, and a radius holding the footprint
    whatever the (unperceived) yaw, half the horizontal diagonal; a pallet as its walls (``wall``
    thick), in the desk's axes as the robot believes its pallets are (``pallet_slot``)."""
    rows = scene[(scene.desk == desk) & ~scene.object_id.isin(exclude)]
    return [Obstacle.around(r.x, r.y, r.z + r.size_z / 2, r.size_x, r.size_y, wall if r.shape == "pallet" else 0.0)
            for r in rows.itertuples(index=False)]


def pallet_slot(scene: pd.DataFrame, pallet: str, wall: float, exclude: tuple[str, ...] = ()) -> tuple[np.ndarray, float] | None:
    """(world xy, floor z) of the first slot of ``pallet`` that no perceived object occupies; None when full.

    An object is in the pallet when its perceived centre lies within the inner walls and its
    bottom is no higher than 2 cm above the pallet floor; it occupies the slot nearest to it.
    """
    pr = _row(scene, pallet)
    extent = (float(pr.size_x), float(pr.size_y), float(pr.size_z))
    origin = np.array([pr.x, pr.y], dtype=float)
    slots = [origin + np.array(uv) for uv in pallet_layout(extent, int(pr.capacity), wall)]
    floor = float(pr.z - pr.size_z / 2 + wall)
    hx, hy = extent[0] / 2 - wall, extent[1] / 2 - wall
    taken: set[int] = set()
    for r in scene.itertuples(index=False):
        if r.object_id == pallet or r.object_id in exclude:
            continue
        d = np.array([r.x, r.y], dtype=float) - origin
        if abs(d[0]) <= hx and abs(d[1]) <= hy and r.z - r.size_z / 2 <= floor + 0.02:
            taken.add(min(range(len(slots)), key=lambda k: float(np.linalg.norm(slots[k] - origin - d))))
    for k, s in enumerate(slots):
        if k not in taken:
            return s, floor
    return None
