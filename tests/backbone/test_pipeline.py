"""The pipeline through the real CLI, Prefect server and simulator: caching and versions."""

import json
import shutil

import pandas as pd
import pytest
import yaml

from tests.support import SCENARIOS, knoxel_cli, stage_states

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def learned(tmp_path_factory, prefect_server):
    """Experiment 1 run up to the knoxels, twice, then once with a camera that loses frames, then
    once with another sigma (eq. 2's noise, which the measured camera does not read)."""
    root = tmp_path_factory.mktemp("pipeline")
    data = root / "data"
    scenario = root / "experiment1.yaml"
    shutil.copy(SCENARIOS / "experiment1.yaml", scenario)
    first = knoxel_cli("run", scenario, "--data", data, "--until", "knoxels")
    second = knoxel_cli("run", scenario, "--data", data, "--until", "knoxels")
    runs = []
    for key, value in (("drop_rate", 0.1), ("sigma", 0.005)):
        edited = yaml.safe_load(scenario.read_text())
        edited["vision"][key] = value
        other = root / f"experiment1_{key}.yaml"
        other.write_text(yaml.safe_dump(edited, sort_keys=False))
        runs.append(knoxel_cli("run", other, "--data", data, "--until", "knoxels"))
    return data, first, second, runs[0], runs[1]


def test_first_run_writes_frames_for_both_demonstrations(learned):
    data, first, _, _, _ = learned
    assert first.returncode == 0, first.stderr
    states = stage_states(first.stdout)
    assert states["simulate"] == states["camera"] == states["keyframes"] == states["knoxels"] == "Completed"
    listed = knoxel_cli("show", "frames", "--data", data, "--json")
    frames = pd.DataFrame(json.loads(listed.stdout))
    assert sorted(frames["demo"].unique()) == [0, 1]
    assert set(frames["object_id"]) >= {"green_cube_1", "orange_cylinder_2"}


def test_identical_rerun_is_cached_and_writes_nothing(learned):
    data, _, second, _, _ = learned
    assert second.returncode == 0, second.stderr
    states = stage_states(second.stdout)
    assert {states[s] for s in ("simulate", "camera", "keyframes", "knoxels")} == {"Cached"}


def test_a_camera_change_reruns_exactly_the_stages_downstream_of_it(learned):
    data, _, _, lossy, _ = learned
    assert lossy.returncode == 0, lossy.stderr
    states = stage_states(lossy.stdout)
    assert states["simulate"] == "Cached"  # the physics does not depend on the camera
    assert states["camera"] == states["keyframes"] == states["knoxels"] == "Completed"
    versions = knoxel_cli("versions", "frames", "--data", data)
    lines = versions.stdout.strip().splitlines()
    assert versions.returncode == 0 and len(lines) == 2
    assert len(knoxel_cli("versions", "true_poses", "--data", data).stdout.strip().splitlines()) == 1
    rates = []
    for line in lines:
        v = line.split()[0]
        shown = knoxel_cli("show", "frames", "--data", data, "--version", v, "--json")
        assert shown.returncode == 0, shown.stderr
        rates.append(json.loads((data / "frames.parquet" / v / "manifest.json").read_text())["params"]["drop_rate"])
    assert sorted(rates) == [0.0, 0.1]


def test_a_new_sigma_reruns_nothing_of_the_measured_camera(learned):
    data, _, _, _, noisier = learned
    assert noisier.returncode == 0, noisier.stderr
    assert set(stage_states(noisier.stdout)[s] for s in ("simulate", "camera", "keyframes", "knoxels")) == {"Cached"}


def test_one_stage_alone_on_pinned_inputs(learned):
    data, _, _, _, _ = learned
    frames_versions = [l.split()[0] for l in knoxel_cli("versions", "frames", "--data", data).stdout.splitlines()]
    before = len(knoxel_cli("versions", "keyframes", "--data", data).stdout.splitlines())
    scenario = SCENARIOS / "experiment1.yaml"
    # keyframes on the first frames version already exist: Cached, nothing new
    again = knoxel_cli("stage", "keyframes", scenario, "--data", data, "--version", f"frames={frames_versions[0]}")
    assert again.returncode == 0, again.stderr
    assert stage_states(again.stdout)["keyframes"] == "Cached"
    # with another parameter it runs alone and writes one new version
    other = knoxel_cli("stage", "keyframes", scenario, "--data", data, "--version", f"frames={frames_versions[0]}",
                       "--set", "keyframes.n_average=5")
    assert other.returncode == 0, other.stderr
    assert stage_states(other.stdout) == {"keyframes": "Completed"}
    assert len(knoxel_cli("versions", "keyframes", "--data", data).stdout.splitlines()) == before + 1


def test_pinning_a_missing_version_is_one_clear_error(learned):
    data, _, _, _, _ = learned
    r = knoxel_cli("stage", "keyframes", SCENARIOS / "experiment1.yaml", "--data", data,
                   "--version", "frames=2000-01-01T00.00.00.000Z")
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "no version" in r.stderr


def test_broken_scenario_exits_2_and_writes_nothing(tmp_path, prefect_server):
    bad = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    bad["demonstrations"][0]["objects"][0]["shape"] = "sphere"
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(bad))
    data = tmp_path / "data"
    r = knoxel_cli("run", f, "--data", data)
    assert r.returncode == 2
    assert r.stderr.strip() == f"knoxel: {f}: demonstrations[0].objects[0].shape: 'sphere' is not one of 'cube', 'cylinder', 'prism' or 'pallet'"
    assert not data.exists()
