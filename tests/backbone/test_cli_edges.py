"""Issue 22 point 6: the command line's rough edges, each checked on the real console script
or on the figure the report embeds."""

from __future__ import annotations

import re
import tomllib
import warnings
from datetime import datetime, timedelta

import matplotlib.dates as mdates
import pytest

from tests.support import ROOT, knoxel_cli


def test_version_is_the_installed_projects():
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    r = knoxel_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"knoxel {version}", r.stdout + r.stderr


def test_generate_list_needs_no_out_and_generating_does():
    from knoxel.evaluation.generate import FAMILIES

    r = knoxel_cli("generate", "--list")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == list(FAMILIES)
    r = knoxel_cli("generate", "--count", "2")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--out" in r.stderr, r.stderr


def _commands():
    import typer

    from knoxel.cli import app

    group = typer.main.get_command(app)
    return group, sorted(group.commands)


def test_every_flag_is_listed_as_taking_no_value():
    """`--json` and the other booleans are flags: the help shows no `<bool>` beside them, and
    each takes no value (the word after it is the next argument, not its value)."""
    from typer.testing import CliRunner

    from knoxel.cli import app

    group, names = _commands()
    runner = CliRunner()
    flags = 0
    for name in names:
        cmd = group.commands[name]
        opts = [o for p in cmd.params if getattr(p, "is_flag", False) for o in p.opts]
        if not opts:
            continue
        r = runner.invoke(app, [name, "--help"], env={"COLUMNS": "160", "TERM": "dumb"})
        assert r.exit_code == 0, r.output
        for opt in opts:
            lines = [ln for ln in r.output.splitlines() if re.search(rf"{re.escape(opt)}\b", ln) and "│ " in ln]
            assert lines, f"{name}: {opt} not in its help:\n{r.output}"
            assert "<bool>" not in lines[0], f"{name} {opt}: {lines[0]}"
            flags += 1
    assert flags >= 8  # --json, --debug of most commands, --list, --dry-run, --no-movies, --keys


def test_no_help_lists_a_value_for_a_flag_and_markup_eats_no_words():
    """typer's own `--help` was listed as `<bool>` in every command's help; `versions`' help said
    "`` marks one": rich markup had taken `[current]` for a style."""
    from typer.testing import CliRunner

    from knoxel.cli import app

    _, names = _commands()
    runner = CliRunner()
    for args in ([], *([n] for n in names)):
        r = runner.invoke(app, [*args, "--help"], env={"COLUMNS": "160", "TERM": "dumb"})
        assert r.exit_code == 0, r.output
        assert "<bool>" not in r.output, f"knoxel {' '.join(args)} --help:\n{r.output}"
    r = runner.invoke(app, ["versions", "--help"], env={"COLUMNS": "160", "TERM": "dumb"})
    assert "`[current]` marks one" in r.output, r.output


def test_show_json_takes_no_value(tmp_path):
    # `show --json outcome`: were --json to take a value it would swallow `outcome`; as a flag the
    # artifact is read (and is missing here: exit 2, the artifact's name in the line)
    r = knoxel_cli("show", "--json", "outcome", "--data", tmp_path)
    assert r.returncode == 2 and "outcome" in r.stderr, r.stderr


def _history(*created: str) -> list[dict]:
    return [{"created": c, "scenarios": {"experiment1": 1.0, "experiment2": 0.5}, "families": {"": 1.0}}
            for c in created]


def _span(fig) -> timedelta:
    lo, hi = fig.axes[0].get_xlim()
    return mdates.num2date(hi) - mdates.num2date(lo)


def test_the_trend_spans_the_sweeps_own_time_and_warns_of_nothing():
    import matplotlib.pyplot as plt

    from knoxel.report.trend import plot_trend, trend_figure

    cases = {("2026-12-20T10:00:00Z",): (timedelta(0), timedelta(hours=2)),
             ("2026-12-20T10:00:00Z", "2026-12-20T10:05:00Z"): (timedelta(minutes=5), timedelta(hours=2)),
             ("2026-12-01T00:00:00Z", "2026-12-08T00:00:00Z"): (timedelta(days=7), timedelta(days=8))}
    for created, (least, most) in cases.items():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            fig = plot_trend(_history(*created))
            fig.canvas.draw()  # ticks are chosen at drawing time: that is where matplotlib warned
            for by in ("scenarios", "families"):
                assert trend_figure(_history(*created), by)[:4] == b"\x89PNG"
        span = _span(fig)
        plt.close(fig)
        assert least <= span <= most, (created, span)
        times = [datetime.strptime(c, "%Y-%m-%dT%H:%M:%SZ") for c in created]
        lo, hi = (mdates.num2date(x).replace(tzinfo=None) for x in fig.axes[0].get_xlim())
        assert lo <= min(times) and max(times) <= hi
        assert [str(w.message) for w in caught] == [], created


def test_the_sweep_reports_run_link_comes_before_the_stage_columns():
    from knoxel.report.sweep import render

    row = {"scenario": "experiment1", "seed": 1, "passed": True, "error": "", "formulas": "F3", "plan_cost": 4.0,
           "seconds": 12.0, "stage_seconds": '{"simulate": 3.0, "camera": 0.1}', "concepts_match": True,
           "goal_satisfied": True, "goal_satisfied_truth": True, "relations_match": True}
    data = {"passed": 1, "runs": 1, "version": "v1", "created": "2026-12-20T10:00:00Z", "history": [],
            "scenarios": [], "families": [], "seeds": [], "changes": {}, "failed": [], "rows": [row],
            "stage_seconds": {"simulate": {"total": 3.0, "mean": 3.0, "max": 3.0, "runs": 1},
                              "camera": {"total": 0.1, "mean": 0.1, "max": 0.1, "runs": 1}}}
    try:
        page = render(data, "/d", {("experiment1", 1): ("experiment1/seed-1/report.html", None)}, {})
    except KeyError as e:  # the page needs a field this minimal sweep lacks: say which
        pytest.fail(f"render needs {e}")
    runs = page[page.index("<h2>Runs</h2>"):]
    head = re.findall(r"<th>(.*?)</th>", runs[:runs.index("</thead>")])
    assert head.index("run report") < head.index("simulate"), head
    assert 'href="experiment1/seed-1/report.html"' in runs
