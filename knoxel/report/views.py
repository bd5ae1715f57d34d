"""How artifacts read to a person (tables) and to a program (JSON records).

The forms of `knoxel show concepts --json` and `knoxel show outcome --json` are a contract
(docs/scenarios.md, "What a run shows").
"""

from __future__ import annotations

# pandas is imported where a table is read, not here: `knoxel run` prints its verdict through this
# module from the run record's facts, and a warm run imports no table library.

import json
from dataclasses import dataclass, field
from typing import Any

from rich.console import Console
from rich.table import Table

from knoxel.store import ArtifactRef, Store


@dataclass
class View:
    title: str
    records: Any
    columns: list[str] = field(default_factory=list)
    note: str = ""
    json: Any = None  # what --json prints when it is more than the records (the sweep's numbers)

    def print(self, console: Console, limit: int = 40) -> None:
        # the title is its own line: a table title wraps to the table's width and would cut paths in two
        console.print(self.title, soft_wrap=True, markup=False, highlight=False)
        if isinstance(self.records, dict):
            t = Table(show_header=False)
            for k, v in self.records.items():
                t.add_row(str(k), json.dumps(v, default=str) if isinstance(v, (dict, list)) else str(v))
            console.print(t)
        else:
            t = Table()
            cols = self.columns or (list(self.records[0]) if self.records else [])
            for c in cols:
                t.add_column(c)
            for rec in self.records[:limit]:
                t.add_row(*[_cell(rec.get(c)) for c in cols])
            console.print(t)
            if len(self.records) > limit:
                console.print(f"… {len(self.records) - limit} more rows (--limit N, or --json for all)")
        if self.note:
            console.print(self.note)


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (dict, list)):
        return json.dumps(v, default=str)
    return "" if v is None else str(v)


def _records(df) -> list[dict[str, Any]]:
    return json.loads(df.to_json(orient="records", date_format="iso"))


def generic(store: Store, ref: ArtifactRef) -> View:
    entry = store.catalog[ref.name]
    data = store.peek(ref)
    title = f"{ref}  ({entry.description})"
    import pandas as pd

    if isinstance(data, pd.DataFrame):
        return View(title, _records(data), list(data.columns), note=f"{len(data)} rows")
    if isinstance(data, dict):
        return View(title, data)
    if isinstance(data, str):
        return View(title, {"text": data})
    return View(title, {"file": str(store.file(ref))})


def formulas_for(store: Store, concepts: ArtifactRef) -> dict[int, str]:
    """Formula (F3/F4) per concept id, from the newest goals made from this concepts version."""
    if "goals" not in store.catalog.entries:
        return {}
    for v in reversed(store.versions("goals")):
        g = ArtifactRef(name="goals", version=v)
        if store.manifest(g).get("inputs", {}).get("concepts") == concepts.version:
            df = store.peek(g)
            return {int(r.concept_id): r.formula for r in df.itertuples()}
    return {}


def concepts(store: Store, ref: ArtifactRef) -> View:
    df = store.peek(ref)
    formulas = formulas_for(store, ref)
    recs = [
        {
            "concept_id": int(r.concept_id),
            "source": json.loads(r.source),
            "target": json.loads(r.target),
            "relation": r.relation,
            "formula": formulas.get(int(r.concept_id)),
            "words": r.words,
        }
        for r in df.itertuples()
    ]
    return View(f"{ref}  learned concepts", recs, ["concept_id", "words", "relation", "source", "target", "formula"])


def outcome(store: Store, ref: ArtifactRef) -> View:
    return View(f"{ref}  outcome of the reproduction", store.peek(ref))


def summary(store: Store, trace, expect=None) -> View:
    """The per-scenario summary `knoxel demo` prints: concepts, formula, plan, goal, verdict.

    With ``expect`` (the scenario's evaluation block) the run is also judged by the rule of docs/scenarios.md.
    """
    learned = concepts(store, trace.refs["concepts"]).records if "concepts" in trace.refs else []
    result = store.peek(trace.refs["outcome"]) if "outcome" in trace.refs else {}
    return summary_view(learned, result, expect)


def recorded_facts(store: Store, refs: dict[str, Any]) -> dict[str, Any] | None:
    """The facts (learned concepts, plan, outcome) the data dir's latest run record kept, when
    that run used or made exactly ``refs``' versions: what a warm run shows without reading a table."""
    last = store.last_run()
    mine = last if last and last.get("artifacts") == {k: v.version for k, v in refs.items()} else {}
    return mine.get("summary")


def summary_of_facts(facts: dict[str, Any], expect=None) -> View:
    """The same summary from a run record's facts (``RunSummary.facts()``): no table is read."""
    data = json.loads(facts["facts"])
    return summary_view(data["concepts"], data["outcome"] or {}, expect)


def summary_view(learned: list[dict[str, Any]], result: dict[str, Any], expect=None) -> View:
    """The summary of learned concepts (words, relation, source, target, formula) and an outcome."""
    recs = [{"concept": c["words"], "relation": c["relation"], "formula": c["formula"] or "-"} for c in learned]
    lines = []
    if result:
        lines.append(f"plan: {result.get('plan_length')} steps, cost {result.get('plan_cost'):g} ({result.get('planner')}"
                     f"{', proven optimal' if result.get('optimal') else ', not proven optimal' if result.get('optimal') is False else ''}), "
                     f"{result.get('replans')} replans;  goal satisfied: perceived {result.get('goal_satisfied')}, "
                     f"true {result.get('goal_satisfied_truth')};  relations {result.get('relations')}")
    if expect is not None:
        from knoxel.evaluation.judge import judge

        verdict = judge(learned, result, expect)
        failed = [k for k, v in verdict.items() if k != "passed" and not v]
        lines.append("PASS by the judging rule of docs/scenarios.md" if verdict["passed"]
                     else f"FAIL by the judging rule: {', '.join(failed)}")
    return View("summary", recs, ["concept", "relation", "formula"], note="\n".join(lines))


def sweep_versions(store: Store, upto: str | None = None):
    """Every sweep in the data dir, oldest first (up to and including version ``upto``)."""
    from knoxel.evaluation.sweep_history import SweepVersion

    out = []
    for v in store.versions("sweep"):
        ref = ArtifactRef(name="sweep", version=v)
        out.append(SweepVersion(v, store.manifest(ref).get("created", ""), store.peek(ref)))
        if v == upto:
            break
    return out


def sweep(store: Store, ref: ArtifactRef) -> View:
    """The sweep's numbers (``knoxel.evaluation.sweep_history.numbers``) and its rows: what the sweep report shows."""
    from knoxel.evaluation.sweep_history import change_lines, numbers

    versions = sweep_versions(store, ref.version)
    data = numbers(versions, store.manifest(ref).get("min_pass"))
    data["rows"] = _records(versions[-1].table)
    lines = [f"{r['scenario']}: {r['passed']}/{r['runs']} passed" for r in data["scenarios"]]
    lines += [f"family {r['family'] or '(none)'}: {r['passed']}/{r['runs']} passed" for r in data["families"]]
    lines += [f"{len(versions)} sweep(s) in {store.root}; since the one before: " + "; ".join(change_lines(data["changes"]))]
    cols = ["scenario", "family", "seed", "passed", "formulas", "plan_cost", "seconds", "error"]
    return View(f"{ref}  a regression sweep", data["rows"], cols, note="\n".join(lines), json=data)
