"""EVALUATION ONLY: what a sweep and its history say, as plain numbers (no Prefect, no files).

A sweep into a data dir is one version of the ``sweep`` table; every earlier sweep into the
same dir stays as an earlier version. From one table this module makes the pass rates per
scenario, per family (when the scenarios carry one) and per seed, the failed runs with the
stage and reason they failed, and the time per stage; from all versions, the pass-rate
history and what changed between the last two. ``numbers(versions)`` gives all of it as one
JSON-ready dict: the sweep report (``knoxel.report.sweep``), ``knoxel show sweep --json`` and
the sweep flow's Prefect artifacts all print these same numbers.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import pandas as pd

from knoxel.evaluation.sweep import below_min_pass

NO_FAMILY = ""
_STAGE_ERROR = re.compile(r"^stage (?P<stage>[a-z_]+): (?P<reason>.*)$")

# Which stage a verdict's part judges: the learner (concepts) or the reproduction (outcome).
VERDICT_STAGE = {
    "concepts_match": ("concepts", "the learned concepts do not match the expected ones one to one"),
    "goal_satisfied": ("outcome", "the goal does not hold as the learning robot perceives the final scene"),
    "goal_satisfied_truth": ("outcome", "the goal does not hold by the simulator's exact poses"),
    "relations_match": ("outcome", "the relations in the final scene differ from expect.relations"),
}


@dataclass(frozen=True)
class SweepVersion:
    """One sweep: its version string, when it was written (ISO 8601, UTC) and its table."""

    version: str
    created: str
    table: pd.DataFrame


def families(df: pd.DataFrame) -> pd.Series:
    """The family of each row ('' when the scenario has none, or the table predates families)."""
    if "family" not in df.columns:
        return pd.Series([NO_FAMILY] * len(df), index=df.index, dtype=str)
    return df["family"].fillna(NO_FAMILY).astype(str)


def failure(rec: Mapping[str, Any]) -> tuple[str, str] | None:
    """(stage, reason) of a run that did not pass, None for a run that passed.

    A run that failed to run has its one-line error, which the sweep starts with
    ``stage <name>:`` whenever a stage failed; a run that ran through but was judged a
    failure failed in the first stage whose part of the verdict is false.
    """
    if bool(rec.get("passed")) and not rec.get("error"):
        return None
    error = str(rec.get("error") or "")
    if error:
        m = _STAGE_ERROR.match(error)
        return (m.group("stage"), m.group("reason")) if m else ("run", error)
    for part, (stage, reason) in VERDICT_STAGE.items():
        if not bool(rec.get(part)):
            return stage, reason
    return "judge", "the run did not pass the judging rule"


def _rate(passed: int, runs: int) -> float | None:
    return round(passed / runs, 4) if runs else None


def _rates(df: pd.DataFrame, key: pd.Series, name: str) -> list[dict[str, Any]]:
    out = []
    for value in dict.fromkeys(key):
        sub = df[key == value]
        passed, runs = int(sub["passed"].sum()), len(sub)
        out.append({name: value, "passed": passed, "runs": runs, "pass_rate": _rate(passed, runs)})
    return out


def stage_seconds(df: pd.DataFrame) -> dict[str, dict[str, float]]:
    """stage -> total, mean and max wall seconds over the sweep's runs (stages in run order)."""
    per_stage: dict[str, list[float]] = {}
    for text in df["stage_seconds"]:
        for stage, secs in json.loads(text or "{}").items():
            per_stage.setdefault(stage, []).append(float(secs))
    return {s: {"total": round(sum(v), 3), "mean": round(sum(v) / len(v), 3), "max": round(max(v), 3),
                "runs": len(v)} for s, v in per_stage.items()}


def summary(df: pd.DataFrame) -> dict[str, Any]:
    """The numbers of one sweep table."""
    fam = families(df)
    passed, runs = int(df["passed"].sum()), len(df)
    failed = []
    for rec in df.assign(family=fam).to_dict("records"):
        why = failure(rec)
        if why is None:
            continue
        failed.append({
            "scenario": rec["scenario"], "family": rec["family"], "seed": int(rec["seed"]),
            "stage": why[0], "reason": why[1], "error": rec["error"], "data_dir": rec["data_dir"],
            "verdict": {k: bool(rec[k]) for k in ("concepts_match", "goal_satisfied", "goal_satisfied_truth",
                                                 "relations_match")},
        })
    return {
        "runs": runs, "passed": passed, "pass_rate": _rate(passed, runs),
        "scenarios": [dict(r, family=_family_of(df, fam, r["scenario"])) for r in _rates(df, df["scenario"], "scenario")],
        "families": _rates(df, fam, "family") if (fam != NO_FAMILY).any() else [],
        "seeds": sorted(_rates(df, df["seed"].astype(int), "seed"), key=lambda r: r["seed"]),
        "failed": failed,
        "stage_seconds": stage_seconds(df),
    }


def _family_of(df: pd.DataFrame, fam: pd.Series, scenario: str) -> str:
    values = list(dict.fromkeys(fam[df["scenario"] == scenario]))
    return values[0] if values else NO_FAMILY


def _passing(df: pd.DataFrame, key: pd.Series) -> dict[Any, bool]:
    """key value -> every run of it passed."""
    return {k: bool(df.loc[key == k, "passed"].all()) for k in dict.fromkeys(key)}


def changes(before: pd.DataFrame, after: pd.DataFrame) -> dict[str, list]:
    """What started or stopped passing from one sweep to the next.

    A scenario (or family) passes when every one of its runs passes; a run is one
    (scenario, seed). Only what both sweeps ran is compared; what only one ran is listed
    as added or dropped.
    """
    out: dict[str, list] = {}
    for what, kb, ka in (("scenarios", before["scenario"], after["scenario"]),
                         ("families", families(before), families(after))):
        pb, pa = _passing(before, kb), _passing(after, ka)
        common = [k for k in pa if k in pb and k != NO_FAMILY]
        out[f"{what}_started_passing"] = [k for k in common if pa[k] and not pb[k]]
        out[f"{what}_stopped_passing"] = [k for k in common if pb[k] and not pa[k]]
    runs_b = {(r.scenario, int(r.seed)): bool(r.passed) for r in before.itertuples()}
    runs_a = {(r.scenario, int(r.seed)): bool(r.passed) for r in after.itertuples()}
    common_runs = [k for k in runs_a if k in runs_b]
    out["runs_started_passing"] = [{"scenario": s, "seed": n} for s, n in common_runs if runs_a[(s, n)] and not runs_b[(s, n)]]
    out["runs_stopped_passing"] = [{"scenario": s, "seed": n} for s, n in common_runs if runs_b[(s, n)] and not runs_a[(s, n)]]
    out["scenarios_added"] = [s for s in dict.fromkeys(after["scenario"]) if s not in set(before["scenario"])]
    out["scenarios_dropped"] = [s for s in dict.fromkeys(before["scenario"]) if s not in set(after["scenario"])]
    return out


def history(versions: Sequence[SweepVersion]) -> list[dict[str, Any]]:
    """One point per sweep, oldest first: date, overall pass rate, and per scenario and family."""
    points = []
    for v in versions:
        s = summary(v.table)
        points.append({
            "version": v.version, "created": v.created, "runs": s["runs"], "passed": s["passed"],
            "pass_rate": s["pass_rate"],
            "scenarios": {r["scenario"]: r["pass_rate"] for r in s["scenarios"]},
            "families": {r["family"]: r["pass_rate"] for r in s["families"]},
        })
    return points


def numbers(versions: Sequence[SweepVersion], min_pass: float | None = None) -> dict[str, Any]:
    """Everything about the latest sweep and its history, JSON-ready (``versions`` oldest first)."""
    if not versions:
        raise ValueError("no sweep version")
    last = versions[-1]
    out: dict[str, Any] = {"version": last.version, "created": last.created, **summary(last.table)}
    if min_pass is not None:
        out["min_pass"] = min_pass
        out["meets_min_pass"] = below_min_pass(last.table, min_pass) is None
    out["history"] = history(versions)
    out["changes"] = ({"from": versions[-2].version, "to": last.version, **changes(versions[-2].table, last.table)}
                      if len(versions) > 1 else None)
    return out


def change_lines(ch: Mapping[str, Any] | None) -> list[str]:
    """What changed between the last two sweeps, in words (one line each)."""
    if not ch:
        return ["first sweep in this data dir: nothing to compare with"]
    lines = []
    for key, words in (("scenarios_stopped_passing", "stopped passing"), ("scenarios_started_passing", "started passing"),
                       ("families_stopped_passing", "family stopped passing"),
                       ("families_started_passing", "family started passing")):
        if ch.get(key):
            lines.append(f"{words}: {', '.join(map(str, ch[key]))}")
    for key, words in (("runs_stopped_passing", "runs stopped passing"), ("runs_started_passing", "runs started passing")):
        if ch.get(key):
            runs = ", ".join(f"{r['scenario']} seed {r['seed']}" for r in ch[key])
            lines.append(f"{words}: {runs}")
    if ch.get("scenarios_added"):
        lines.append(f"new in this sweep: {', '.join(ch['scenarios_added'])}")
    if ch.get("scenarios_dropped"):
        lines.append(f"not in this sweep: {', '.join(ch['scenarios_dropped'])}")
    return lines or [f"no scenario or run changed between {ch['from']} and {ch['to']}"]


def rate_text(passed: int, runs: int) -> str:
    return f"{passed}/{runs} ({100 * passed / runs:.0f} %)" if runs else "0/0"

