"""Run reports: one self-contained HTML page about the latest run in a data dir.

``build_report(store)`` gathers the latest run (``store.runs()[-1]``, every artifact at the
version that run used): scenario, stage table, learned concepts (words, relation, source,
target, formula), the PDDL goal per concept, the plan, the execution, the outcome, the
figures of every stage (speed/OMU plot, knoxel cluster plot, scene before and after) and
animated GIFs of the demonstrations and of the reproduction (``knoxel.figures.animation``).
Images are embedded as base64 data URIs and the CSS is inline: the page loads nothing. The
markup is Jinja2 templates (``knoxel/report/templates/``, ``knoxel.report.templates``).
Whatever the run did not make is shown as missing, with the reason.

``knoxel report --data DIR [--out FILE]`` writes it (``knoxel/cli/commands/report.py``).
"""

from __future__ import annotations

from pathlib import Path

from knoxel.report.summary import RunSummary, slug
from knoxel.store import Store

__all__ = ["build_report", "write_report", "RunSummary", "slug"]


def build_report(store: Store, movies: bool = True) -> str:
    """The HTML page of the latest run in ``store`` (InputError when no run is recorded).

    ``movies=False`` leaves the GIFs out (they are rendered here, a few seconds each).
    """
    from knoxel.report.html import render
    from knoxel.report.pictures import movies as make_movies

    summary = RunSummary.latest(store)
    return render(summary, make_movies(summary) if movies else [])


def write_report(store: Store, out: str | Path | None = None, movies: bool = True) -> Path:
    """Write ``build_report(store)`` to ``out`` (default ``<data dir>/report.html``) atomically."""
    import os

    path = Path(out) if out is not None else store.root / "report.html"
    html = build_report(store, movies=movies)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(html, encoding="utf-8")
    os.replace(tmp, path)
    return path.resolve()
