"""The sweep's pure helpers: seed ranges, rows, the table against its schema, pass rates."""

import json

import pytest

from knoxel.errors import InputError
from knoxel.store import Catalog, Store
from knoxel.evaluation import sweep as helpers


@pytest.mark.parametrize("text, seeds", [("1..3", [1, 2, 3]), ("4", [4]), ("1..2,7,2", [1, 2, 7]), (" 0 .. 1 ", [0, 1])])
def test_seed_ranges(text, seeds):
    assert helpers.parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "3..1", "a..b", "1..", "1,,2", "1-3", "1.5"])
def test_bad_seed_ranges_are_input_errors(text):
    with pytest.raises(InputError, match="--seeds"):
        helpers.parse_seeds(text)


def test_runner_checks():
    helpers.check_runner("dask", "tcp://127.0.0.1:8786")
    with pytest.raises(InputError, match="unknown runner"):
        helpers.check_runner("spark")
    with pytest.raises(InputError, match="--address"):
        helpers.check_runner("sequential", "tcp://127.0.0.1:8786")


def _row(seed, passed=True, error=""):
    concepts = [{"source": {"color": "yellow"}, "target": {"color": "green"}, "relation": "on", "formula": "F3",
                 "words": "Put every yellow object on a green object.", "concept_id": 0}]
    verdict = {k: passed for k in helpers.VERDICT}
    return helpers.row(scenario="experiment1", scenario_path="scenarios/experiment1.yaml", seed=seed,
                       data_dir=f"d/experiment1/seed-{seed}", concepts=concepts if not error else [],
                       outcome={"plan_cost": 26, "plan_length": 8} if not error else None, verdict=verdict,
                       stages={"simulate": 1.5}, seconds=3.0, error=error)


def test_rows_make_a_valid_sweep_table(tmp_path):
    rows = [_row(2), _row(1, passed=False), _row(3, passed=True, error="stage plan: symk timed out")]
    df = helpers.table(rows)
    assert list(df.seed) == [1, 2, 3] and list(df.columns) == helpers.COLUMNS
    assert not df.loc[2, "passed"], "a run with an error never passes"
    assert df.loc[2, "plan_cost"] != df.loc[2, "plan_cost"]  # null: no plan
    assert json.loads(df.loc[0, "concepts"])[0]["relation"] == "on" and df.loc[0, "formulas"] == "F3"
    ref = Store(tmp_path).commit("sweep", {"sweep": df}, {"runs": 3})["sweep"]
    assert Store(tmp_path).load(ref).equals(df)
    assert helpers.pass_rate_lines(df) == ["experiment1: 1/3 passed (1 failed to run)"]
    assert helpers.same_results(df, df) == []
    other = df.copy()
    other.loc[0, "passed"] = True
    assert helpers.same_results(df, other)


def test_the_catalog_has_the_sweep_stage():
    assert Catalog().written_by("sweep") == ["sweep"]


def test_run_dirs_are_per_scenario_and_seed(tmp_path):
    assert helpers.run_dir(tmp_path, "experiment1", 3) == tmp_path / "experiment1" / "seed-3"
