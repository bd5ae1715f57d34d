"""EVALUATION ONLY: pure helpers of the regression sweep (no Prefect, no simulator).

A sweep runs each scenario for each seed as a full run, each in its own data dir
``DATA/<scenario>/seed-<n>/``, judges every run by the rule of docs/scenarios.md (``knoxel.evaluation.judge``) and
keeps one row per run in the ``sweep`` artifact (``schemas/sweep.py``). This module holds
what that needs besides the running itself: the seed ranges of the command line, the run
dirs, one row per run (judged, or failed with its one-line error), the table, the pass
rate per scenario, and ``--min-pass`` (below it the sweep raises ``BelowMinPass``). What a
sweep's history says is ``knoxel.evaluation.sweep_history``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import pandas as pd

from knoxel.errors import InputError, KnoxelError

RUNNERS = ("sequential", "dask")
# The default minimum pass rate: every run passes (a regression sweep fails on any failing run).
MIN_PASS = 1.0


class BelowMinPass(KnoxelError):
    """The sweep ran through but fewer runs passed than ``--min-pass`` asks (exit 1: the flow run fails)."""

    exit_code = 1

    def __init__(self, message: str, version: str | None = None):
        super().__init__(message)
        self.version = version


def check_min_pass(value: float) -> float:
    """``--min-pass``: a fraction of runs in [0, 1]."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"--min-pass {value!r}: expected a fraction of runs from 0 to 1 (1 = every run passes)") from None
    if not 0.0 <= v <= 1.0:
        raise InputError(f"--min-pass {value!r}: expected a fraction of runs from 0 to 1 (1 = every run passes)")
    return v

COLUMNS = [
    "scenario", "scenario_path", "family", "seed", "data_dir", "passed", "concepts_match", "goal_satisfied",
    "goal_satisfied_truth", "relations_match", "concepts", "formulas", "plan_cost", "plan_length",
    "stage_seconds", "seconds", "error",
]
VERDICT = ("passed", "concepts_match", "goal_satisfied", "goal_satisfied_truth", "relations_match")

_RANGE = re.compile(r"^\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*$")
_INT = re.compile(r"^\s*-?\d+\s*$")


def parse_seeds(text: str) -> list[int]:
    """``A..B`` (inclusive), ``N``, or a comma list of those (``1..3,7``): the seeds, in order, once each."""
    seeds: list[int] = []
    parts = [p for p in str(text).split(",")]
    if not str(text).strip() or any(not p.strip() for p in parts):
        raise InputError(f"--seeds {text!r}: expected A..B (inclusive), N, or a comma list of those")
    for part in parts:
        m = _RANGE.match(part)
        if m:
            a, b = int(m.group(1)), int(m.group(2))
            if b < a:
                raise InputError(f"--seeds {text!r}: range {a}..{b} is empty (A..B needs A <= B)")
            if b - a >= 10_000:
                raise InputError(f"--seeds {text!r}: range {a}..{b} has more than 10000 seeds")
            seeds.extend(range(a, b + 1))
        elif _INT.match(part):
            seeds.append(int(part))
        else:
            raise InputError(f"--seeds {text!r}: {part.strip()!r} is not N or A..B")
    return list(dict.fromkeys(seeds))


def check_runner(runner: str, address: str | None = None) -> None:
    if runner not in RUNNERS:
        raise InputError(f"--runner {runner}: unknown runner; runners: {', '.join(RUNNERS)}")
    if address and runner != "dask":
        raise InputError(f"--address {address}: only with --runner dask")


def run_dir(data_dir: str | Path, scenario: str, seed: int) -> Path:
    """The run's own data dir: ``DATA/<scenario>/seed-<n>`` (inspectable with ``knoxel show --data``)."""
    return Path(data_dir) / scenario / f"seed-{seed}"


def one_line(e: BaseException) -> str:
    """An error as the CLI prints it: one line."""
    from knoxel.errors import KnoxelError

    text = e.line() if isinstance(e, KnoxelError) else f"{type(e).__name__}: {e}"
    lines = [line.strip() for line in str(text).splitlines() if line.strip()]
    return lines[0] if lines else type(e).__name__


def progress_line(k: int, n: int, row: Mapping[str, Any]) -> str:
    """The line a sweep prints as its k-th of n runs ends: which run, its verdict, how long."""
    if row.get("error"):
        verdict = f"ERROR {row['error']}"
    elif row.get("passed"):
        verdict = "PASS"
    else:
        verdict = "FAIL (not: " + ", ".join(k2 for k2 in VERDICT if k2 != "passed" and not row.get(k2)) + ")"
    return f"run {k} of {n}: {row['scenario']} seed {row['seed']}: {verdict}  ({row.get('seconds', 0):.0f} s)"


def stage_seconds(stages: Iterable[Mapping[str, Any]]) -> dict[str, float]:
    """stage -> wall seconds, from a trace's stage results (skipped stages left out)."""
    return {s["stage"]: round(float(s.get("seconds") or 0.0), 3) for s in stages if s.get("state") != "Skipped"}


def row(*, scenario: str, scenario_path: str, seed: int, data_dir: str | Path, family: str | None = None,
        concepts: Sequence[Mapping[str, Any]], outcome: Mapping[str, Any] | None, verdict: Mapping[str, bool],
        stages: Mapping[str, float], seconds: float, error: str = "") -> dict[str, Any]:
    """One sweep row. A run with an error never passes, whatever was judged of its parts."""
    outcome = outcome or {}
    learned = [{k: c.get(k) for k in ("source", "target", "relation", "formula", "words")} for c in concepts]
    rec = {
        "scenario": scenario,
        "scenario_path": str(scenario_path),
        "family": family or "",
        "seed": int(seed),
        "data_dir": str(data_dir),
        **{k: bool(verdict.get(k, False)) for k in VERDICT},
        "concepts": json.dumps(learned, sort_keys=True, default=str),
        "formulas": ",".join(c.get("formula") or "-" for c in concepts),
        "plan_cost": _num(outcome.get("plan_cost")),
        "plan_length": _num(outcome.get("plan_length")),
        "stage_seconds": json.dumps(dict(stages)),
        "seconds": round(max(float(seconds), 0.0), 3),
        "error": error,
    }
    if error:
        rec["passed"] = False
    return rec


def _num(v: Any) -> float | None:
    try:
        return None if v is None else float(v)
    except (TypeError, ValueError):
        return None


def table(rows: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The rows as the ``sweep`` table (schema column order), sorted by scenario then seed."""
    df = pd.DataFrame(list(rows), columns=COLUMNS)
    if len(df):
        df = df.sort_values(["scenario", "seed"], kind="stable").reset_index(drop=True)
    return df.astype({"plan_cost": "float64", "plan_length": "float64", "seconds": "float64"})


def pass_rates(df: pd.DataFrame) -> list[tuple[str, int, int]]:
    """(scenario, passed, runs) per scenario, in order of first appearance."""
    out = []
    for name in dict.fromkeys(df["scenario"]):
        sub = df[df["scenario"] == name]
        out.append((name, int(sub["passed"].sum()), len(sub)))
    return out


def pass_rate_lines(df: pd.DataFrame) -> list[str]:
    """``experiment1: 5/5 passed`` per scenario, plus the failed runs' count when there are any,
    then ``family stacking: 9/10 passed`` per family when the scenarios carry one."""
    lines = []
    for name, passed, runs in pass_rates(df):
        sub = df[df["scenario"] == name]
        errors = int((sub["error"] != "").sum())
        lines.append(f"{name}: {passed}/{runs} passed" + (f" ({errors} failed to run)" if errors else ""))
    if "family" in df.columns and (df["family"] != "").any():
        for fam in dict.fromkeys(df["family"]):
            sub = df[df["family"] == fam]
            lines.append(f"family {fam or '(none)'}: {int(sub['passed'].sum())}/{len(sub)} passed")
    return lines


def same_results(a: pd.DataFrame, b: pd.DataFrame) -> list[str]:
    """Where two sweeps differ in verdict or learned concepts per (scenario, seed); [] when alike."""
    key = ["scenario", "seed"]
    cols = [*VERDICT, "concepts", "formulas", "error"]
    left, right = a.set_index(key)[cols], b.set_index(key)[cols]
    if set(left.index) != set(right.index):
        return [f"runs differ: {sorted(set(left.index) ^ set(right.index))}"]
    diffs = []
    for k in sorted(left.index):
        for c in cols:
            if c == "error":
                if bool(left.loc[k, c]) != bool(right.loc[k, c]):
                    diffs.append(f"{k}: error {left.loc[k, c]!r} vs {right.loc[k, c]!r}")
            elif left.loc[k, c] != right.loc[k, c]:
                diffs.append(f"{k}: {c} {left.loc[k, c]!r} vs {right.loc[k, c]!r}")
    return diffs


def below_min_pass(df: pd.DataFrame, min_pass: float) -> str | None:
    """None when the sweep's pass rate is at least ``min_pass``, else the one line saying it is not."""
    passed, runs = int(df["passed"].sum()), len(df)
    if runs and passed / runs >= min_pass - 1e-12:
        return None
    return (f"sweep: {passed}/{runs} runs passed ({100 * passed / max(runs, 1):.0f} %), "
            f"below --min-pass {min_pass:g} ({100 * min_pass:.0f} %)")


def plan_runs(scenarios: list[str], seeds: list[int], data_dir: str,
              overrides: dict[str, Any] | None = None) -> list[tuple[str, RunSpec]]:
    """(scenario name, spec) of every run, scenario-major; bad input raises InputError/ScenarioError.

    Checked before anything runs or is written: each scenario file, the overrides, that
    there is at least one scenario and one seed, and that no two scenarios share a name
    (their runs would share data dirs).
    """
    from knoxel.config import load_config
    from knoxel.scenario import load_scenario
    from knoxel.tasks import RunSpec

    if not scenarios:
        raise InputError("sweep: no scenario given")
    if not seeds:
        raise InputError("sweep: no seed given")
    load_config(overrides or {})
    names: dict[str, str] = {}
    for path in scenarios:
        name = load_scenario(path).name
        if name in names and names[name] != str(path):
            raise InputError(f"sweep: {path} and {names[name]} are both scenario {name!r}; "
                             f"their runs would share {Path(data_dir) / name}")
        names[name] = str(path)
    root = Path(data_dir).resolve()
    return [
        (name, RunSpec(scenario_path=str(Path(path).resolve()), data_dir=str(run_dir(root, name, seed)),
                       overrides=dict(overrides or {}), seed=int(seed)))
        for name, path in names.items() for seed in dict.fromkeys(int(s) for s in seeds)
    ]
