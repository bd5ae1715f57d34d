"""The pass-rate trend of a data dir's sweeps: date against pass rate, one line per scenario or family."""

from __future__ import annotations

import io
from datetime import datetime
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.dates as mdates  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def _when(created: str) -> datetime:
    return datetime.strptime(created, "%Y-%m-%dT%H:%M:%SZ")


def trend_figure(history: Sequence[dict[str, Any]], by: str = "scenarios") -> bytes:
    """A PNG: one marker line per scenario (``by="scenarios"``) or family (``"families"``), x the
    date of each sweep, y its pass rate (0-100 %); a scenario a sweep did not run has no point there."""
    names = list(dict.fromkeys(n for point in history for n in point[by]))
    fig, ax = plt.subplots(figsize=(8.5, 3.4))
    for i, name in enumerate(names):
        xs = [_when(p["created"]) for p in history if p[by].get(name) is not None]
        ys = [100 * p[by][name] for p in history if p[by].get(name) is not None]
        # a small vertical offset per line keeps lines at the same rate apart
        ax.plot(xs, [y + (i - (len(names) - 1) / 2) * 0.8 for y in ys], marker="o", label=name or "(none)")
    ax.set_ylim(-5, 105)
    ax.set_ylabel("pass rate (%)")
    ax.set_xlabel("sweep (UTC)")
    ax.set_title(f"pass rate per {by[:-1]} over {len(history)} sweep(s)")
    ax.grid(True, alpha=0.3)
    ax.xaxis.set_major_formatter(mdates.DateFormatter("%m-%d %H:%M"))
    fig.autofmt_xdate()
    if names:
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9, frameon=False)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()
