"""The pass-rate trend of a data dir's sweeps: date against pass rate, one line per scenario or family."""

from __future__ import annotations

import io
from datetime import datetime, timedelta
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.dates as mdates  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def _when(created: str) -> datetime:
    return datetime.strptime(created, "%Y-%m-%dT%H:%M:%SZ")


# One sweep (or several minutes apart) has no time range of its own: matplotlib's date axis would
# widen it to four years, and warn on stderr that it found no tick interval. At least half an hour
# either side keeps the sweeps' own day in view.
MIN_PAD = timedelta(minutes=30)


def time_span(times: Sequence[datetime]) -> tuple[datetime, datetime]:
    """The x range of the plot: the sweeps' own first to last date, with a margin of 5 % of it."""
    first, last = min(times), max(times)
    pad = max((last - first) * 0.05, MIN_PAD)
    return first - pad, last + pad


SINGULAR = {"scenarios": "scenario", "families": "family"}
MARKERS = "osD^vP*X"
STYLES = ("-", "--", "-.", ":")


def trend_figure(history: Sequence[dict[str, Any]], by: str = "scenarios") -> bytes:
    """The PNG of ``plot_trend``."""
    fig = plot_trend(history, by)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def plot_trend(history: Sequence[dict[str, Any]], by: str = "scenarios"):
    """The figure: one line per scenario (``by="scenarios"``) or family (``"families"``), x the date of
    each sweep, y its pass rate (0-100 %); a scenario a sweep did not run has no point there.
    Lines at the same rate lie on each other, so each has its own marker and dash."""
    names = list(dict.fromkeys(n for point in history for n in point[by]))
    fig, ax = plt.subplots(figsize=(5.6, 3.4))
    for i, name in enumerate(names):
        xs = [_when(p["created"]) for p in history if p[by].get(name) is not None]
        ys = [100 * p[by][name] for p in history if p[by].get(name) is not None]
        ax.plot(xs, ys, marker=MARKERS[i % len(MARKERS)], linestyle=STYLES[i % len(STYLES)],
                markersize=9 - 1.5 * (i % 3), label=name or "(none)", alpha=0.85)
    times = [_when(p["created"]) for p in history]
    if times:
        ax.set_xlim(*time_span(times))
    ax.set_ylim(-5, 105)
    ax.set_ylabel("pass rate (%)")
    ax.set_title(f"pass rate per {SINGULAR.get(by, by)}, {len(history)} sweep(s)", fontsize=11)
    ax.grid(True, alpha=0.3)
    locator = mdates.AutoDateLocator(maxticks=6)
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(mdates.ConciseDateFormatter(locator))
    if names:
        ax.legend(loc="lower left", fontsize=8, framealpha=0.8)
    fig.tight_layout()
    return fig
