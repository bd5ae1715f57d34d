"""`knoxel demo` of several scenarios: run side by side, reported in the order given, each judged alone.

The second scenario is experiment 1 with no green object to reproduce on, so its learned
"yellow on green" cannot be planned: its run fails at a stage while the first one passes.
"""

from __future__ import annotations

import json
import re

import pytest

from knoxel.store import Store
from tests.conftest import SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow


def _without_green(text: str) -> str:
    text = text.replace("name: experiment1", "name: no-green")
    lines = [ln for ln in text.splitlines() if "green_prism_r" not in ln]
    assert len(lines) == len(text.splitlines()) - 1
    return "\n".join(lines) + "\n"


def _summaries(stdout: str) -> list[str]:
    """Each scenario's heading (without its wall time) and summary (without the stage table, whose
    states say Completed in one run and Cached in the next)."""
    out, keep = [], False
    for line in stdout.splitlines():
        if "  (data: " in line:
            out.append(re.sub(r", \d+ s\)$", ")", line))
        keep = keep or line == "summary"
        if keep:
            out.append(line)
        keep = keep and not line.startswith(("PASS", "FAIL"))
    return out


def test_demo_runs_scenarios_side_by_side_and_reports_each_in_turn(tmp_path, prefect_server):
    good = tmp_path / "experiment1.yaml"
    good.write_text((SCENARIOS / "experiment1.yaml").read_text())
    bad = tmp_path / "no-green.yaml"
    bad.write_text(_without_green(good.read_text()))
    data = tmp_path / "data"

    side = knoxel_cli("demo", good, bad, "--data", data, "--jobs", "2")
    assert side.returncode == 1, side.stderr + side.stdout[-2000:]
    errors = [ln for ln in side.stderr.splitlines() if ln.startswith("knoxel:")]
    assert len(errors) == 1 and str(bad) in errors[0] and "Traceback" not in side.stderr, side.stderr
    assert f"{good}  (data: {data / 'experiment1'}" in side.stdout
    assert "PASS by the judging rule of SCENARIOS.md" in side.stdout
    assert str(bad) not in side.stdout  # a failed run prints its line only

    # Each scenario ran into its own data dir, both to the end they came to.
    ok, failed = Store(data / "experiment1"), Store(data / "no-green")
    assert ok.load(ok.current("outcome"))["goal_satisfied"] is True
    record = json.loads(sorted((data / "no-green" / "runs").glob("*.json"))[-1].read_text())
    states = {s["stage"]: s["state"] for s in record["stages"]}
    assert states["concepts"] in ("Completed", "Cached") and "Failed" in states.values(), states
    assert "outcome" not in record["artifacts"]

    # One at a time in this process (every stage now cached) prints the same, fails the same.
    one = knoxel_cli("demo", good, bad, "--data", data, "--jobs", "1")
    assert one.returncode == 1
    assert _summaries(one.stdout) == _summaries(side.stdout) and len(_summaries(one.stdout)) > 6
    assert [ln for ln in one.stderr.splitlines() if ln.startswith("knoxel:")] == errors


def test_demo_of_broken_files_exits_2_and_writes_nothing(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: broken\nseed: 1\n")
    also = tmp_path / "also.yaml"
    also.write_text((SCENARIOS / "experiment1.yaml").read_text().replace("seed: 1", "seed: one"))
    data = tmp_path / "data"
    r = knoxel_cli("demo", broken, also, "--data", data)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and str(broken) in lines[0] and str(also) in lines[1] and "seed" in lines[1], lines
    assert not data.exists()
