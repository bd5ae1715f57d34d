"""`knoxel run` prints its verdict, reruns from a stage on (`--from`), and fails a run whose goal
does not hold by the simulator's truth even when perception says it holds (issues 22 and 19).

Every run is real: the session's run of experiment1 through the real CLI, Prefect server,
simulator and planners (``scenario_runs``), then reruns of its last stages on a copy of its
stored learning and plan.
"""

from __future__ import annotations

import json
import shutil

import pytest
import yaml

from knoxel.cli import goal_failure
from knoxel.store import Store
from tests.support import SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow

LEARNING = ("simulate", "camera", "keyframes", "knoxels", "projections", "clusters", "concepts",
            "scene", "domain", "problem", "plan")


def _record(data):
    return json.loads(max((data / "runs").glob("*.json"), key=lambda p: p.stat().st_mtime_ns).read_text())


ON_THE_SESSION_RUN = pytest.mark.xdist_group("run-experiment1")


@pytest.fixture(scope="module")
def first(scenario_runs, tmp_path_factory):
    """A copy of the session's run of experiment1 (its reruns change the data dir) and that run's process."""
    shared, r = scenario_runs["experiment1"]
    assert r.returncode == 0, r.stderr + r.stdout[-3000:]
    data = tmp_path_factory.mktemp("run") / "experiment1"
    shutil.copytree(shared, data)
    return data, r


@ON_THE_SESSION_RUN
def test_run_prints_its_verdict(first):
    data, r = first
    outcome = Store(data).load(Store(data).current("outcome"))
    assert "PASS by the judging rule of docs/scenarios.md" in r.stdout
    assert (f"goal satisfied: perceived {outcome['goal_satisfied']}, true {outcome['goal_satisfied_truth']}"
            in r.stdout)
    assert r.stderr.strip() == ""


@ON_THE_SESSION_RUN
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
    from knoxel.tasks import STAGES

    rerun = {*STAGES["execute"].outputs, *STAGES["outcome"].outputs}
    assert all(rec["artifacts"][a] == v for a, v in before.items() if a not in rerun), "an earlier stage's version changed"
    assert rec["artifacts"]["execution_log"] != before["execution_log"]
    assert "PASS by the judging rule" in r.stdout


@ON_THE_SESSION_RUN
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


# An injected perception fault (ExecParams.fault_camera_offset): the learning robot's camera is
# 3.5 cm off along x while it executes. It grasps the object where it sees it and puts it down
# where it sees the place, so by its own eyes the object stands at the place; by the simulator's
# truth it stands 3.5 cm away, beyond the `at` relation's 3 cm. No real scene gives that run for
# sure, so it is injected; with the paper's camera (eq. 2), whose looks are the truth plus noise, the
# offset is all that separates them. (With the measured camera the first pick aimed 3.5 cm off
# missed, the retry pushed the prism, and the fingers' closing took up part of the offset: it stood
# 2 cm from the place, within `at`; the fault then proves nothing about the judging.)
FAULT = ("--set", "execution.fault_camera_offset=[0.035, 0, 0]", "--set", "vision.model=eq2")
PERCEPTION_ERROR = "goal not reached: it holds as perceived but not by the simulator's truth: a perception error"


@pytest.fixture(scope="module")
def fooled(tmp_path_factory, prefect_server):
    root = tmp_path_factory.mktemp("fooled")
    r = knoxel_cli("run", SCENARIOS / "place.yaml", "--data", root / "place", *FAULT)
    return root, r


def test_a_run_perception_passes_and_the_truth_fails_exits_1(fooled):
    root, r = fooled
    store = Store(root / "place")
    outcome = store.load(store.current("outcome"))
    assert outcome["goal_satisfied"] is True and outcome["goal_satisfied_truth"] is False, outcome
    assert r.returncode == 1, r.stderr + r.stdout[-3000:]
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"knoxel: {PERCEPTION_ERROR}"), r.stderr
    assert "FAIL by the judging rule: goal_satisfied_truth" in r.stdout


def test_demo_and_sweeps_fail_it_too(fooled):
    from knoxel.flows.sweep import judge_run
    from knoxel.evaluation.sweep import progress_line
    from knoxel.tasks import RunSpec

    root, _ = fooled
    d = knoxel_cli("demo", SCENARIOS / "place.yaml", "--data", root, *FAULT)  # every stage cached
    assert d.returncode == 1 and PERCEPTION_ERROR in d.stderr, d.stderr
    spec = RunSpec(scenario_path=str(SCENARIOS / "place.yaml"), data_dir=str(root / "place"),
                   overrides={"execution.fault_camera_offset": [0.035, 0, 0], "vision.model": "eq2"},
                   seed=5)  # place.yaml's seed
    row = judge_run(spec, "place", None, "", 1.0, records_before=0)
    assert row["goal_satisfied"] and not row["goal_satisfied_truth"] and not row["passed"] and not row["error"], row
    assert "FAIL (not: goal_satisfied_truth" in progress_line(1, 1, row)
