"""End to end through the real CLI, Prefect server, simulator and planners; judged by the rule of docs/scenarios.md.

Each scenario is run once per session (``scenario_runs``, shared with the report tests); the
tests of one scenario's run form one xdist group, so that they run where it was made.
"""

import json
import shutil

import pandas as pd
import pytest

from knoxel.evaluation.judge import judge
from knoxel.scenario import load_scenario
from knoxel.store import Store
from tests.support import SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow

SCENARIO_NAMES = ["experiment1", "experiment2", "tower4", "distractor", "place"]


def on_run(*names: str) -> list:
    """Parameters by scenario name, each in the xdist group of that scenario's run."""
    return [pytest.param(n, marks=pytest.mark.xdist_group(f"run-{n}")) for n in names]


def _copy(runs, name: str, tmp_path):
    """A copy of a scenario's shared data dir, for a test that runs more in it."""
    data, r = runs[name]
    assert r.returncode == 0, r.stderr
    shutil.copytree(data, tmp_path / name)
    return tmp_path / name


@pytest.mark.parametrize("name", on_run(*SCENARIO_NAMES))
def test_run_passes_by_the_judging_rule(scenario_runs, name):
    data, r = scenario_runs[name]
    assert r.returncode == 0, r.stderr + r.stdout[-2000:]
    concepts = json.loads(knoxel_cli("show", "concepts", "--data", data, "--json").stdout)
    outcome = json.loads(knoxel_cli("show", "outcome", "--data", data, "--json").stdout)
    for c in concepts:
        assert {"source", "target", "relation", "formula"} <= set(c) and c["formula"] in ("F3", "F4")
    for key in ("goal_satisfied", "goal_satisfied_truth", "relations", "plan_length", "plan_cost", "planner"):
        assert key in outcome
    plan = json.loads(knoxel_cli("show", "plan", "--data", data, "--json").stdout)
    # which planner made the plan and whether it is proven optimal: the plan's own record
    assert outcome["planner"] == plan[0]["planner"] and outcome["optimal"] is plan[0]["optimal"]
    verdict = judge(concepts, outcome, load_scenario(SCENARIOS / f"{name}.yaml").reproduction.expect)
    assert verdict["passed"], (verdict, concepts, outcome)


@pytest.mark.xdist_group("run-experiment2")
def test_experiment2_fills_both_pallets_from_both_desks(scenario_runs):
    data, r = scenario_runs["experiment2"]
    assert r.returncode == 0, r.stderr
    store = Store(data)
    concepts = json.loads(knoxel_cli("show", "concepts", "--data", data, "--json").stdout)
    assert [c["formula"] for c in concepts] == ["F4", "F4"]
    plan = store.load(store.current("plan"))
    places = plan[plan.action == "place-in"]
    assert len(places) == 8
    truth = store.load(store.current("final_truth"))
    log = store.load(store.current("execution_log"))
    assert log["observed"].all()
    picked_from = {args[1] for a, args in zip(plan.action, plan.arguments) if a.startswith("pick")}
    assert {"desk1", "desk2"} <= picked_from, plan
    # by the simulator's truth, with the test's own geometry (not knoxel.space.relations): four
    # objects of the right shape inside each pallet
    from tests.guarantees.test_outcome import inside as own_inside

    rows = {row.object_id: row for row in truth.itertuples()}
    for pallet, shape in (("bright_pallet_a", "cube"), ("dark_pallet_b", "cylinder")):
        inside = [row.shape for row in rows.values() if row.shape != "pallet" and own_inside(row, rows[pallet])]
        assert inside == [shape] * 4, (pallet, inside)


@pytest.mark.parametrize("name", on_run("experiment1", "experiment2"))
def test_true_final_relations_match_the_tests_own_geometry(scenario_runs, name):
    """The outcome's count of true relations of the learned kinds, recomputed from the true
    poses and the objects' extents by the test's own geometry."""
    from tests.guarantees.test_outcome import relations

    data, r = scenario_runs[name]
    assert r.returncode == 0, r.stderr
    store = Store(data)
    truth = store.load(store.current("final_truth"))
    outcome = json.loads(knoxel_cli("show", "outcome", "--data", data, "--json").stdout)
    kinds = set(store.load(store.current("concepts"))["relation"])
    own = set().union(*(relations(truth, kind) for kind in kinds))
    assert outcome["relations_truth"] == len(own), (sorted(own), outcome)
    expected = load_scenario(SCENARIOS / f"{name}.yaml").reproduction.expect.relations
    assert len(own) == expected


@pytest.mark.xdist_group("run-experiment1")
def test_rerun_is_cached_end_to_end(scenario_runs, tmp_path):
    data = _copy(scenario_runs, "experiment1", tmp_path)  # a copy: served from the cache as well
    again = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data)
    assert again.returncode == 0, again.stderr
    rows = [l for l in again.stdout.splitlines() if "│" in l and ("Completed" in l or "Cached" in l)]
    assert rows and all("Cached" in l for l in rows), again.stdout


@pytest.mark.xdist_group("run-experiment1")
def test_show_tables_read_well(scenario_runs):
    data, _ = scenario_runs["experiment1"]
    shown = knoxel_cli("show", "concepts", "--data", data)
    assert "Put every yellow object on a green object." in shown.stdout
    knoxels = json.loads(knoxel_cli("show", "knoxels", "--data", data, "--json").stdout)
    df = pd.DataFrame(knoxels)
    assert {"src_color", "tgt_color", "dx", "gap_z", "ix"} <= set(df.columns)


@pytest.mark.xdist_group("run-experiment1")
def test_planner_failure_names_the_concept_and_keeps_earlier_artifacts(scenario_runs, tmp_path):
    data = _copy(scenario_runs, "experiment1", tmp_path)
    before = {name: knoxel_cli("versions", name, "--data", data).stdout for name in ("concepts", "problem")}
    r = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data, "--set", "planning.timeout=0.001",
                   "--set", "planning.diagnosis_timeout=0.001")
    assert r.returncode != 0
    line = r.stderr.strip()
    assert "\n" not in line and "stage plan" in line and "concept" in line, line
    for name, listing in before.items():  # nothing before the plan was lost or rewritten
        assert knoxel_cli("versions", name, "--data", data).stdout == listing
    assert knoxel_cli("show", "concepts", "--data", data, "--json").returncode == 0
