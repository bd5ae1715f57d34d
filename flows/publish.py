"""Prefect artifacts of a run: what a person looking at the Prefect server should see.

``publish_run(trace, run_summary(trace))`` is called inside flow ``run`` after its stages (the
same facts go into the run record, so a warm rerun republishes them without loading a table).
It creates, for the flow run it is called in,

- a markdown artifact ``<scenario>-summary``: scenario, stages, the learned concepts in words
  with their formula, the goal (the problem's PDDL goal per concept, from ``goals``), the
  plan step by step, and the outcome;
- a table artifact ``<scenario>-concepts-table``: one row per learned concept;
- a markdown artifact ``<scenario>-files``: one row per Parquet and PNG file the run used or
  wrote, with a ``file://`` link to ``store.file(ref)``. One artifact, not a link artifact per
  file: each artifact is a request the server records (a run used 23 files; 23 requests were
  ~0.8 s of CPU per run, client and server), and one list is also easier to read in the UI.

Keys are lowercase letters, digits and dashes (Prefect's rule); the same key in a later run
is a new version of that artifact on the server. Publishing never fails the run: an artifact
the API refuses is a warning (logger ``knoxel.publish``); when the API cannot be reached at
all, the rest is skipped after one warning.
"""

from __future__ import annotations

import json
from typing import Any, Callable

from knoxel.service import orchestrator
from knoxel.report.summary import RunSummary, slug
from knoxel.say import warnings_logger

log = warnings_logger("knoxel.publish")

# the artifacts listed in ``<scenario>-files``: those stored as a file a person opens (a table, a picture)
FILE_TYPES = ("pandas.ParquetDataset", "pillow.ImageDataset")


def _unreachable(e: BaseException) -> bool:
    try:
        import httpx
    except ImportError:  # pragma: no cover
        return False
    return isinstance(e, (httpx.TransportError, ConnectionError, TimeoutError))


class _Publisher:
    def __init__(self) -> None:
        self.created: dict[str, Any] = {}
        self.failed: dict[str, str] = {}
        self.gone = False

    def __call__(self, key: str, create: Callable[..., Any], **kwargs: Any) -> None:
        if self.gone:
            self.failed[key] = "skipped: the Prefect API is unreachable"
            return
        try:
            self.created[key] = create(key=key, **kwargs)
        except Exception as e:  # noqa: BLE001 - an artifact must never fail the run
            self.failed[key] = f"{type(e).__name__}: {e}"
            if _unreachable(e):
                self.gone = True
                if orchestrator.lost():  # the command says so once, at its end
                    return
                log.warning("knoxel: the Prefect API is unreachable; no run artifacts published (%s)", self.failed[key])
            else:
                log.warning("knoxel: Prefect refused artifact %r: %s", key, self.failed[key])


def _fmt_props(v: Any) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k} = {x if isinstance(x, str) else json.dumps(x)}" for k, x in v.items())
    return str(v)


def _md_cell(v: Any) -> str:
    return str(v).replace("|", "\\|").replace("\n", " ")


def summary_markdown(s: RunSummary) -> str:
    """The run in markdown: scenario, stages, concepts, goals, plan, outcome."""
    out = [f"# knoxel run: {s.scenario}", "",
           f"scenario file `{s.scenario_path}`, data dir `{s.data_dir}`", "",
           f"**{s.verdict}**", "", "## Stages", "", "| stage | state | seconds | note |", "| --- | --- | ---: | --- |"]
    for st in s.stages:
        secs = "" if st.seconds is None else f"{float(st.seconds):.1f}"
        out.append(f"| {st.stage} | {st.state} | {secs} | {_md_cell(st.message)} |")
    out += ["", "## Learned concepts", ""]
    if s.concepts:
        for c in s.concepts:
            out.append(f"- concept {c['concept_id']}: **{c['words']}** — relation `{c['relation']}`, "
                       f"formula {c['formula'] or '-'} (source: {_fmt_props(c['source'])}; "
                       f"target: {_fmt_props(c['target'])})")
    else:
        out.append(f"_{s.why_missing('concepts') or 'no concepts were learned'}_")
    out += ["", "## Goal (PDDL)", ""]
    goals = [c for c in s.concepts if c.get("goal_pddl")]
    if goals:
        for c in goals:
            out += [f"concept {c['concept_id']} ({c['formula']}):", "", "```lisp", c["goal_pddl"], "```", ""]
    else:
        out += [f"_{s.why_missing('goals') or 'no goals'}_", ""]
    out += ["## Plan", ""]
    if s.plan:
        out.append(f"{len(s.plan)} steps, cost {sum(p['cost'] for p in s.plan):g}, planner {s.plan[0]['planner']}")
        out.append("")
        out += [f"{p['step'] + 1}. `{p['action']} {' '.join(p['arguments'])}` (cost {p['cost']:g})" for p in s.plan]
    else:
        out.append(f"_{s.why_missing('plan') or 'the plan is empty'}_")
    out += ["", "## Outcome", ""]
    if s.outcome:
        out += ["| | |", "| --- | --- |"]
        out += [f"| {k} | {_md_cell(json.dumps(v) if isinstance(v, (list, dict)) else v)} |" for k, v in s.outcome.items()]
    else:
        out.append(f"_{s.why_missing('outcome') or 'no outcome'}_")
    return "\n".join(out) + "\n"


def concept_table(s: RunSummary) -> list[dict[str, Any]]:
    return [{"concept_id": c["concept_id"], "words": c["words"], "relation": c["relation"],
             "source": json.dumps(c["source"]), "target": json.dumps(c["target"]),
             "formula": c["formula"] or "", "goal_pddl": " ".join((c["goal_pddl"] or "").split())}
            for c in s.concepts]


def files_markdown(s: RunSummary) -> str:
    """The Parquet and PNG files of the run as a markdown table: artifact, version (a ``file://``
    link to the file), what it is. Empty when there are none."""
    rows = []
    for art, ref in sorted(s.refs.items()):
        entry = s.store.catalog[art]
        if entry.kedro["type"] not in FILE_TYPES:
            continue
        path = s.file(art)
        if path.is_file():
            uri = path.as_uri().replace("(", "%28").replace(")", "%29")  # a markdown link ends at ")"
            rows.append(f"| {art} | [{ref}]({uri}) | {_md_cell(entry.description)} |")
    if not rows:
        return ""
    return "\n".join(["| artifact | version | what it is |", "| --- | --- | --- |", *rows]) + "\n"


def run_summary(trace) -> RunSummary | None:
    """The facts of ``trace``'s run (``RunSummary``), taken from the newest earlier run record that
    read the same versions when there is one: a warm rerun loads no table to publish. None, after
    one warning, when they cannot be gathered. Never raises."""
    try:
        spec = trace.spec
        store = spec.store
        try:
            name = spec.scenario.name
        except Exception:  # noqa: BLE001 - a scenario that no longer loads still gets its artifacts
            name = None
        earlier = (r.get("summary") for r in reversed(store.runs()))
        return RunSummary.from_refs(store, trace.refs, trace.results, scenario=name, scenario_path=spec.scenario_path,
                                    earlier=earlier)
    except Exception as e:  # noqa: BLE001 - publishing must never fail the run
        log.warning("knoxel: could not publish the run's Prefect artifacts: %s: %s", type(e).__name__, e)
        return None


def publish_run(trace, summary: RunSummary | None = None) -> dict[str, Any]:
    """Create the Prefect artifacts of ``trace``'s run (of ``summary``, its facts, when given);
    returns {"created": {key: id}, "failed": {key: reason}}. Never raises (a failure is logged
    as a warning)."""
    from prefect.artifacts import create_markdown_artifact, create_table_artifact

    pub = _Publisher()
    s = summary if summary is not None else run_summary(trace)
    if s is None:
        pub.failed["*"] = "the run's facts could not be gathered"
        return {"created": pub.created, "failed": pub.failed}
    try:
        base = slug(s.scenario)
        pub(f"{base}-summary", create_markdown_artifact, markdown=summary_markdown(s),
            description=f"knoxel run of {s.scenario}: concepts, goal, plan, outcome")
        if s.concepts:
            pub(f"{base}-concepts-table", create_table_artifact, table=concept_table(s),
                description=f"concepts learned in the knoxel run of {s.scenario}")
        files = files_markdown(s)
        if files:
            pub(f"{base}-files", create_markdown_artifact, markdown=files,
                description=f"the Parquet and PNG files the knoxel run of {s.scenario} used or wrote")
    except Exception as e:  # noqa: BLE001 - publishing must never fail the run
        pub.failed["*"] = f"{type(e).__name__}: {e}"
        log.warning("knoxel: could not publish the run's Prefect artifacts: %s: %s", type(e).__name__, e)
    return {"created": pub.created, "failed": pub.failed}


# ------------------------------------------------------------------------------------ sweeps
def sweep_markdown(data: dict[str, Any], data_dir: str) -> str:
    """A sweep in markdown (the numbers of ``knoxel.evaluation.sweep_history.numbers``): pass rates per
    scenario, family and seed, the failed runs with stage and reason, and what changed."""
    from knoxel.evaluation.sweep_history import change_lines, rate_text

    verdict = ""
    if "min_pass" in data:
        verdict = (f" — **{'meets' if data['meets_min_pass'] else 'BELOW'} --min-pass {data['min_pass']:g}**")
    out = [f"# knoxel sweep: {rate_text(data['passed'], data['runs'])} runs passed{verdict}", "",
           f"data dir `{data_dir}`, sweep version `{data['version']}` ({data['created']})", "",
           "## Pass rate per scenario", "", "| scenario | family | passed | runs | pass rate |",
           "| --- | --- | ---: | ---: | ---: |"]
    out += [f"| {r['scenario']} | {r['family'] or '-'} | {r['passed']} | {r['runs']} | {100 * r['pass_rate']:.0f} % |"
            for r in data["scenarios"]]
    if data["families"]:
        out += ["", "## Pass rate per family", "", "| family | passed | runs | pass rate |", "| --- | ---: | ---: | ---: |"]
        out += [f"| {r['family'] or '(none)'} | {r['passed']} | {r['runs']} | {100 * r['pass_rate']:.0f} % |"
                for r in data["families"]]
    out += ["", "## Pass rate per seed", "", "| seed | passed | runs |", "| ---: | ---: | ---: |"]
    out += [f"| {r['seed']} | {r['passed']} | {r['runs']} |" for r in data["seeds"]]
    out += ["", "## Failed runs", ""]
    out += ([f"- {f['scenario']} seed {f['seed']}: stage **{f['stage']}**: {_md_cell(f['reason'])} (`{f['data_dir']}`)"
             for f in data["failed"]] or ["none"])
    out += ["", "## Since the sweep before", ""] + [f"- {line}" for line in change_lines(data["changes"])]
    return "\n".join(out) + "\n"


def sweep_rows(data: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per run for Prefect's table artifact: verdict, where and why it failed."""
    from knoxel.evaluation.sweep_history import failure

    rows = []
    for r in data["rows"]:
        why = failure(r)
        rows.append({"scenario": r["scenario"], "family": r.get("family") or "", "seed": r["seed"],
                     "verdict": "PASS" if why is None else ("ERROR" if r["error"] else "FAIL"),
                     "stage": why[0] if why else "", "reason": why[1] if why else "",
                     "formulas": r["formulas"], "plan_cost": r["plan_cost"], "seconds": r["seconds"],
                     "data_dir": r["data_dir"]})
    return rows


def publish_sweep(store) -> dict[str, Any]:
    """Prefect artifacts of the latest sweep in ``store``, for the flow run it is called in:
    markdown ``sweep-<data dir>-summary`` and table ``sweep-<data dir>-runs``. Never raises."""
    from prefect.artifacts import create_markdown_artifact, create_table_artifact

    from knoxel.report import views

    pub = _Publisher()
    try:
        view = views.sweep(store, store.latest("sweep"))
        data = view.json  # with the min_pass of the sweep's manifest
        base = f"sweep-{slug(store.root.name)}"
        pub(f"{base}-summary", create_markdown_artifact, markdown=sweep_markdown(data, str(store.root)),
            description=f"knoxel sweep into {store.root}: pass rates, failed runs, changes")
        pub(f"{base}-runs", create_table_artifact, table=sweep_rows(data),
            description=f"knoxel sweep into {store.root}: one row per run")
    except Exception as e:  # noqa: BLE001 - publishing must never fail the sweep
        pub.failed["*"] = f"{type(e).__name__}: {e}"
        log.warning("knoxel: could not publish the sweep's Prefect artifacts: %s: %s", type(e).__name__, e)
    return {"created": pub.created, "failed": pub.failed}
