"""Issue 21 point 2: a sweep on a local Dask cluster gives what the same sweep gives sequentially.

The session's two sweeps (``tests/service/conftest.py``): experiment 1 and ``place`` times three
seeds, through the real `knoxel sweep` CLI, once with ``--runner sequential`` and once with
``--runner dask`` (a local cluster of two worker processes, so runs, planners included, really
run at once). Every row is compared column by column, read from the two ``sweep`` Parquet files
with pandas (not with the product's own ``same_results``): learned concepts and formulas, plan
cost and length, and each verdict. A run that failed in either sweep is a failure here too,
whatever the other did.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pandas as pd
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("sweep")]  # on the session's sweeps

KEY = ["scenario", "seed"]
COMPARED = ["concepts", "formulas", "plan_cost", "plan_length", "passed", "concepts_match", "goal_satisfied",
            "goal_satisfied_truth", "relations_match", "error"]


def _table(data: Path) -> pd.DataFrame | None:
    """The newest sweep version's table, straight from its Parquet file."""
    versions = sorted(p for p in (data / "sweep.parquet").glob("*") if (p / "manifest.json").is_file())
    if not versions:
        return None
    return pd.read_parquet(versions[-1] / "sweep.parquet").sort_values(KEY).reset_index(drop=True)


@pytest.fixture(scope="module")
def sweeps(sequential_sweep, dask_sweep):
    return {"sequential": (sequential_sweep.proc, _table(sequential_sweep.data)),
            "dask": (dask_sweep.proc, _table(dask_sweep.data))}


@pytest.mark.parametrize("runner", ["sequential", "dask"])
def test_every_run_of_each_sweep_ran(sweeps, runner):
    proc, df = sweeps[runner]
    assert df is not None, f"{runner} sweep wrote no table: exit {proc.returncode}: {proc.stderr[-2000:]}"
    assert sorted(zip(df.scenario, df.seed)) == sorted((s, n) for s in ("experiment1", "place") for n in (1, 2, 3))
    failed = df[df.error != ""][[*KEY, "error"]].to_dict("records")
    assert failed == [], f"{runner} runs that failed: {failed}"


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True  # no plan in either (a run that did not plan has no cost)
    return a == b


def test_dask_rows_equal_sequential_rows(sweeps):
    (_, seq), (_, par) = sweeps["sequential"], sweeps["dask"]
    assert seq is not None and par is not None
    assert list(zip(seq.scenario, seq.seed)) == list(zip(par.scenario, par.seed))
    differ = []
    for s_row, p_row in zip(seq.to_dict("records"), par.to_dict("records")):
        for col in COMPARED:
            a, b = s_row[col], p_row[col]
            if col == "concepts":
                a, b = json.loads(a), json.loads(b)
            if not _same(a, b):
                differ.append(f"{s_row['scenario']} seed {s_row['seed']} {col}: sequential {a!r}, dask {b!r}")
    assert differ == [], "\n".join(differ)


def _pass_lines(stdout: str) -> list[str]:
    return [line.strip() for line in stdout.splitlines() if re.match(r"^\s*\w+: \d+/\d+ passed", line)]


def test_both_sweeps_say_the_same_and_exit_alike(sweeps):
    (s_proc, _), (p_proc, _) = sweeps["sequential"], sweeps["dask"]
    assert s_proc.returncode == p_proc.returncode, (s_proc.stderr[-1500:], p_proc.stderr[-1500:])
    assert len(_pass_lines(s_proc.stdout)) == 2, s_proc.stdout[-2000:]
    assert _pass_lines(s_proc.stdout) == _pass_lines(p_proc.stdout)
