"""`knoxel run` prints its verdict, reruns from a stage on (`--from`), and fails a run whose goal
does not hold by the simulator's truth even when perception says it holds (issues 22 and 19).

Every run is real: one run of experiment1 through the real CLI, Prefect server, simulator and
planners, then reruns of its last stages on the stored learning and plan.
"""

from __future__ import annotations

import json

import pytest
import yaml

from knoxel.cli import goal_failure
from knoxel.store import Store
from tests.conftest import SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow

LEARNING = ("simulate", "camera", "keyframes", "knoxels", "projections", "clusters", "concepts",
            "scene", "domain", "problem", "plan")


def _record(data):
    return json.loads(max((data / "runs").glob("*.json"), key=lambda p: p.stat().st_mtime_ns).read_text())


@pytest.fixture(scope="module")
def first(tmp_path_factory, prefect_server):
    data = tmp_path_factory.mktemp("run") / "experiment1"
    r = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data)
    assert r.returncode == 0, r.stderr + r.stdout[-3000:]
    return data, r


def test_run_prints_its_verdict(first):
    data, r = first
    outcome = Store(data).load(Store(data).current("outcome"))
    assert "PASS by the judging rule of docs/scenarios.md" in r.stdout
    assert (f"goal satisfied: perceived {outcome['goal_satisfied']}, true {outcome['goal_satisfied_truth']}"
            in r.stdout)
    assert r.stderr.strip() == ""


def test_run_from_a_stage_takes_the_earlier_ones_from_the_store(first):
    data, _ = first
    before = _record(data)["artifacts"]
    r = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data, "--from", "execute",
                   "--set", "execution.n_frames=9")  # a changed parameter: execute runs again
    assert r.returncode == 0, r.stderr + r.stdout[-3000:]
    rec = _record(data)
    states = {s["stage"]: s["state"] for s in rec["stages"]}
    assert all(states[s] == "Stored" for s in LEARNING), states
    assert states["execute"] == "Completed" and states["outcome"] == "Completed", states
    assert all(rec["artifacts"][a] == v for a, v in before.items() if a not in ("execution_log", "final_scene",
               "final_truth", "scene_before", "scene_after", "outcome")), "an earlier stage's version changed"
    assert rec["artifacts"]["execution_log"] != before["execution_log"]
    assert "PASS by the judging rule" in r.stdout


def test_run_from_refuses_what_cannot_run(first, tmp_path):
    data, _ = first
    for args, says in ((("--from", "nowhere"), "--from nowhere: unknown stage"),
                       (("--from", "plan", "--until", "scene"), "comes before --from plan"),
                       (("--from", "execute", "--data", tmp_path / "empty"), "no version of")):
        if "--data" not in args:
            args = (*args, "--data", data)
        r = knoxel_cli("run", SCENARIOS / "experiment1.yaml", *args)
        assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "empty" / "runs").exists()  # refused before anything ran


def test_the_failure_line_says_which_judgement_disagreed():
    assert goal_failure({"goal_satisfied": True, "goal_satisfied_truth": True}) is None
    assert goal_failure({"goal_satisfied": True}) is None  # no simulator: perception alone
    line = goal_failure({"goal_satisfied": True, "goal_satisfied_truth": False, "replans": 2})
    assert "holds as perceived but not by the simulator's truth: a perception error" in line and "2 replans" in line
    line = goal_failure({"goal_satisfied": False, "goal_satisfied_truth": True, "replans": 3})
    assert "does not see it holding" in line and "by the simulator's truth it holds" in line
    line = goal_failure({"goal_satisfied": False, "goal_satisfied_truth": False, "replans": 0})
    assert "does not hold either" in line
