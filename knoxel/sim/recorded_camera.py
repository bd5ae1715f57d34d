"""The demonstrations' camera: the recorded physics re-rendered and measured, frame by frame.

The ``simulate`` stage records every movable body's state (``schemas.BodyStates``) at the
scenario's frame rate; this module rebuilds each demonstration's world (desks, objects, the
robot) without stepping the physics, puts it in each recorded state at the camera's rate
(``VisionParams.fps``), renders the desk cameras and measures the frame
(``knoxel.sim.vision.measure``). A camera parameter therefore changes no physics.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from knoxel.scenario import Scenario
from knoxel.sim.camera import FRAME_COLUMNS
from knoxel.sim.desk_cameras import DeskCameras
from knoxel.sim.params import SimParams, derive_seed
from knoxel.sim.robot import Robot
from knoxel.sim.vision_params import VisionParams
from knoxel.sim.world import POSE_COLUMNS, World


def render_step(body_states: pd.DataFrame, fps: float) -> int:
    """Every how many recorded frames one is rendered (>= 1)."""
    times = body_states.drop_duplicates("frame").sort_values("frame")["time"].to_numpy(float)
    if len(times) < 2:
        return 1
    dt = float(np.median(np.diff(times)))
    return max(1, int(round(1.0 / (dt * fps)))) if dt > 0 else 1


def rebuild(scenario: Scenario, demo_index: int, params: SimParams) -> World:
    """The demonstration's world as built for its recording, unsettled (its states come from the record)."""
    demo = scenario.demonstrations[demo_index]
    world = World(scenario.desks, params, seed=0)
    try:
        for o in demo.objects:
            world.add_object(o, demo.desk)
        Robot(world, demo.desk)
    except Exception:
        world.close()
        raise
    return world


def _runs(values: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) of each run of equal neighbours in ``values``, in order (none for none)."""
    if len(values) == 0:
        return []
    starts = np.flatnonzero(np.r_[True, values[1:] != values[:-1]])
    return list(zip(starts.tolist(), np.r_[starts[1:], len(values)].tolist()))


def film_demonstration(scenario: Scenario, demo_index: int, states: pd.DataFrame, sim: SimParams,
                       vision: VisionParams, seed: int) -> tuple[pd.DataFrame, DeskCameras]:
    """schemas.Frames of one demonstration (``states``: its BodyStates rows) and the cameras used."""
    step = render_step(states, vision.fps)
    rng = np.random.default_rng(derive_seed(seed, "camera", demo_index))
    rows = []
    # the rendered frames' rows taken apart once (per frame, pandas cost a tenth of the stage)
    shown = states[states["frame"] % step == 0].sort_values("frame", kind="stable")
    names, joints = shown["body"].tolist(), shown["joints"].tolist()
    poses, times = shown[list(POSE_COLUMNS)].to_numpy(float).tolist(), shown["time"].to_numpy(float)
    with rebuild(scenario, demo_index, sim) as world:
        cams = DeskCameras(world, vision)
        for k, (a, b) in enumerate(_runs(shown["frame"].to_numpy())):
            world.set_body_state_rows(names[a:b], poses[a:b], joints[a:b])
            t = float(times[a])
            rows.extend((demo_index, k, t, d["object_id"], d["x"], d["y"], d["z"]) for d in cams.perceived(rng))
    return pd.DataFrame(rows, columns=FRAME_COLUMNS), cams


def film_demonstrations(scenario: Scenario, body_states: pd.DataFrame, sim: SimParams, vision: VisionParams,
                        seed: int) -> pd.DataFrame:
    """schemas.Frames of every demonstration, measured in rendered images."""
    out = [film_demonstration(scenario, int(d), s, sim, vision, seed)[0]
           for d, s in body_states.groupby("demo", sort=True)]
    return pd.concat(out, ignore_index=True) if out else pd.DataFrame(columns=FRAME_COLUMNS)
