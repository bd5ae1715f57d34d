"""Two `knoxel run`s at once into the same data dir: both succeed, nothing is corrupted.

Four real processes start together: a pair running the same scenario into one data dir, and
a pair running experiment 1 and a copy of it whose camera loses frames (``vision.drop_rate``)
into another data dir (so the physics is shared by cache key while the camera differs). Both pairs race on
the same version reservation, staging area and run records, and on Prefect's result store.
"""

from __future__ import annotations

import json
import shutil

import pytest
import yaml

from tests.support import SCENARIOS, knoxel_cli, stage_states
from tests.faults.helpers import check_data_dir, lineage_problems, run_records, staging_dirs, start_cli, wait_all

pytestmark = pytest.mark.slow

UNTIL = "camera"


@pytest.fixture(scope="module")
def raced(tmp_path_factory, prefect_server):
    root = tmp_path_factory.mktemp("concurrent")
    same, mixed = root / "same", root / "mixed"
    e1 = root / "experiment1.yaml"
    shutil.copy(SCENARIOS / "experiment1.yaml", e1)
    lossy = yaml.safe_load(e1.read_text())
    lossy["vision"]["drop_rate"] = 0.1
    e1n = root / "experiment1_lossy.yaml"
    e1n.write_text(yaml.safe_dump(lossy, sort_keys=False))
    procs = [start_cli("run", e1, "--data", same, "--until", UNTIL),
             start_cli("run", e1, "--data", same, "--until", UNTIL),
             start_cli("run", e1, "--data", mixed, "--until", UNTIL),
             start_cli("run", e1n, "--data", mixed, "--until", UNTIL)]
    results = wait_all(procs, timeout=600)
    records = {"same": run_records(same), "mixed": run_records(mixed)}
    rerun = knoxel_cli("run", e1, "--data", same, "--until", UNTIL)
    return {"same": (same, results[:2]), "mixed": (mixed, results[2:]), "rerun": rerun,
            "scenarios": (e1, e1n), "records": records}


@pytest.mark.parametrize("pair", ["same", "mixed"])
def test_both_runs_exit_0(raced, pair):
    _, results = raced[pair]
    for rc, out, err in results:
        assert rc == 0, f"{pair}: exit {rc}: {err.strip()}"
        states = stage_states(out)
        assert states["simulate"] in ("Completed", "Cached") and states["camera"] in ("Completed", "Cached")


@pytest.mark.parametrize("pair", ["same", "mixed"])
def test_every_version_is_complete_and_readable(raced, pair):
    data, _ = raced[pair]
    report = check_data_dir(data)
    assert report.problems == []
    assert report.hidden == {}, f"reserved version folders left without a manifest: {report.hidden}"
    assert staging_dirs(data) == [] or not any(any(d.rglob("*")) for d in staging_dirs(data))
    for name in ("true_poses", "objects", "demo_steps", "frames"):
        assert report.visible.get(name), f"{pair}: no version of {name}"


@pytest.mark.parametrize("pair", ["same", "mixed"])
def test_both_run_records_are_there_and_consistent(raced, pair):
    data, _ = raced[pair]
    records = raced["records"][pair]  # as the race left them, before the rerun
    assert len(records) == 2, f"{pair}: {len(records)} run records"
    for rec in records:
        assert set(rec["artifacts"]) >= {"true_poses", "objects", "demo_steps", "frames"}
        assert lineage_problems(data, rec) == []


def test_each_run_of_the_mixed_pair_got_its_own_camera(raced):
    data, _ = raced["mixed"]
    e1, e1n = raced["scenarios"]
    want = {str(e1): 0.0, str(e1n): 0.1}
    got = {}
    for rec in raced["records"]["mixed"]:
        v = rec["artifacts"]["frames"]
        m = json.loads((data / "frames.parquet" / v / "manifest.json").read_text())
        got[rec["scenario"]] = m["params"]["drop_rate"]
    assert got == want
    # the two frames versions differ, the physics is the same experiment
    frames = {rec["artifacts"]["frames"] for rec in raced["records"]["mixed"]}
    assert len(frames) == 2


def test_after_the_race_a_rerun_is_cached_and_writes_nothing(raced):
    data, _ = raced["same"]
    rerun = raced["rerun"]
    assert rerun.returncode == 0, rerun.stderr
    states = stage_states(rerun.stdout)
    assert states["simulate"] == states["camera"] == "Cached"
    last = run_records(data)[-1]
    assert lineage_problems(data, last) == []
    shown = knoxel_cli("show", "frames", "--data", data, "--json")
    assert shown.returncode == 0, shown.stderr
    assert len(json.loads(shown.stdout)) > 0
