"""One self-contained HTML page about a run (``templates/run.html``): inline CSS, images as data URIs, no external resources."""

from __future__ import annotations

from typing import Any

from knoxel.report import templates
from knoxel.report.pictures import Movie
from knoxel.report.summary import FIGURES, RunSummary
from knoxel.report.templates import data_uri


def _figure(summary: RunSummary, name: str, caption: str) -> dict[str, Any]:
    data = summary.file_bytes(name)
    if data is None:
        return dict(name=name, uri=None, missing=summary.why_missing(name) or f"{name}: missing")
    return dict(name=name, uri=data_uri("image/png", data), caption=caption, ref=str(summary.refs[name]))


def _movie(m: Movie) -> dict[str, Any]:
    return dict(title=m.title, uri=None if m.gif is None else data_uri("image/gif", m.gif), missing=m.missing)


CAPTIONS = {
    "speed_plot": "Object speeds, threshold, OMUs and key frames per demonstration.",
    "concept_plot": "Knoxels under the chosen projection, clusters and prototype regions.",
    "scene_before": "Before execution.",
    "scene_after": "After execution.",
}


def render(summary: RunSummary, movies: list[Movie]) -> str:
    """The page of one run (template ``templates/run.html``)."""
    s = summary
    perceived, truth = s.goal_holds
    return templates.render(
        "run.html", s=s,
        verdict_class="ok" if perceived and truth else ("bad" if s.outcome else ""),
        why={n: s.why_missing(n) for n in ("concepts", "goals", "plan", "execution_log", "outcome")},
        plan_cost=format(sum(p["cost"] for p in s.plan), "g") if s.plan else "",
        figures={n: _figure(s, n, c) for n, c in CAPTIONS.items()},
        demo_movies=[_movie(m) for m in movies if m.title != "reproduction"],
        reproduction_movies=[_movie(m) for m in movies if m.title == "reproduction"],
        artifacts=[dict(name=n, version=r.version, stage=s.store.catalog[n].stage) for n, r in sorted(s.refs.items())],
        other_missing=[s.why_missing(n) for n in sorted(set(s.problems) - set(FIGURES))],
    )
