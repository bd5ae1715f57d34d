"""Issue 13 point 1: the cheap path stays cheap, checked by what it imports, never by a clock.

A warm command (every stage Cached) needs Prefect, the scenario, the config, the stages'
declarations and the artifacts' manifests; it needs no simulator, planner, learner, plotting
or table library. Each check runs in a fresh interpreter and reads its ``sys.modules``, so an
import moved back to the top of a module (or a package ``__init__`` that imports its
submodules again) fails here, whatever the machine's speed.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from tests.support import ROOT, SCENARIOS, knoxel_cli

# what the warm path must never import: simulator, planners, the learner's numerics, figures, tables
HEAVY = ("unified_planning", "pybullet", "scipy", "matplotlib", "statsmodels", "sklearn", "ConfigSpace",
         "pandas", "pandera")

REPORT = f"""
import json, sys
print(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))
"""


def _heavy_after(code: str) -> list[str]:
    r = subprocess.run([sys.executable, "-c", code + REPORT], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_the_report_sees_a_heavy_import():
    """The check itself can fail: a module that imports the simulator is seen."""
    assert "pybullet" in _heavy_after("import knoxel.sim.world")
    assert "unified_planning" in _heavy_after("from knoxel.planning import solve")


def test_cli_config_and_every_stage_key_import_nothing_heavy():
    code = f"""
import knoxel.cli
from knoxel.config import describe, load_config
load_config({{"keyframes.speed_threshold": 0.05}}); describe()
from knoxel.tasks import STAGES, RunSpec
spec = RunSpec(scenario_path={str(SCENARIOS / 'experiment1.yaml')!r}, data_dir="unused")
for stage in STAGES.values():
    stage.parameters(spec)
    stage.code_version()
"""
    assert _heavy_after(code) == []


def test_lazy_packages_still_export_their_names():
    code = """
import knoxel.execution, knoxel.learn, knoxel.planning, knoxel.sim
from knoxel.sim import SimParams
from knoxel.execution import ExecParams
from knoxel.learn import LearnParams
from knoxel.planning import PlanningParams
assert {"World", "Body", "build_reproduction"} <= set(knoxel.sim.__all__) <= set(dir(knoxel.sim))
assert {"execute_plan", "ExecParams", "scene_png"} <= set(knoxel.execution.__all__)
assert {"learn", "LearnParams", "search_projections"} <= set(knoxel.learn.__all__)
assert {"solve", "build_task", "PlanningError"} <= set(knoxel.planning.__all__)
try:
    knoxel.sim.no_such_name
except AttributeError:
    pass
else:
    raise SystemExit("an unknown name must be an AttributeError")
"""
    assert _heavy_after(code) == []  # reading the parameter models imports none of the heavy parts
    heavy = _heavy_after("from knoxel.sim import World\nfrom knoxel.planning import solve\n"
                         "from knoxel.learn import learn\nassert callable(learn) and callable(solve)")
    assert {"pybullet", "unified_planning", "scipy"} <= set(heavy)  # a name used is really imported


def _flow_run_ids(client, data) -> list:
    from prefect.client.schemas.filters import FlowFilter, FlowFilterName
    from prefect.client.schemas.sorting import FlowRunSort

    runs = client.read_flow_runs(flow_filter=FlowFilter(name=FlowFilterName(any_=["knoxel-run"])),
                                 sort=FlowRunSort.START_TIME_ASC, limit=200)
    return [fr.id for fr in runs if str((fr.parameters.get("spec") or {}).get("data_dir")) == str(data)]


def _artifacts(client, flow_run_id) -> dict[str, str]:
    from prefect.client.schemas.filters import ArtifactFilter, ArtifactFilterFlowRunId

    arts = client.read_artifacts(artifact_filter=ArtifactFilter(flow_run_id=ArtifactFilterFlowRunId(any_=[flow_run_id])))
    return {a.key: a.data if isinstance(a.data, str) else json.dumps(a.data) for a in arts if a.key}


def _without_stages(markdown: str) -> str:
    """The summary without its stage table (states and seconds differ between a cold and a warm run)."""
    return re.sub(r"## Stages\n.*?\n## ", "## Stages\n## ", markdown, flags=re.S)


@pytest.mark.slow
def test_a_warm_run_imports_nothing_heavy_and_publishes_the_same_artifacts(tmp_path, prefect_server):
    data = tmp_path / "e1"
    scenario = str(SCENARIOS / "experiment1.yaml")
    cold = knoxel_cli("run", scenario, "--data", data)
    assert cold.returncode == 0, cold.stderr + cold.stdout[-2000:]
    code = f"""
import sys
from knoxel.cli import app
try:
    app(["run", {scenario!r}, "--data", {str(data)!r}])
except SystemExit as e:
    assert not e.code, e.code
"""
    r = subprocess.run([sys.executable, "-c", code + REPORT], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "Completed" not in r.stdout and r.stdout.count("Cached") == 13, r.stdout  # really warm
    assert json.loads(r.stdout.strip().splitlines()[-1]) == []

    from prefect.client.orchestration import get_client

    with get_client(sync_client=True) as client:
        first, second = _flow_run_ids(client, data)
        a, b = _artifacts(client, first), _artifacts(client, second)
    assert set(a) == set(b) and "experiment1-summary" in b and "experiment1-concepts-table" in b
    assert "experiment1-files" in b, sorted(b)
    for key in a:
        if key == "experiment1-summary":
            assert "| simulate | Cached |" in b[key] and "| simulate | Completed |" in a[key]
            assert _without_stages(a[key]) == _without_stages(b[key])
            assert "## Plan" in b[key] and "1. `" in b[key] and "goal satisfied" in b[key]
        else:
            assert a[key] == b[key], key


def test_kept_facts_are_used_only_for_the_same_versions(tmp_path):
    """A run takes an earlier record's facts only when they were made from the same versions (and
    the same summary code); anything else is loaded, here from an empty data dir: missing."""
    from knoxel.report.summary import RunSummary
    from knoxel.store import Store

    store = Store(tmp_path / "data")
    refs = {"concepts": "2026-01-01T00.00.00.000Z", "plan": "2026-01-01T00.00.00.000Z"}
    fresh = RunSummary.from_refs(store, refs)
    assert not fresh.concepts and set(fresh.problems) == {"concepts", "plan"}
    assert fresh.facts() is None  # a reading problem is never handed on
    kept = {"key": fresh.facts_key(), "facts": json.dumps({
        "concepts": [{"concept_id": 0, "words": "Put every red object on a blue object.", "relation": "on"}],
        "plan": [], "outcome": {"goal_satisfied": True, "replans": 0}})}
    same = RunSummary.from_refs(store, refs, earlier=[None, kept])
    assert [c["words"] for c in same.concepts] == ["Put every red object on a blue object."]
    assert list(same.outcome) == ["goal_satisfied", "replans"] and not same.problems  # nothing loaded
    other = RunSummary.from_refs(store, {**refs, "plan": "2026-01-02T00.00.00.000Z"}, earlier=[kept])
    assert not other.concepts and "plan" in other.problems  # another plan version: loaded, not kept


def test_checking_a_table_imports_no_dask_and_still_refuses_a_bad_one():
    """pandera would import dask.dataframe (1.4 s) to build any model's schema, dask being installed
    for the sweeps; the schemas answer pandera's question with pandas' types (``schemas/_base.py``)."""
    code = """
import json, sys
import pandas as pd
import pandera.errors
from knoxel import schemas
good = pd.DataFrame(dict(concept_id=[0], formula=["F4"], n_sources=[2], n_capacity=[3], goal_pddl=["(and)"]))
schemas.Goals.validate(good)
refused = []
for bad in (good.assign(formula=["F5"]), good.assign(n_sources=[-1]), good.drop(columns=["goal_pddl"]),
            good.assign(extra=[1])):
    try:
        schemas.Goals.validate(bad)
    except (pandera.errors.SchemaError, pandera.errors.SchemaErrors) as e:
        refused.append(type(e).__name__)
print(json.dumps({"dask": "dask" in sys.modules, "refused": len(refused)}))
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert json.loads(r.stdout.strip().splitlines()[-1]) == {"dask": False, "refused": 4}
