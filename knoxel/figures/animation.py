"""Moving pictures: animated GIFs of the demonstrations and of the reproduction.

Rendered headless with pybullet's TinyRenderer (``World.render_desk``). These are *replays
for pictures*, not physics: a render-only world is built (the demonstration's layout with
``build_demo_world``, the reproduction's with ``build_reproduction``), then, frame by frame,
every body is put where a recorded table says it was and the desk cameras take a picture.
Nothing is stepped between frames.

- With the recorded body states (``body_states``, ``reproduction_states``: every object's and
  the robot's pose and joints at the camera rate), the robot is replayed too, so a dropped
  object or a knocked-over tower shows as it happened (``states_gif``).
- Without them (data dirs written before they were recorded): ``demonstration_gif`` replays
  the objects' ``true_poses`` and ``reproduction_gif`` the scene the robot perceived after each
  plan step, the robot taken out of the world rather than left standing still while objects fly.

Each returns the GIF as bytes (imageio, looping).
"""

from __future__ import annotations

import io
import json
import math
from typing import Iterable

import numpy as np
import pandas as pd
from PIL import Image, ImageDraw, ImageFont

from knoxel.scenario import Scenario
from knoxel.sim import SimParams, World, build_demo_world, build_reproduction

GIF_WIDTH, GIF_HEIGHT = 240, 180  # per desk camera, objects only
STATES_WIDTH, STATES_HEIGHT = 480, 360  # per desk camera, with the robot: its links must be legible
DEMO_FPS = 6.0
MAX_FRAMES = 60
STEP_SECONDS = 0.9   # how long one plan step stays on screen
HOLD_SECONDS = 1.6   # how long the before / after scenes stay on screen


def render_params(params: SimParams | None = None, width: int = GIF_WIDTH, height: int = GIF_HEIGHT) -> SimParams:
    """``params`` (default: the defaults) with a small camera image for animations."""
    return (params or SimParams()).model_copy(update={"render_width": int(width), "render_height": int(height)})


def place(world: World, obj_id: str, x: float, y: float, z: float, yaw: float | None = None) -> None:
    """Put object ``obj_id``'s *centre* at (x, y, z), upright with ``yaw`` (default: its current yaw).

    Poses in knoxel's tables are object centres; pybullet's base position is the centre of
    mass, which differs for prisms and pallets, so the offset is applied here.
    """
    import pybullet as p

    o = world.objects[obj_id]
    if yaw is None:
        yaw = world.pose(obj_id).yaw
    orn = p.getQuaternionFromEuler([0.0, 0.0, float(yaw)])
    pos = [float(x), float(y), float(z)]
    if o.com != (0.0, 0.0, 0.0):
        pos, _ = p.multiplyTransforms(pos, orn, list(o.com), [0, 0, 0, 1])
    p.resetBasePositionAndOrientation(o.body, pos, orn, physicsClientId=world.client)


def without_robot(world: World) -> World:
    """Remove the robot's bodies from a render-only world (objects move without it in a replay)."""
    import pybullet as p

    robot = world.robot
    if robot is not None:
        for body in (getattr(robot, "arm", None), getattr(robot, "base_body", None)):
            if body is not None:
                p.removeBody(body, physicsClientId=world.client)
        world.robot = None
    return world


def _caption(img: np.ndarray, text: str) -> np.ndarray:
    """The image with a one-line caption bar along its bottom edge."""
    im = Image.fromarray(img, mode="RGB")
    bar = 16
    out = Image.new("RGB", (im.width, im.height + bar), (24, 24, 28))
    out.paste(im, (0, 0))
    draw = ImageDraw.Draw(out)
    try:
        font = ImageFont.load_default(size=11)
    except TypeError:  # pragma: no cover - older Pillow
        font = ImageFont.load_default()
    draw.text((4, im.height + 2), text, fill=(235, 235, 235), font=font)
    return np.asarray(out)


def _render(world: World, desks: Iterable[str]) -> np.ndarray:
    return np.concatenate([world.render_desk(d)[0] for d in desks], axis=1)


def encode_gif(frames: list[np.ndarray], durations: float | list[float]) -> bytes:
    """Frames (uint8 RGB, one size) as a looping GIF; ``durations`` in seconds (one, or per frame)."""
    import imageio.v3 as iio

    if not frames:
        raise ValueError("no frames to animate")
    if isinstance(durations, (int, float)):
        durations = [float(durations)] * len(frames)
    ms = [int(round(1000 * d)) for d in durations]
    return iio.imwrite("<bytes>", np.stack(frames), extension=".gif", duration=ms, loop=0)


def frame_numbers(frames: Iterable[int], max_frames: int = MAX_FRAMES) -> list[int]:
    """Every k-th of ``frames`` (sorted), k chosen so that at most ``max_frames`` remain; the
    last frame is always kept (it shows how the demonstration ended)."""
    fs = sorted(set(int(f) for f in frames))
    if not fs:
        return []
    k = max(1, math.ceil(len(fs) / max(1, max_frames - 1)))
    picked = fs[::k]
    if picked[-1] != fs[-1]:
        picked = picked[: max_frames - 1] + [fs[-1]]
    return picked[:max_frames]


def demonstration_gif(scenario: Scenario, demo: int, true_poses: pd.DataFrame, params: SimParams | None = None,
                      max_frames: int = MAX_FRAMES, fps: float = DEMO_FPS) -> bytes:
    """An animated GIF of demonstration ``demo``: its recorded true poses replayed, its desk's camera."""
    poses = true_poses[true_poses["demo"] == demo]
    if poses.empty:
        raise ValueError(f"true_poses has no frames of demonstration {demo}")
    desk = scenario.demonstrations[demo].desk
    picked = frame_numbers(poses["frame"], max_frames)
    by_frame = {f: g for f, g in poses[poses["frame"].isin(picked)].groupby("frame")}
    images = []
    with build_demo_world(scenario, demo, render_params(params)) as world:
        without_robot(world)
        for f in picked:
            g = by_frame[f]
            for r in g.itertuples(index=False):
                if r.object_id in world.objects:
                    place(world, r.object_id, r.x, r.y, r.z, r.yaw)
            t = float(g["time"].iloc[0])
            images.append(_caption(_render(world, [desk]), f"demonstration {demo}   t = {t:5.1f} s"))
    return encode_gif(images, 1.0 / fps)


def states_gif(world: World, desks: list[str], states: pd.DataFrame, label: str, max_frames: int = MAX_FRAMES,
               fps: float = DEMO_FPS) -> bytes:
    """Every k-th recorded state (``schemas.BodyStates`` rows of one episode) replayed in ``world``
    (built as the episode's was: the same bodies in the same order), the robot included."""
    picked = frame_numbers(states["frame"], max_frames)
    images = []
    for f, g in states[states["frame"].isin(picked)].groupby("frame", sort=True):
        world.set_body_states(g)
        t = float(g["time"].iloc[0])
        images.append(_caption(_render(world, desks), f"{label}   t = {t:5.1f} s"))
    return encode_gif(images, 1.0 / fps)


def demonstration_states_gif(scenario: Scenario, demo: int, body_states: pd.DataFrame,
                             params: SimParams | None = None, max_frames: int = MAX_FRAMES) -> bytes:
    """Demonstration ``demo`` replayed from its recorded body states, the robot included, its desk's camera."""
    states = body_states[body_states["demo"] == demo]
    if states.empty:
        raise ValueError(f"body_states has no frames of demonstration {demo}")
    with build_demo_world(scenario, demo, render_params(params, STATES_WIDTH, STATES_HEIGHT)) as world:
        return states_gif(world, [scenario.demonstrations[demo].desk], states, f"demonstration {demo}", max_frames)


def reproduction_states_gif(scenario: Scenario, states: pd.DataFrame, params: SimParams | None = None,
                            max_frames: int = MAX_FRAMES) -> bytes:
    """The reproduction replayed from its recorded body states, the robot included, every desk side by side."""
    with build_reproduction(scenario, render_params(params, STATES_WIDTH, STATES_HEIGHT)) as world:
        return states_gif(world, list(world.desks), states, "reproduction", max_frames)


def _step_text(row) -> str:
    args = row.arguments
    if isinstance(args, str):
        try:
            args = json.loads(args)
        except ValueError:
            args = [args]
    text = f"{row.action} {' '.join(map(str, list(args)))}"
    if int(row.attempt) > 0:
        text = f"replan {int(row.attempt)}: {text}"
    return f"step {int(row.step) + 1}: {text}" + ("" if bool(row.observed) else "  (not seen)")


def reproduction_gif(scenario: Scenario, execution_log: pd.DataFrame | None = None,
                     final_truth: pd.DataFrame | None = None, params: SimParams | None = None,
                     max_frames: int = MAX_FRAMES) -> bytes:
    """An animated GIF of the reproduction: before, one frame per executed step, after.

    Step frames put every object where the robot perceived it after that step (the log's
    ``poses``: object centres; yaw unknown, so each object keeps its last yaw). The last frame
    shows ``final_truth`` (the simulator's exact final scene) when given.
    """
    images, durations = [], []
    with build_reproduction(scenario, render_params(params)) as world:
        without_robot(world)
        desks = list(world.desks)
        images.append(_caption(_render(world, desks), "before execution"))
        durations.append(HOLD_SECONDS)
        rows = [] if execution_log is None else list(execution_log.itertuples(index=False))
        for row in rows[: max(0, max_frames - 2)]:
            try:
                seen = json.loads(row.poses) if row.poses else {}
            except ValueError:
                seen = {}
            for oid, xyz in seen.items():
                if oid in world.objects and len(xyz) == 3:
                    place(world, oid, *xyz)
            images.append(_caption(_render(world, desks), _step_text(row)))
            durations.append(STEP_SECONDS)
        if final_truth is not None and not final_truth.empty:
            for r in final_truth.itertuples(index=False):
                if r.object_id in world.objects:
                    place(world, r.object_id, r.x, r.y, r.z)
            images.append(_caption(_render(world, desks), "after execution (the simulator's truth)"))
            durations.append(HOLD_SECONDS)
    if len(images) == 1:  # nothing was executed: still an animation of one scene
        images.append(images[0])
        durations.append(HOLD_SECONDS)
    return encode_gif(images, durations)


def gif_frames(data: bytes) -> int:
    """How many frames a GIF has (for checks and reports)."""
    with Image.open(io.BytesIO(data)) as im:
        return int(getattr(im, "n_frames", 1))
