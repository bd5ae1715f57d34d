"""The sweep's numbers from its tables: pass rates, failures with stage and reason, history, changes.

The tables are made with the sweep's own row helper (as the flow makes them); the expected
numbers are written out by hand.
"""

import pytest

from knoxel.evaluation import sweep as helpers
from knoxel.evaluation.sweep_history import SweepVersion, changes, failure, numbers


def _row(scenario, seed, family="", passed=True, error="", **verdict):
    v = {k: passed for k in helpers.VERDICT}
    v.update(verdict)
    return helpers.row(scenario=scenario, scenario_path=f"{scenario}.yaml", seed=seed, family=family,
                       data_dir=f"d/{scenario}/seed-{seed}", concepts=[], outcome={"plan_cost": 3, "plan_length": 2},
                       verdict=v, stages={"simulate": 2.0, "plan": 0.5 * seed}, seconds=4.0, error=error)


def _v(i, rows):
    return SweepVersion(f"2026-12-1{i}T03.00.00.000Z", f"2026-12-1{i}T03:00:00Z", helpers.table(rows))


FIRST = [_row("a", 1, "stack"), _row("a", 2, "stack"), _row("b", 1, "place"), _row("b", 2, "place")]
SECOND = [_row("a", 1, "stack", error="stage plan: symk timed out after 0.0 s"), _row("a", 2, "stack"),
          _row("b", 1, "place", passed=False, concepts_match=False, goal_satisfied=True, goal_satisfied_truth=True,
               relations_match=True),
          _row("b", 2, "place", passed=False, concepts_match=True, goal_satisfied=True, goal_satisfied_truth=False,
               relations_match=True)]


def test_failure_names_the_stage_and_reason():
    t = helpers.table(SECOND).to_dict("records")
    assert failure(t[0]) == ("plan", "symk timed out after 0.0 s")
    assert failure(t[1]) is None
    assert failure(t[2])[0] == "concepts" and "concepts" in failure(t[2])[1]
    assert failure(t[3])[0] == "outcome" and "exact poses" in failure(t[3])[1]
    assert failure({**t[1], "error": "worker: KilledWorker"}) == ("run", "worker: KilledWorker")


def test_numbers_of_the_latest_sweep_and_its_history():
    n = numbers([_v(1, FIRST), _v(2, SECOND)], min_pass=0.5)
    assert (n["runs"], n["passed"], n["pass_rate"]) == (4, 1, 0.25)
    assert [(r["scenario"], r["family"], r["passed"], r["runs"]) for r in n["scenarios"]] == [("a", "stack", 1, 2),
                                                                                          ("b", "place", 0, 2)]
    assert [(r["family"], r["passed"]) for r in n["families"]] == [("stack", 1), ("place", 0)]
    assert [(r["seed"], r["passed"], r["runs"]) for r in n["seeds"]] == [(1, 0, 2), (2, 1, 2)]
    assert [(f["scenario"], f["seed"], f["stage"]) for f in n["failed"]] == [("a", 1, "plan"), ("b", 1, "concepts"),
                                                                             ("b", 2, "outcome")]
    assert n["min_pass"] == 0.5 and n["meets_min_pass"] is False
    assert n["stage_seconds"]["plan"] == {"total": 3.0, "mean": 0.75, "max": 1.0, "runs": 4}
    assert [(p["pass_rate"], p["scenarios"], p["families"]) for p in n["history"]] == [
        (1.0, {"a": 1.0, "b": 1.0}, {"stack": 1.0, "place": 1.0}),
        (0.25, {"a": 0.5, "b": 0.0}, {"stack": 0.5, "place": 0.0})]
    ch = n["changes"]
    assert ch["scenarios_stopped_passing"] == ["a", "b"] and ch["scenarios_started_passing"] == []
    assert ch["runs_stopped_passing"] == [{"scenario": "a", "seed": 1}, {"scenario": "b", "seed": 1},
                                          {"scenario": "b", "seed": 2}]
    assert numbers([_v(1, FIRST)])["changes"] is None


def test_changes_the_other_way_and_with_scenarios_added():
    ch = changes(helpers.table(SECOND), helpers.table(FIRST + [_row("c", 1)]))
    assert ch["scenarios_started_passing"] == ["a", "b"] and ch["scenarios_stopped_passing"] == []
    assert ch["families_started_passing"] == ["stack", "place"]
    assert ch["scenarios_added"] == ["c"] and ch["scenarios_dropped"] == []


def test_a_table_from_before_families_still_reads():
    old = helpers.table(FIRST).drop(columns=["family"])
    n = numbers([SweepVersion("v", "2026-12-10T03:00:00Z", old)])
    assert n["families"] == [] and n["scenarios"][0]["family"] == ""


@pytest.mark.parametrize("passed, runs, min_pass, below", [(4, 4, 1.0, False), (3, 4, 1.0, True), (3, 4, 0.75, False),
                                                           (0, 4, 0.0, False), (2, 4, 0.51, True)])
def test_min_pass(passed, runs, min_pass, below):
    df = helpers.table([_row("a", i, passed=i <= passed) for i in range(1, runs + 1)])
    line = helpers.below_min_pass(df, min_pass)
    assert (line is not None) == below
    if below:
        assert f"{passed}/{runs} runs passed" in line and "--min-pass" in line


@pytest.mark.parametrize("value", [-0.1, 1.5, "x"])
def test_bad_min_pass_is_an_input_error(value):
    from knoxel.errors import InputError

    with pytest.raises(InputError, match="--min-pass"):
        helpers.check_min_pass(value)
