"""Issue 22 point 6: `knoxel show` costs about what a bare pandas read of the file costs, so it
imports neither Prefect nor the simulator, nor Kedro's datasets or pandera (SQLAlchemy, Dask). It
does read the stages' declarations (``knoxel.tasks``): which stage writes an artifact is theirs.
Checked by the ``sys.modules`` of a fresh interpreter running the command, never by a clock
(benchmarks/bench_show.py measures the time beside the bare read)."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

from knoxel.store import Store
from tests.support import ROOT

NEVER = ("prefect", "pybullet", "knoxel.sim", "unified_planning", "kedro", "kedro_datasets",
         "pandera", "sqlalchemy", "dask", "matplotlib")

RUN = """
import json, sys
from knoxel.cli import app
sys.argv = ["knoxel", *{args!r}]
try:
    app()
except SystemExit as e:
    code = e.code
print("\\nMODULES " + json.dumps([code, sorted(m for m in sys.modules if any(m == n or m.startswith(n + ".") for n in {never!r}))]))
"""


def _run(*args: str) -> tuple[str, int, list[str]]:
    r = subprocess.run([sys.executable, "-c", RUN.format(args=list(args), never=NEVER)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    head, _, tail = r.stdout.rpartition("\nMODULES ")
    assert tail, r.stdout[-2000:] + r.stderr[-2000:]
    code, modules = json.loads(tail)
    return head, code or 0, modules


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("show")
    plan = pd.DataFrame({"step": [0, 1], "action": ["pick", "place-on"],
                         "arguments": [["yellow_prism_r", "desk2"], ["yellow_prism_r", "green_prism_r", "desk2"]],
                         "cost": [1.0, 1.0], "planner": ["symk", "symk"], "planning_time": [0.5, 0.5],
                         "optimal": [True, True]})
    Store(root).commit("plan", {"plan": plan}, {"params": {}})
    return root


def test_the_check_sees_an_import():
    out, code, modules = _run("run", "--help")
    assert code == 0 and "--from" in out
    assert "prefect" not in modules  # help alone is cheap too ...
    r = subprocess.run([sys.executable, "-c", RUN.format(args=["--version"], never=NEVER) .replace(
        "from knoxel.cli import app", "import knoxel.flows.run\nfrom knoxel.cli import app")],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert '"prefect"' in r.stdout  # ... and the report lists a module that was imported


def test_show_imports_no_engine_no_simulator_no_kedro(data):
    out, code, modules = _run("show", "plan", "--data", str(data))
    assert code == 0, out
    assert "place-on" in out and "green_prism_r" in out
    assert modules == []
    out, code, modules = _run("show", "plan", "--data", str(data), "--json")
    assert code == 0 and modules == []
    shown = json.loads(out)
    on_disk = pd.read_parquet(next(p for p in data.rglob("plan.parquet") if p.is_file()))
    assert [r["action"] for r in shown] == list(on_disk["action"])
    assert [r["arguments"] for r in shown] == [list(a) for a in on_disk["arguments"]]
