"""The reproduction scene: the new situation the learning robot must handle, kept open for execution."""

from __future__ import annotations

import numpy as np
import pandas as pd

from knoxel.scenario import Scenario
from knoxel.sim.camera import observe
from knoxel.sim.params import SimParams, derive_seed
from knoxel.sim.robot import Robot
from knoxel.sim.world import World, properties_rows

SCENE_COLUMNS = ["object_id", "desk", "shape", "instance_of", "size_x", "size_y", "size_z", "capacity",
                 "r", "g", "b", "x", "y", "z"]


def build_reproduction(scenario: Scenario, params: SimParams | None = None) -> World:
    """A settled world with ``scenario.reproduction``'s objects on their desks and the learning
    robot (``world.robot``, no placement jitter) parked at ``reproduction.robot.desk``.
    The caller owns the world: close it (or use it as a context manager) when done."""
    params = params or SimParams()
    rep = scenario.reproduction
    world = World(scenario.desks, params, seed=derive_seed(scenario.seed, "reproduction"))
    try:
        for o in rep.objects:
            world.add_object(o, o.desk)
        Robot(world, rep.robot.desk, jitter=0.0)
        world.settle(max_time=3.0)
    except Exception:
        world.close()
        raise
    return world


def _scene(world: World, xyz: dict[str, np.ndarray], colours) -> pd.DataFrame:
    rows = []
    for r in properties_rows(world, colours):
        x, y, z = (float(v) for v in xyz[r["object_id"]])
        desk = world.desk_at((x, y)) or world.nearest_desk((x, y))
        rows.append(dict(r, desk=desk, x=x, y=y, z=z))
    return pd.DataFrame(rows, columns=SCENE_COLUMNS).astype({"capacity": "Int64"})


def perceive_scene(world: World, sigma: float, seed: int, n_frames: int = 10, fps: float = 30.0,
                   colours: dict[str, tuple[float, float, float]] | None = None) -> pd.DataFrame:
    """The scene as the robot's camera perceives it (schemas.Scene).

    Positions: the mean of ``n_frames`` noisy camera frames (eq. 2, ``sigma`` m per axis)
    taken ``1/fps`` s of sim time apart (the world keeps running). Colours: rendered by the
    desk cameras (median of each object's visible pixels). An object is perceived at the desk
    whose top footprint contains its perceived xy (else the nearest desk). ``colours``: as
    ``World.perceived_colours`` returns them, rendered earlier (None: rendered now).
    """
    world.start_recording(fps)
    world.step(max(0, int(round((n_frames - 1) * world.params.physics_hz / fps))))
    poses = world.stop_recording(0)
    poses = poses[poses.frame < n_frames]
    frames = observe(poses, sigma, seed)
    mean = frames.groupby("object_id")[["x", "y", "z"]].mean()
    xyz = {oid: mean.loc[oid].to_numpy() for oid in world.objects}
    return _scene(world, xyz, world.perceived_colours() if colours is None else colours)


def true_scene(world: World, colours: str = "declared") -> pd.DataFrame:
    """EVALUATION ONLY: the scene from the simulator's exact poses (schemas.Scene).

    ``colours``: "declared" (the scenario's rgb) or "rendered" (as the camera sees them).
    """
    xyz = {oid: np.array([ps.x, ps.y, ps.z]) for oid, ps in world.poses().items()}
    return _scene(world, xyz, world.perceived_colours() if colours == "rendered" else {})
