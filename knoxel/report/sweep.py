"""The sweep report: one self-contained HTML page about the latest sweep in a data dir.

Pass rate per scenario, per family (when the scenarios carry one) and per seed; each run's
verdict, and for each failed run the stage and reason it failed; time per stage; the
pass-rate trend across every sweep kept in the data dir and what changed between the last
two; and a link to each run's own report (``<run dir>/report.html``, written alongside by
``write_sweep_report``). The numbers are ``knoxel.evaluation.sweep_history.numbers``, the same that
``knoxel show sweep --json`` prints.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping

from knoxel.report import templates
from knoxel.report.templates import data_uri
from knoxel.report.trend import SINGULAR
from knoxel.store import Store

def render(data: Mapping[str, Any], data_dir: str, links: Mapping[tuple[str, int], tuple[str | None, str | None]],
           trends: Mapping[str, bytes]) -> str:
    """The page (template ``templates/sweep.html``); ``links``: (scenario, seed) -> (relative href of
    the run's report, or None and why)."""
    from knoxel.evaluation.sweep_history import change_lines, rate_text

    ok, min_pass = data["passed"] == data["runs"], ""
    if "min_pass" in data:
        min_pass = f"{'meets' if data['meets_min_pass'] else 'below'} --min-pass {data['min_pass']:g}"
        ok = data["meets_min_pass"]
    stages = list(data["stage_seconds"])
    failed = [dict(f, not_held=", ".join(k for k, v in f["verdict"].items() if not v),
                   link=links.get((f["scenario"], f["seed"]), (None, "no report"))) for f in data["failed"]]
    return templates.render(
        "sweep.html", data=data, data_dir=data_dir, data_dir_name=Path(data_dir).name, ok=ok, min_pass=min_pass,
        verdict=f"{rate_text(data['passed'], data['runs'])} runs passed", stages=stages, failed=failed,
        trends=[dict(what=SINGULAR.get(by, by), uri=data_uri("image/png", png)) for by, png in trends.items()],
        changes=change_lines(data["changes"]), runs=[_run_row(r, links, stages) for r in data["rows"]])


def _run_row(r: Mapping[str, Any], links, stages: list[str]) -> dict[str, Any]:
    from knoxel.evaluation.sweep_history import failure

    why = failure(r)
    secs = json.loads(r["stage_seconds"] or "{}")
    return dict(scenario=r["scenario"], seed=r["seed"], formulas=r["formulas"], plan_cost=r["plan_cost"],
                seconds=r["seconds"], state="PASS" if why is None else ("ERROR" if r["error"] else "FAIL"),
                css="Completed" if why is None else "Failed",
                link=links.get((r["scenario"], int(r["seed"])), (None, "no report")),
                stage_seconds=[secs.get(s) for s in stages])


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_sweep_report(store: Store, out: str | Path | None = None, movies: bool = True) -> Path:
    """Write each run's own report into its run dir, then the sweep's page (default
    ``<data dir>/report.html``) linking to them; returns the page's path.

    A run whose report cannot be written (it recorded no run, say) is linked as missing with
    the reason; the sweep page is written all the same.
    """
    from knoxel.report import views
    from knoxel.report import write_report
    from knoxel.report.trend import trend_figure
    from knoxel.evaluation.sweep import one_line

    ref = store.resolve("sweep")
    data = views.sweep(store, ref).json
    path = Path(out) if out is not None else store.root / "report.html"
    links: dict[tuple[str, int], tuple[str | None, str | None]] = {}
    for r in data["rows"]:
        run_dir = Path(r["data_dir"])
        try:
            run_page = write_report(Store(run_dir), run_dir / "report.html", movies=movies)
            links[(r["scenario"], int(r["seed"]))] = (os.path.relpath(run_page, path.resolve().parent), None)
        except Exception as e:  # noqa: BLE001 - one run's missing report must not hide the sweep's
            links[(r["scenario"], int(r["seed"]))] = (None, f"no run report: {one_line(e)}")
    trends = {"scenarios": trend_figure(data["history"], "scenarios")}
    if data["families"]:
        trends["families"] = trend_figure(data["history"], "families")
    _write(path, render(data, str(store.root), links, trends))
    return path.resolve()
