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
