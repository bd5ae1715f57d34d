"""Rerun recordings of what happened: every demonstration and the reproduction, to watch in Rerun's viewer.

Evaluation side: built from the simulator's recorded body states (``body_states``,
``reproduction_states``), the scenario and the learner's artifacts. Per part (``demo0``, …,
``reproduction``) one ``.rrd`` file holds, on the timeline ``sim_time``:

- ``world/desks/<id>``: the desks (static boxes);
- ``world/objects/<id>``: each object as a box of its extent and declared colour, posed over time;
- ``world/robot/base`` and ``world/robot/<link>``: the mobile base and the Panda's links (its
  own visual meshes), posed by forward kinematics of the recorded joint positions;
- ``cameras/<desk>/rgb`` and ``cameras/<desk>/depth``: the desk camera's rendered RGB image and
  its depth (m) at ``image_fps``, rendered as the camera stage renders them
  (``knoxel.sim.desk_cameras``, at the run's ``vision.width`` x ``vision.height``);
- ``events``: OMUs and key frames (the key-frame stage's) as text events;
- ``speed/<id>``: each object's speed measured from the camera frames, as a time series;
- ``learned/concepts`` and ``learned/plan``: what was learned and planned, as text.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd

from knoxel.scenario import Scenario, SceneObject

TIMELINE = "sim_time"


@dataclass(frozen=True)
class Part:
    """One recorded episode: a demonstration (``demo`` >= 0) or the reproduction (``demo`` None)."""

    name: str
    objects: tuple[SceneObject, ...]
    desk: str | None                # the demonstration's desk (None: the reproduction's objects name theirs)
    robot_desk: str                 # where the robot was parked when the world was built
    states: pd.DataFrame            # schemas.BodyStates rows of this part
    demo: int | None


def _rgb255(rgb: Iterable[float]) -> list[int]:
    return [int(round(255 * float(c))) for c in rgb]


def _log_static(rr, scenario: Scenario, desk_top: float, thickness: float) -> None:
    for d in scenario.desks:
        rr.log(f"world/desks/{d.id}", rr.Boxes3D(centers=[[d.xy[0], d.xy[1], desk_top - thickness / 2]],
                                                  half_sizes=[[d.size[0] / 2, d.size[1] / 2, thickness / 2]],
                                                  colors=[[158, 122, 84]], labels=[d.id]), static=True)


def _log_object_shapes(rr, world) -> None:
    # a body's recorded pose is its centre of mass (pybullet's base frame), not its box centre
    for oid, o in world.objects.items():
        ex, ey, ez = o.extent
        rr.log(f"world/objects/{oid}", rr.Boxes3D(centers=[[-c for c in o.com]], half_sizes=[[ex / 2, ey / 2, ez / 2]],
                                                   colors=[_rgb255(o.spec.rgb)], labels=[oid], fill_mode="solid"),
               static=True)


def _rebuild(scenario: Scenario, part: Part, sim):
    """The part's world built as it was recorded (objects, then the robot), not settled: the states
    come from the record. A demonstration's is the camera stage's (``recorded_camera.rebuild``)."""
    from knoxel.sim.recorded_camera import rebuild
    from knoxel.sim.robot import Robot
    from knoxel.sim.world import World

    if part.demo is not None:
        return rebuild(scenario, part.demo, sim)
    world = World(scenario.desks, sim, seed=0)
    try:
        for o in part.objects:
            world.add_object(o, part.desk or o.desk)
        Robot(world, part.robot_desk)
    except Exception:
        world.close()
        raise
    return world


def _robot_links(world) -> list[tuple[int, str, str, tuple, tuple]]:
    """(link index, entity name, mesh file, visual offset position, orientation) of the arm's links."""
    from knoxel.sim._quiet import pybullet as p

    arm = world.robot.arm
    cid = world.client
    out = []
    for v in p.getVisualShapeData(arm, physicsClientId=cid):
        link, mesh = int(v[1]), v[4].decode()
        name = "link_base" if link < 0 else p.getJointInfo(arm, link, physicsClientId=cid)[12].decode()
        if mesh and Path(mesh).is_file():
            out.append((link, name, mesh, tuple(v[5]), tuple(v[6])))
    return out


def _log_robot_meshes(rr, links) -> None:
    for _, name, mesh, pos, orn in links:
        rr.log(f"world/robot/{name}/mesh", rr.Transform3D(translation=pos, quaternion=orn), static=True)
        rr.log(f"world/robot/{name}/mesh", rr.Asset3D(path=mesh), static=True)


def _log_robot_pose(rr, world, links, base_size: float, mount: float) -> None:
    from knoxel.sim._quiet import pybullet as p

    cid, arm = world.client, world.robot.arm
    for link, name, *_ in links:
        if link < 0:
            pos, orn = p.getBasePositionAndOrientation(arm, physicsClientId=cid)
        else:
            st = p.getLinkState(arm, link, computeForwardKinematics=True, physicsClientId=cid)
            pos, orn = st[4], st[5]
        rr.log(f"world/robot/{name}", rr.Transform3D(translation=pos, quaternion=orn))
    pos, _ = p.getBasePositionAndOrientation(world.robot.base_body, physicsClientId=cid)
    _, orn = p.getBasePositionAndOrientation(world.robot.base_body, physicsClientId=cid)
    rr.log("world/robot/base", rr.Boxes3D(centers=[pos], half_sizes=[[base_size / 2, base_size / 2, mount / 2]],
                                          quaternions=[orn], colors=[[64, 64, 77]], fill_mode="solid"))


def _metres(depth: np.ndarray, proj: np.ndarray) -> np.ndarray:
    """A depth buffer in [0, 1] as distance along the camera axis (m): the inverse of the
    projection, as ``knoxel.sim.vision.world_points`` reads it."""
    return (proj[2, 3] / ((2.0 * depth - 1.0) + proj[2, 2])).astype(np.float32)


def _log_images(rr, cameras) -> None:
    """Each desk camera's RGB and depth images now, as the camera stage renders them (``DeskCameras``),
    with the desks drawn (the measurement leaves them out while no object is below a desk top)."""
    for view, images in cameras.shots():
        rr.log(f"cameras/{view.desk}/rgb", rr.Image(images.rgb))
        rr.log(f"cameras/{view.desk}/depth", rr.DepthImage(_metres(images.depth, view.proj), meter=1.0))


SPEED_STEP = 0.2  # s: speeds from positions this far apart (the key-frame stage's 5 fps), not the camera's noise


def _log_speeds(rr, frames: pd.DataFrame) -> None:
    for oid, g in frames.sort_values("time").groupby("object_id"):
        t = g["time"].to_numpy(float)
        if len(t) > 1:  # thinned: at 30 Hz a few mm of camera noise reads as 0.3 m/s
            k = max(1, int(round(SPEED_STEP / max(float(np.median(np.diff(t))), 1e-9))))
            g = g.iloc[::k]
            t = g["time"].to_numpy(float)
        xyz = g[["x", "y", "z"]].to_numpy(float)
        if len(t) < 2:
            continue
        speed = np.linalg.norm(np.diff(xyz, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
        rr.send_columns(f"speed/{oid}", indexes=[rr.TimeColumn(TIMELINE, duration=t[1:])],
                        columns=rr.Scalars.columns(scalars=speed))


def _log_events(rr, omus: pd.DataFrame | None, keyframes: pd.DataFrame | None) -> None:
    for r in (omus.itertuples(index=False) if omus is not None else ()):
        rr.set_time(TIMELINE, duration=float(r.t_start))
        rr.log("events", rr.TextLog(f"OMU {r.omu} starts: {r.source_id} moves", level="INFO"))
        rr.set_time(TIMELINE, duration=float(r.t_end))
        rr.log("events", rr.TextLog(f"OMU {r.omu} ends: {r.source_id} at rest", level="INFO"))
    if keyframes is not None:
        for (k, t), g in keyframes.groupby(["keyframe", "time"]):
            src = g.loc[g["is_source"], "object_id"].tolist()
            rr.set_time(TIMELINE, duration=float(t))
            rr.log("events", rr.TextLog(f"key frame {k}: {', '.join(src) or '-'} put down", level="INFO"))


def _log_motion(rr, part: Part, world, sim, vision, fps: float, image_fps: float) -> None:
    """The objects' and the robot's poses at ``fps``, the desk cameras' images at ``image_fps``."""
    from knoxel.progress import progress
    from knoxel.sim.desk_cameras import DeskCameras

    links = _robot_links(world)
    _log_robot_meshes(rr, links)
    # the robot's own pixels must be fresh in every image, which the render cache does not promise
    cameras = DeskCameras(world, vision.model_copy(update={"cache": False}), whole=True)
    times = part.states.drop_duplicates("frame").sort_values("frame")[["frame", "time"]]
    step = max(1, int(round(len(times) / max(1.0, (times["time"].max() - times["time"].min()) * fps))))
    next_image = -np.inf
    shown = times.iloc[::step]
    with progress(len(shown), f"recording {part.name}") as advance:
        for frame, t in shown.itertuples(index=False):
            rows = part.states[part.states["frame"] == frame]
            world.set_body_states(rows)
            rr.set_time(TIMELINE, duration=float(t))
            for r in rows.itertuples(index=False):
                if r.body in world.objects:
                    rr.log(f"world/objects/{r.body}", rr.Transform3D(translation=[r.x, r.y, r.z],
                                                                      quaternion=[r.qx, r.qy, r.qz, r.qw]))
            _log_robot_pose(rr, world, links, sim.base_size, sim.arm_mount_height)
            if image_fps > 0 and t >= next_image:
                _log_images(rr, cameras)
                next_image = t + 1.0 / image_fps
            advance()


def record_part(part: Part, scenario: Scenario, sim, out: Path, texts: dict[str, str],
                frames: pd.DataFrame | None = None, omus: pd.DataFrame | None = None,
                keyframes: pd.DataFrame | None = None, fps: float = 10.0, image_fps: float = 2.0,
                vision=None) -> Path:
    """Write one part's recording to ``out`` (an ``.rrd`` file); ``vision``: the desk cameras'
    ``VisionParams`` (default: the defaults)."""
    import rerun as rr

    from knoxel.sim.vision_params import VisionParams

    rec = rr.RecordingStream("knoxel", recording_id=f"{scenario.name}-{part.name}")
    out.parent.mkdir(parents=True, exist_ok=True)
    with rec:
        rr.save(str(out))
        _log_static(rr, scenario, sim.desk_height, sim.desk_thickness)
        for name, text in texts.items():
            rr.log(f"learned/{name}", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
        with _rebuild(scenario, part, sim) as world:
            _log_object_shapes(rr, world)
            _log_motion(rr, part, world, sim, vision or VisionParams(), fps, image_fps)
        if frames is not None and len(frames):
            _log_speeds(rr, frames)
        _log_events(rr, omus, keyframes)
        rr.disconnect()
    return out


def _texts(store) -> dict[str, str]:
    from knoxel.report import views

    out = {}
    try:
        recs = views.concepts(store, store.current("concepts")).records
        out["concepts"] = "\n".join(f"- {c['words']} ({c['relation']}, {c['formula'] or '-'})" for c in recs) or "(none)"
    except Exception:  # noqa: BLE001 - a run that stopped before the concepts: nothing to show
        pass
    try:
        plan = store.load(store.current("plan"))
        out["plan"] = "\n".join(f"{int(r.step)}. {r.action} {' '.join(map(str, r.arguments))}"
                                for r in plan.itertuples(index=False)) or "(empty plan)"
    except Exception:  # noqa: BLE001
        pass
    return out


def _optional(store, name: str) -> pd.DataFrame | None:
    try:
        return store.load(store.current(name))
    except Exception:  # noqa: BLE001 - not made (yet): the recording leaves that part out
        return None


def scenario_of(store) -> Scenario:
    """The scenario of the data dir's most recent run."""
    from knoxel.errors import InputError
    from knoxel.scenario import load_scenario

    runs = store.runs()
    if not runs:
        raise InputError(f"{store.root}: no run recorded here")
    from knoxel.store.resources import scenario_file

    return load_scenario(scenario_file(runs[-1]["scenario"]))  # a relative path: as given, or a shipped one


def write_recordings(data: str | Path, out: str | Path | None = None, fps: float = 10.0,
                     image_fps: float = 2.0) -> list[Path]:
    """One ``.rrd`` per demonstration and one for the reproduction, from a data dir's current versions."""
    from knoxel.config import load_config
    from knoxel.store import Store

    store = Store(data)
    scenario = scenario_of(store)
    config = load_config(store.runs()[-1].get("overrides") or {})
    sim, vision = config.sim, config.vision
    out = Path(out) if out is not None else Path(data) / "view"
    texts = _texts(store)
    states = _optional(store, "body_states")
    frames, omus, keyframes = (_optional(store, n) for n in ("frames", "omus", "keyframes"))
    written = []
    if states is not None:
        for d, g in states.groupby("demo", sort=True):
            demo = scenario.demonstrations[int(d)]
            part = Part(f"demo{int(d)}", tuple(demo.objects), demo.desk, demo.desk, g, int(d))
            pick = (lambda t: None if t is None else t[t["demo"] == int(d)])
            written.append(record_part(part, scenario, sim, out / f"{part.name}.rrd", texts, pick(frames), pick(omus),
                                       pick(keyframes), fps=fps, image_fps=image_fps, vision=vision))
    rep_states = _optional(store, "reproduction_states")
    if rep_states is not None:
        rep = scenario.reproduction
        part = Part("reproduction", tuple(rep.objects), None, rep.robot.desk, rep_states, None)
        written.append(record_part(part, scenario, sim, out / "reproduction.rrd", texts, fps=fps, image_fps=image_fps,
                                   vision=vision))
    return written
