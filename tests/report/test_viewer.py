"""`knoxel view`: Rerun recordings of each demonstration and the reproduction, read back with Rerun's own API.

What is checked comes from outside the viewer: the objects from the scenario file, the Panda's
link names from its URDF loaded in a fresh pybullet client, and the poses from the data dir's
Parquet files read with pandas.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from tests.support import SCENARIOS, knoxel_cli

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("run-experiment1")]


@pytest.fixture(scope="module")
def recordings(scenario_runs, tmp_path_factory) -> tuple[Path, list[Path]]:
    data, r = scenario_runs["experiment1"]
    assert r.returncode == 0, r.stderr
    copy = tmp_path_factory.mktemp("view") / "e1"
    shutil.copytree(data, copy)
    out = copy / "rrd"
    v = knoxel_cli("view", "--data", copy, "--out", out, "--image-fps", "0.5")
    assert v.returncode == 0, v.stderr
    return copy, [Path(line) for line in v.stdout.split()]


def _table(path: Path) -> pd.DataFrame:
    import rerun as rr

    server = rr.server.Server(datasets={"d": [str(path)]})
    client = rr.catalog.CatalogClient(server.url())
    return client.get_dataset("d").filter_contents("/world/**").reader(index="sim_time").to_pandas()


def _panda_links() -> set[str]:
    import pybullet as p
    import pybullet_data

    cid = p.connect(p.DIRECT)
    try:
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
        arm = p.loadURDF("franka_panda/panda.urdf", physicsClientId=cid)
        shaped = {v[1] for v in p.getVisualShapeData(arm, physicsClientId=cid)}
        return {p.getJointInfo(arm, j, physicsClientId=cid)[12].decode() for j in shaped if j >= 0}
    finally:
        p.disconnect(cid)


def test_one_recording_per_demonstration_and_the_reproduction(recordings):
    _, paths = recordings
    scenario = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    expected = [f"demo{k}.rrd" for k in range(len(scenario["demonstrations"]))] + ["reproduction.rrd"]
    assert [p.name for p in paths] == expected and all(p.stat().st_size > 0 for p in paths)


@pytest.mark.parametrize("part", ["demo0", "reproduction"])
def test_every_object_and_robot_link_moves_over_time(recordings, part):
    _, paths = recordings
    table = _table(next(p for p in paths if p.stem == part))
    scenario = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    objects = (scenario["demonstrations"][0]["objects"] if part == "demo0" else scenario["reproduction"]["objects"])
    for o in objects:
        col = f"/world/objects/{o['id']}:Transform3D:translation"
        assert col in table and table[col].notna().sum() > 10, (o["id"], part)
    for link in _panda_links():
        col = f"/world/robot/{link}:Transform3D:translation"
        assert col in table and table[col].notna().sum() > 10, (link, part)
    hand = np.stack(table["/world/robot/panda_hand:Transform3D:translation"].dropna().map(lambda v: np.asarray(v[0])))
    assert np.ptp(hand, axis=0).max() > 0.1  # the hand travels: these are poses over time, not one pose


def test_object_poses_are_the_recorded_body_states(recordings):
    data, paths = recordings
    table = _table(next(p for p in paths if p.stem == "demo0"))
    states = pd.concat(pd.read_parquet(f) for f in (data / "body_states.parquet").glob("*/body_states.parquet"))
    states = states[(states["demo"] == 0)]
    oid = str(states[~states["body"].str.startswith("robot")]["body"].iloc[0])
    col = f"/world/objects/{oid}:Transform3D:translation"
    rows = table[["sim_time", col]].dropna()
    checked = 0
    for t, v in zip(rows["sim_time"], rows[col]):
        seconds = pd.Timedelta(t).total_seconds()
        match = states[(states["body"] == oid) & (np.isclose(states["time"], seconds, atol=1e-6))]
        if len(match):
            np.testing.assert_allclose(np.asarray(v[0]), match[["x", "y", "z"]].to_numpy(float)[0], atol=1e-5)
            checked += 1
    assert checked > 10


def _images(path: Path) -> pd.DataFrame:
    import rerun as rr

    server = rr.server.Server(datasets={"d": [str(path)]})
    client = rr.catalog.CatalogClient(server.url())
    return client.get_dataset("d").filter_contents("/cameras/**").reader(index="sim_time").to_pandas()


def _pixels(row, entity: str, kind: str, dtype) -> np.ndarray:
    fmt = row[f"{entity}:{kind}:format"][0]
    raw = np.asarray(row[f"{entity}:{kind}:buffer"][0], dtype=np.uint8).tobytes()
    return np.frombuffer(raw, dtype=dtype).reshape(fmt["height"], fmt["width"], -1).squeeze()


def _camera(desk_xy, width: int, height: int):
    """A desk camera's view and projection, from the simulator's camera parameters in a fresh pybullet client."""
    import pybullet as p

    from knoxel.sim.params import SimParams

    s = SimParams()
    top = s.desk_height
    eye = [desk_xy[0], desk_xy[1] - s.camera_back, top + s.camera_up]
    target = [desk_xy[0], desk_xy[1] + 0.05, top]  # the camera looks 5 cm beyond the desk's centre
    cid = p.connect(p.DIRECT)
    try:
        view = np.asarray(p.computeViewMatrix(eye, target, [0, 0, 1], physicsClientId=cid)).reshape(4, 4).T
        proj = np.asarray(p.computeProjectionMatrixFOV(s.render_fov, width / height, 0.05, 6.0,
                                                       physicsClientId=cid)).reshape(4, 4).T
    finally:
        p.disconnect(cid)
    return view, proj, float(np.linalg.norm(np.subtract(target, eye)))


def test_the_desk_cameras_rgb_and_depth_images_are_in_the_recording(recordings):
    """Point 2's camera images: each desk camera's RGB and depth at the asked rate, at the
    camera's size; the depth is in metres (at the image centre, the camera's distance to the
    desk point it looks at) and each object shows its declared colour where its recorded
    position projects into the image."""
    from knoxel.sim.vision_params import VisionParams

    data, paths = recordings
    scenario = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    desks = {d["id"]: d["xy"] for d in scenario["desks"]}
    images = _images(next(p for p in paths if p.stem == "demo0"))
    states = pd.concat(pd.read_parquet(f) for f in (data / "body_states.parquet").glob("*/body_states.parquet"))
    states = states[states["demo"] == 0]
    duration = states["time"].max() - states["time"].min()
    w, h = VisionParams().width, VisionParams().height
    for desk, xy in desks.items():
        rgb_col, depth_col = f"/cameras/{desk}/rgb:Image:buffer", f"/cameras/{desk}/depth:DepthImage:buffer"
        shots = images[["sim_time", rgb_col, depth_col]].dropna()
        assert abs(len(shots) - (int(duration * 0.5) + 1)) <= 1, (desk, len(shots), duration)  # --image-fps 0.5
        first = images.loc[shots.index[0]]
        rgb = _pixels(first, f"/cameras/{desk}/rgb", "Image", np.uint8)
        depth = _pixels(first, f"/cameras/{desk}/depth", "DepthImage", np.float32)
        assert rgb.shape == (h, w, 3) and depth.shape == (h, w)
        view, proj, distance = _camera(xy, w, h)
        assert abs(float(depth[h // 2 - 1, w // 2 - 1]) - distance) < 0.01, desk
        if desk != scenario["demonstrations"][0]["desk"]:
            continue
        t0 = pd.Timedelta(first["sim_time"]).total_seconds()
        at = states[np.isclose(states["time"], t0, atol=1e-6)].set_index("body")
        for o in scenario["demonstrations"][0]["objects"]:
            clip = proj @ view @ np.array([*at.loc[o["id"], ["x", "y", "z"]].to_numpy(float), 1.0])
            col, row = ((clip[0] / clip[3] + 1) / 2 * w), ((1 - clip[1] / clip[3]) / 2 * h)
            seen = np.median(rgb[int(row) - 1:int(row) + 2, int(col) - 1:int(col) + 2].reshape(-1, 3), axis=0)
            declared = np.asarray(o["rgb"], float)
            cosine = seen @ declared / (np.linalg.norm(seen) * np.linalg.norm(declared))
            assert cosine > 0.95, (o["id"], seen, declared)
