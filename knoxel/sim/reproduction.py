"""The reproduction scene: the new situation the learning robot must handle, kept open for execution."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from knoxel.scenario import Scenario
from knoxel.sim.camera import observe
from knoxel.sim.desk_cameras import DeskCameras
from knoxel.sim.params import SimParams, derive_seed
from knoxel.sim.robot import Robot
from knoxel.sim.world import World, properties_rows

SCENE_COLUMNS = ["object_id", "desk", "shape", "instance_of", "size_x", "size_y", "size_z", "capacity",
                 "r", "g", "b", "x", "y", "z", "seen", "last_seen"]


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


def _scene(world: World, xyz: dict[str, np.ndarray], colours, seen: dict[str, float] | None = None,
           now: float = 0.0) -> pd.DataFrame:
    """Scene rows of the objects in ``xyz``; ``seen``: object -> the time it was last measured
    (an object absent from it was measured now)."""
    rows = []
    for r in properties_rows(world, colours):
        if r["object_id"] not in xyz:
            continue
        x, y, z = (float(v) for v in xyz[r["object_id"]])
        desk = world.desk_at((x, y)) or world.nearest_desk((x, y))
        t = now if seen is None else seen[r["object_id"]]
        rows.append(dict(r, desk=desk, x=x, y=y, z=z, seen=t == now, last_seen=t))
    return pd.DataFrame(rows, columns=SCENE_COLUMNS).astype({"capacity": "Int64"})


@dataclass
class Memory:
    """What the robot remembers of the objects it saw: object -> (xyz, time seen, colour)."""

    where: dict[str, tuple[np.ndarray, float]] = field(default_factory=dict)
    colours: dict[str, tuple[float, float, float]] = field(default_factory=dict)


def _measured_frames(world: World, cameras: DeskCameras, seed: int, n_frames: int, fps: float) -> pd.DataFrame:
    """``n_frames`` measured frames taken ``1/fps`` s of sim time apart (the world keeps running)."""
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n_frames):
        if k:
            world.step(max(1, int(round(world.params.physics_hz / fps))))
        frames.append(cameras.frame(rng))
    return pd.concat(frames, ignore_index=True)


def perceive_scene(world: World, sigma: float, seed: int, n_frames: int = 10, fps: float = 30.0,
                   colours: dict[str, tuple[float, float, float]] | None = None,
                   cameras: DeskCameras | None = None, memory: Memory | None = None) -> pd.DataFrame:
    """The scene as the robot's camera perceives it (schemas.Scene).

    With ``cameras`` (the measured camera, ``knoxel.sim.desk_cameras``): positions are the mean
    over ``n_frames`` frames taken ``1/fps`` s of sim time apart of those the object was
    perceived in; colours from its own pixels. An object perceived in none of them is reported
    where ``memory`` last saw it (``seen`` false, ``last_seen`` then); one never seen is absent.
    Without ``cameras``: the paper's eq. (2), the mean of ``n_frames`` frames of true centres
    plus noise (``sigma`` m per axis), every object seen; colours rendered by the desk cameras
    (``colours``: as ``World.perceived_colours`` returns them, rendered earlier; None: now).
    An object is perceived at the desk whose top footprint contains its perceived xy (else the
    nearest desk).
    """
    if cameras is None:
        return _eq2_scene(world, sigma, seed, n_frames, fps, colours)
    memory = memory if memory is not None else Memory()
    frames = _measured_frames(world, cameras, seed, n_frames, fps)
    now = world.time
    for oid, xyz in frames.groupby("object_id")[["x", "y", "z"]].mean().iterrows():
        memory.where[str(oid)] = (xyz.to_numpy(float), now)
    if colours is None:
        memory.colours.update(cameras.colours())
    xyz = {oid: v[0] for oid, v in memory.where.items()}
    return _scene(world, xyz, memory.colours, seen={oid: v[1] for oid, v in memory.where.items()}, now=now)


def _eq2_scene(world: World, sigma: float, seed: int, n_frames: int, fps: float, colours) -> pd.DataFrame:
    world.start_recording(fps)
    world.step(max(0, int(round((n_frames - 1) * world.params.physics_hz / fps))))
    poses = world.stop_recording(0)
    poses = poses[poses.frame < n_frames]
    frames = observe(poses, sigma, seed)
    mean = frames.groupby("object_id")[["x", "y", "z"]].mean()
    xyz = {oid: mean.loc[oid].to_numpy() for oid in world.objects}
    return _scene(world, xyz, world.perceived_colours() if colours is None else colours, now=world.time)


def true_scene(world: World, colours: str = "declared") -> pd.DataFrame:
    """EVALUATION ONLY: the scene from the simulator's exact poses (schemas.Scene).

    ``colours``: "declared" (the scenario's rgb) or "rendered" (as the camera sees them).
    """
    xyz = {oid: np.array([ps.x, ps.y, ps.z]) for oid, ps in world.poses().items()}
    declared = {oid: tuple(o.spec.rgb) for oid, o in world.objects.items()}
    return _scene(world, xyz, world.perceived_colours() if colours == "rendered" else declared, now=world.time)
