"""One self-contained HTML page about a run: inline CSS, images as data URIs, no external resources."""

from __future__ import annotations

import base64
import json
import re
from html import escape
from typing import Any, Iterable

from knoxel.report.pictures import Movie
from knoxel.report.summary import FIGURES, RunSummary

CSS = """
:root { --ink:#1d2330; --muted:#667085; --line:#d9dee7; --bg:#f6f7f9; --ok:#137a3a; --bad:#b42318;
        --warn:#9a6700; --card:#fff; }
* { box-sizing: border-box; }
body { margin:0; background:var(--bg); color:var(--ink);
       font:15px/1.45 -apple-system, "Segoe UI", "DejaVu Sans", Helvetica, Arial, sans-serif; }
main { max-width: 1120px; margin: 0 auto; padding: 24px 28px 48px; }
header { border-bottom: 3px solid var(--ink); margin-bottom: 18px; padding-bottom: 10px; }
h1 { margin: 0 0 4px; font-size: 26px; }
h2 { font-size: 19px; margin: 28px 0 10px; border-bottom: 1px solid var(--line); padding-bottom: 4px; }
h3 { font-size: 15px; margin: 14px 0 6px; }
.sub { color: var(--muted); font-size: 13px; }
.verdict { display:inline-block; margin-top:8px; padding:6px 12px; border-radius:6px; font-weight:600;
           color:#fff; background:var(--muted); }
.verdict.ok { background: var(--ok); } .verdict.bad { background: var(--bad); }
table { border-collapse: collapse; width: 100%; background: var(--card); margin: 6px 0 10px;
        font-size: 13.5px; }
th, td { border: 1px solid var(--line); padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #eef1f5; font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
code, pre { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 12.5px; }
pre { background: #1d2330; color: #e8ecf3; padding: 8px 10px; border-radius: 6px; overflow-x: auto;
      margin: 4px 0 10px; white-space: pre-wrap; }
.state-Completed { color: var(--ok); font-weight: 600; } .state-Cached, .state-Stored { color: #1d5fa8; font-weight: 600; }
.state-Failed { color: var(--bad); font-weight: 600; } .state-Skipped, .state-missing { color: var(--warn); }
.missing { border: 1px dashed var(--warn); color: var(--warn); background: #fffbeb; padding: 8px 12px;
           border-radius: 6px; margin: 6px 0 12px; font-size: 13.5px; }
.words { font-weight: 600; }
figure { margin: 8px 0 16px; background: var(--card); border: 1px solid var(--line); border-radius: 6px;
         padding: 8px; }
figure img { max-width: 100%; height: auto; display: block; margin: 0 auto; image-rendering: auto; }
figure img.movie { width: 100%; max-width: 720px; }
table.kv th { width: 220px; font-weight: normal; background: #f3f5f8; }
figcaption { color: var(--muted); font-size: 12.5px; margin-top: 6px; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(330px, 1fr)); gap: 12px; }
.grid figure { margin: 0; }
.pair { display: grid; grid-template-columns: 1fr 1fr; gap: 12px; }
.yes { color: var(--ok); font-weight: 600; } .no { color: var(--bad); font-weight: 600; }
footer { margin-top: 32px; color: var(--muted); font-size: 12px; }
"""


def _e(v: Any) -> str:
    return escape("" if v is None else str(v))


_SCHEME_LIKE = re.compile(r"(?i)(htt)(p)")


def _data_uri(mime: str, data: bytes) -> str:
    """A base64 data URI. Base64 text can spell "http" by chance; a newline is put into any
    such run so that the page holds no URL-like text at all (the URL parser removes every
    newline from a URL before decoding, so the image is the same)."""
    b64 = base64.b64encode(data).decode("ascii")
    return f"data:{mime};base64,{_SCHEME_LIKE.sub(lambda m: m.group(1) + chr(10) + m.group(2), b64)}"


def _table(headers: Iterable[str], rows: Iterable[Iterable[str]], num: Iterable[int] = ()) -> str:
    """Cells are already HTML."""
    num = set(num)
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f'<td class="num">{c}</td>' if i in num else f"<td>{c}</td>"
                                    for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _missing(text: str) -> str:
    return f'<div class="missing">{_e(text)}</div>'


def _props(v: Any) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{_e(k)} = <code>{_e(json.dumps(x) if not isinstance(x, str) else x)}</code>"
                         for k, x in v.items())
    return _e(v)


def _bool(v: Any) -> str:
    if v is True:
        return '<span class="yes">yes</span>'
    if v is False:
        return '<span class="no">no</span>'
    return _e(v)


def _figure(summary: RunSummary, name: str, caption: str) -> str:
    data = summary.file_bytes(name)
    if data is None:
        return _missing(summary.why_missing(name) or f"{name}: missing")
    ref = summary.refs[name]
    return (f'<figure><img alt="{_e(name)}" src="{_data_uri("image/png", data)}">'
            f"<figcaption>{_e(caption)} <code>{_e(ref)}</code></figcaption></figure>")


def _movie(m: Movie) -> str:
    if m.gif is None:
        return f"<figure><h3>{_e(m.title)}</h3>{_missing(m.title + ': ' + (m.missing or 'missing'))}</figure>"
    return (f'<figure><img class="movie" alt="{_e(m.title)}" src="{_data_uri("image/gif", m.gif)}">'
            f"<figcaption>{_e(m.title)} (replayed poses, animated)</figcaption></figure>")


def render(summary: RunSummary, movies: list[Movie]) -> str:
    s = summary
    perceived, truth = s.goal_holds
    cls = "ok" if perceived and truth else ("bad" if s.outcome else "")
    parts: list[str] = []
    parts.append(
        f"<header><h1>knoxel run: {_e(s.scenario)}</h1>"
        f'<div class="sub">scenario file <code>{_e(s.scenario_path or "?")}</code> &middot; data dir '
        f"<code>{_e(s.data_dir)}</code></div>"
        f'<div class="verdict {cls}">{_e(s.verdict)}</div></header>')

    # stages
    rows = []
    for st in s.stages:
        secs = "" if st.seconds is None else f"{float(st.seconds):.1f}"
        rows.append([f"<code>{_e(st.stage)}</code>", f'<span class="state-{_e(st.state)}">{_e(st.state)}</span>',
                     secs, _e(st.message)])
    parts.append("<h2>Stages</h2>" + _table(["stage", "state", "seconds", "note"], rows, num=[2]))

    # concepts
    parts.append("<h2>Learned concepts</h2>")
    if s.concepts:
        rows = [[_e(c["concept_id"]), f'<span class="words">{_e(c["words"])}</span>', f"<code>{_e(c['relation'])}</code>",
                 _props(c["source"]), _props(c["target"]), _e(c["formula"] or "-")] for c in s.concepts]
        parts.append(_table(["#", "in words", "relation", "source", "target", "formula"], rows))
        parts.append("<h3>Goals (PDDL, the paper's quantified form)</h3>")
        for c in s.concepts:
            if c["goal_pddl"]:
                parts.append(f"<div>concept {_e(c['concept_id'])} &middot; {_e(c['formula'])} &middot; "
                             f"{_e(c['n_sources'])} source objects, capacity {_e(c['n_capacity'])}</div>"
                             f"<pre>{_e(c['goal_pddl'])}</pre>")
            else:
                parts.append(_missing(f"concept {c['concept_id']}: no goal " +
                                      (f"({s.why_missing('goals')})" if s.why_missing("goals") else "")))
    else:
        parts.append(_missing(s.why_missing("concepts") or "no concepts were learned"))

    # plan and execution
    parts.append("<h2>Plan</h2>")
    if s.plan:
        rows = [[_e(p["step"] + 1), f"<code>{_e(p['action'])}</code>", _e(" ".join(p["arguments"])),
                 f"{p['cost']:g}"] for p in s.plan]
        parts.append(f'<div class="sub">planner {_e(s.plan[0]["planner"])}, {len(s.plan)} steps, '
                     f'cost {sum(p["cost"] for p in s.plan):g}</div>')
        parts.append(_table(["step", "action", "arguments", "cost"], rows, num=[0, 3]))
    else:
        parts.append(_missing(s.why_missing("plan") or "the plan is empty"))
    parts.append("<h3>Execution</h3>")
    if s.execution:
        rows = [[_e(x["attempt"]), _e(x["step"] + 1), f"<code>{_e(x['action'])}</code>", _e(" ".join(x["arguments"])),
                 f"{x['t_start']:.1f}&ndash;{x['t_end']:.1f}", _e(x["robot_desk"]), _bool(x["observed"]), _e(x["note"])]
                for x in s.execution]
        parts.append(_table(["attempt", "step", "action", "arguments", "sim time (s)", "robot at", "effect seen",
                             "note"], rows, num=[0, 1]))
    else:
        parts.append(_missing(s.why_missing("execution_log") or "nothing was executed"))

    # outcome
    parts.append("<h2>Outcome</h2>")
    if s.outcome:
        rows = []
        for k, v in s.outcome.items():
            cell = _bool(v) if isinstance(v, bool) else (
                f"<code>{_e(json.dumps(v))}</code>" if isinstance(v, (list, dict)) else
                _e(f"{v:.4g}" if isinstance(v, float) else v))
            rows.append(f"<tr><th><code>{_e(k)}</code></th><td>{cell}</td></tr>")
        parts.append(f"<table class=\"kv\"><tbody>{''.join(rows)}</tbody></table>")
    else:
        parts.append(_missing(s.why_missing("outcome") or "no outcome"))

    # figures
    parts.append("<h2>Demonstrations</h2>")
    parts.append(_figure(s, "speed_plot", "Object speeds, threshold, OMUs and key frames per demonstration."))
    demo_movies = [m for m in movies if m.title != "reproduction"]
    parts.append('<div class="grid">' + "".join(_movie(m) for m in demo_movies) + "</div>")
    parts.append("<h2>Learning</h2>")
    parts.append(_figure(s, "concept_plot", "Knoxels under the chosen projection, clusters and prototype regions."))
    parts.append("<h2>Reproduction</h2>")
    parts.append('<div class="pair">' + _figure(s, "scene_before", "Before execution.")
                 + _figure(s, "scene_after", "After execution.") + "</div>")
    parts.extend(_movie(m) for m in movies if m.title == "reproduction")

    # provenance
    rows = [[f"<code>{_e(n)}</code>", f"<code>{_e(r.version)}</code>",
             _e(s.store.catalog[n].stage)] for n, r in sorted(s.refs.items())]
    parts.append("<h2>Artifacts of this run</h2>" + _table(["artifact", "version", "stage"], rows))
    for name in sorted(set(s.problems) - set(FIGURES)):
        parts.append(_missing(s.why_missing(name)))
    parts.append("<footer>Written by <code>knoxel report</code>. Self-contained: every picture is embedded; "
                 "the page loads nothing.</footer>")

    body = "\n".join(parts)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>knoxel report: {_e(s.scenario)}</title><style>{CSS}</style></head>"
            f"<body><main>\n{body}\n</main></body></html>\n")
