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
from html import escape
from pathlib import Path
from typing import Any, Mapping

from knoxel.report.html import CSS, _data_uri, _missing, _table
from knoxel.report.trend import SINGULAR
from knoxel.store import Store

SWEEP_CSS = """
.rate { font-variant-numeric: tabular-nums; font-weight: 600; }
.bar { display:inline-block; height:9px; background: var(--ok); vertical-align: middle; margin-right: 6px; }
.bar.low { background: var(--bad); }
ul.changes { margin: 4px 0 10px 18px; padding: 0; }
"""


def _e(v: Any) -> str:
    return escape("" if v is None else str(v))


def _rate(r: Mapping[str, Any]) -> str:
    pct = 100 * (r["pass_rate"] or 0.0)
    low = " low" if r["passed"] < r["runs"] else ""
    return (f'<span class="bar{low}" style="width:{max(pct, 2) * 0.6:.0f}px"></span>'
            f'<span class="rate">{r["passed"]}/{r["runs"]} ({pct:.0f} %)</span>')


def _link(href: str | None, why: str | None) -> str:
    if href:
        return f'<a href="{_e(href)}">report</a>'
    return f'<span class="state-missing">{_e(why or "no report")}</span>'


def render(data: Mapping[str, Any], data_dir: str, links: Mapping[tuple[str, int], tuple[str | None, str | None]],
           trends: Mapping[str, bytes]) -> str:
    """The page; ``links``: (scenario, seed) -> (relative href of the run's report, or None and why)."""
    from knoxel.evaluation.sweep_history import change_lines, failure, rate_text

    ok = data["passed"] == data["runs"]
    verdict = f"{rate_text(data['passed'], data['runs'])} runs passed"
    if "min_pass" in data:
        verdict += f" &middot; {'meets' if data['meets_min_pass'] else 'below'} --min-pass {data['min_pass']:g}"
        ok = data["meets_min_pass"]
    parts = [f"<header><h1>knoxel sweep</h1>"
             f'<div class="sub">data dir <code>{_e(data_dir)}</code> &middot; sweep <code>{_e(data["version"])}</code> '
             f"({_e(data['created'])}) &middot; {len(data['history'])} sweep(s) kept here</div>"
             f'<div class="verdict {"ok" if ok else "bad"}">{verdict}</div></header>']

    parts.append("<h2>Pass rate per scenario</h2>")
    parts.append(_table(["scenario", "family", "pass rate"],
                        [[f"<code>{_e(r['scenario'])}</code>", _e(r["family"] or "-"), _rate(r)] for r in data["scenarios"]]))
    if data["families"]:
        parts.append("<h2>Pass rate per family</h2>")
        parts.append(_table(["family", "pass rate"], [[_e(r["family"] or "(none)"), _rate(r)] for r in data["families"]]))
    parts.append("<h2>Pass rate per seed</h2>")
    parts.append(_table(["seed", "pass rate"], [[_e(r["seed"]), _rate(r)] for r in data["seeds"]], num=[0]))

    parts.append("<h2>Trend across sweeps</h2>")
    figures = []
    for by, png in trends.items():
        what = SINGULAR.get(by, by)
        figures.append(f'<figure><img alt="pass rate per {what}" src="{_data_uri("image/png", png)}">'
                       f"<figcaption>Date of each sweep in this data dir against its pass rate per {what}."
                       f"</figcaption></figure>")
    parts.append('<div class="pair">' + "".join(figures) + "</div>" if len(figures) > 1 else "".join(figures))
    rows = [[f"<code>{_e(p['version'])}</code>", _e(p["created"]), f"{p['passed']}/{p['runs']}",
             _e(", ".join(f"{k}: {100 * v:.0f} %" for k, v in p["scenarios"].items()))] for p in data["history"]]
    parts.append(_table(["sweep", "date (UTC)", "passed", "per scenario"], rows))
    parts.append("<h3>What changed since the sweep before</h3><ul class=\"changes\">"
                 + "".join(f"<li>{_e(line)}</li>" for line in change_lines(data["changes"])) + "</ul>")

    parts.append("<h2>Failed runs</h2>")
    if data["failed"]:
        rows = [[f"<code>{_e(f['scenario'])}</code>", _e(f["seed"]), f"<code>{_e(f['stage'])}</code>", _e(f["reason"]),
                 _e(", ".join(k for k, v in f["verdict"].items() if not v) or "-"),
                 _link(*links.get((f["scenario"], f["seed"]), (None, "no report")))] for f in data["failed"]]
        parts.append(_table(["scenario", "seed", "failed in stage", "reason", "verdict: not", "run report"], rows, num=[1]))
    else:
        parts.append("<div>none: every run passed.</div>")

    parts.append("<h2>Runs</h2>")
    stages = list(data["stage_seconds"])
    rows = []
    for r in data["rows"]:
        why = failure(r)
        state = "PASS" if why is None else ("ERROR" if r["error"] else "FAIL")
        cls = "Completed" if why is None else "Failed"
        secs = json.loads(r["stage_seconds"] or "{}")
        # The link comes before the thirteen stage columns: last, it was scrolled out of a 2200 px page.
        rows.append([f"<code>{_e(r['scenario'])}</code>", _e(r["seed"]), f'<span class="state-{cls}">{state}</span>',
                     _link(*links.get((r["scenario"], int(r["seed"])), (None, "no report"))),
                     _e(r["formulas"] or "-"), "" if r["plan_cost"] is None else f"{r['plan_cost']:g}",
                     f"{r['seconds']:.1f}", *[f"{secs[s]:.1f}" if s in secs else "" for s in stages]])
    parts.append('<div style="overflow-x:auto">' + _table(
        ["scenario", "seed", "verdict", "run report", "formulas", "plan cost", "seconds", *stages], rows,
        num=[1, 5, 6, *range(7, 7 + len(stages))]) + "</div>")

    parts.append("<h2>Time per stage</h2>")
    rows = [[f"<code>{_e(s)}</code>", f"{t['total']:.1f}", f"{t['mean']:.1f}", f"{t['max']:.1f}", _e(t["runs"])]
            for s, t in data["stage_seconds"].items()]
    parts.append(_table(["stage", "total (s)", "mean per run (s)", "max (s)", "runs"], rows, num=[1, 2, 3, 4])
                 if rows else _missing("no stage times recorded"))
    parts.append("<footer>Written by <code>knoxel report</code>. Self-contained: the plots are embedded; the only "
                 "links are to each run's own report beside this page. The same numbers: "
                 "<code>knoxel show sweep --json</code>.</footer>")
    body = "\n".join(parts)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>knoxel sweep: {_e(Path(data_dir).name)}</title><style>{CSS}{SWEEP_CSS}</style></head>"
            f"<body><main>\n{body}\n</main></body></html>\n")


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
