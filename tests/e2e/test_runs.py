"""End to end through the real CLI, Prefect server, simulator and planners; judged by the rule of docs/scenarios.md."""

import json

import pandas as pd
import pytest

from knoxel.judge import judge
from knoxel.scenario import load_scenario
from knoxel.store import Store
from tests.conftest import SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow

SCENARIO_NAMES = ["experiment1", "experiment2", "tower4", "distractor", "place"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory, prefect_server):
    root = tmp_path_factory.mktemp("e2e")
    out = {}
    for name in SCENARIO_NAMES:
        data = root / name
        r = knoxel_cli("run", SCENARIOS / f"{name}.yaml", "--data", data)
        out[name] = (data, r)
    return out


@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_run_passes_by_the_judging_rule(runs, name):
    data, r = runs[name]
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


def test_experiment2_fills_both_pallets_from_both_desks(runs):
    data, r = runs["experiment2"]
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
    # by the simulator's truth, with the test's own geometry (not knoxel.relations): four
    # objects of the right shape inside each pallet
    from tests.guarantees.test_outcome import inside as own_inside

    rows = {row.object_id: row for row in truth.itertuples()}
    for pallet, shape in (("bright_pallet_a", "cube"), ("dark_pallet_b", "cylinder")):
        inside = [row.shape for row in rows.values() if row.shape != "pallet" and own_inside(row, rows[pallet])]
        assert inside == [shape] * 4, (pallet, inside)


@pytest.mark.parametrize("name", ["experiment1", "experiment2"])
def test_true_final_relations_match_the_tests_own_geometry(runs, name):
    """The outcome's count of true relations of the learned kinds, recomputed from the true
    poses and the objects' extents by the test's own geometry."""
    from tests.guarantees.test_outcome import relations

    data, r = runs[name]
    assert r.returncode == 0, r.stderr
    store = Store(data)
    truth = store.load(store.current("final_truth"))
    outcome = json.loads(knoxel_cli("show", "outcome", "--data", data, "--json").stdout)
    kinds = set(store.load(store.current("concepts"))["relation"])
    own = set().union(*(relations(truth, kind) for kind in kinds))
    assert outcome["relations_truth"] == len(own), (sorted(own), outcome)
    expected = load_scenario(SCENARIOS / f"{name}.yaml").reproduction.expect.relations
    assert len(own) == expected


def test_rerun_is_cached_end_to_end(runs):
    data, _ = runs["experiment1"]
    again = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data)
    assert again.returncode == 0, again.stderr
    rows = [l for l in again.stdout.splitlines() if "│" in l and ("Completed" in l or "Cached" in l)]
    assert rows and all("Cached" in l for l in rows), again.stdout


def test_show_tables_read_well(runs):
    data, _ = runs["experiment1"]
    shown = knoxel_cli("show", "concepts", "--data", data)
    assert "Put every yellow object on a green object." in shown.stdout
    knoxels = json.loads(knoxel_cli("show", "knoxels", "--data", data, "--json").stdout)
    df = pd.DataFrame(knoxels)
    assert {"src_color", "tgt_color", "dx", "gap_z", "ix"} <= set(df.columns)


def test_planner_failure_names_the_concept_and_keeps_earlier_artifacts(runs):
    data, _ = runs["experiment1"]
    before = {name: knoxel_cli("versions", name, "--data", data).stdout for name in ("concepts", "problem")}
    r = knoxel_cli("run", SCENARIOS / "experiment1.yaml", "--data", data, "--set", "planning.timeout=0.001",
                   "--set", "planning.diagnosis_timeout=0.001")
    assert r.returncode != 0
    line = r.stderr.strip()
    assert "\n" not in line and "stage plan" in line and "concept" in line, line
    for name, listing in before.items():  # nothing before the plan was lost or rewritten
        assert knoxel_cli("versions", name, "--data", data).stdout == listing
    assert knoxel_cli("show", "concepts", "--data", data, "--json").returncode == 0
