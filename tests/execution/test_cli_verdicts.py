"""`knoxel run` says when a step or the goal failed: exit 1, one line, artifacts kept (points 3, 6).

Both faults are real, through the physics: the demonstrator's first step dropped in every
attempt (``sim.demo_fault_attempts``), and the learning robot's first put-down dropped with no
replans left (``execution.fault_step``, ``execution.max_replans=0``).
"""

from __future__ import annotations

import json
import shutil

import pytest

from knoxel.store import Store
from tests.support import SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow


def _one_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


def test_a_demonstration_that_never_succeeds_stops_the_run(tmp_path, prefect_server):
    data = tmp_path / "data"
    r = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data, "--set", "sim.demo_fault_attempts=2",
                   "--set", "sim.demo_attempts=2")
    assert r.returncode == 1
    line = _one_line(r.stderr)
    assert "stage simulate: demonstration 0 step 0:" in line and "dropped" in line and "2 attempts" in line
    record = json.loads(sorted((data / "runs").glob("*.json"))[-1].read_text())  # the run record stays readable
    assert [s["state"] for s in record["stages"]][:1] == ["Failed"]


FAULT = ("--set", "execution.fault_step=0", "--set", "execution.max_replans=0")


@pytest.mark.xdist_group("run-experiment1")
def test_a_goal_not_reached_exits_1_and_keeps_every_artifact(tmp_path, scenario_runs):
    data = tmp_path / "experiment1"  # where `knoxel demo --data tmp_path` puts this scenario's run
    # from a copy of the session's run: the stages up to the plan are cached, the fault is new
    shutil.copytree(scenario_runs["experiment1"][0], data)
    r = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data, *FAULT)
    assert r.returncode == 1, r.stderr + r.stdout[-2000:]
    assert "goal not reached" in _one_line(r.stderr)
    store = Store(data)
    outcome = store.load(store.current("outcome"))
    assert outcome["goal_satisfied"] is False
    log = store.load(store.current("execution_log"))
    assert not log["observed"].all() and "fault injected" in " ".join(log["note"])

    # `knoxel demo` (here every stage cached) prints the scenario's summary, then fails the same way.
    # The scenario sits under a long folder name so that its path is longer than a terminal line:
    # the heading must still carry it whole (a CI checkout's path once wrapped it in two).
    deep = tmp_path / ("a-folder-name-long-enough-to-pass-the-width-of-any-terminal-" * 2)
    deep.mkdir()
    scenario = deep / "experiment1.yaml"
    scenario.write_text((SCENARIOS / "experiment1.yaml").read_text())
    d = knoxel_cli("demo", scenario, "--data", tmp_path, *FAULT)
    assert d.returncode == 1, d.stderr + d.stdout[-2000:]
    assert "goal not reached" in _one_line(d.stderr) and str(scenario) in d.stdout
