"""Object speeds over time with the noise threshold, OMUs and key frames (paper figures 3, 4)."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from knoxel.perception.keyframes import KeyframeParams, Speeds  # noqa: E402
from knoxel.schemas import Omus  # noqa: E402


def speed_figure(speeds: pd.DataFrame, omus: pd.DataFrame, params: KeyframeParams | None = None) -> bytes:
    """A PNG: one panel per demonstration with each object's raw (thin) and smoothed (thick)
    speed, the threshold line, the OMUs shaded and labelled with their source, and the key
    frames marked by arrows."""
    params = params or KeyframeParams()
    speeds = Speeds.validate(speeds)
    omus = Omus.validate(omus)
    demos = sorted(speeds["demo"].unique())
    n = max(len(demos), 1)
    fig, axes = plt.subplots(n, 1, figsize=(12.5, 3.2 * n), squeeze=False)
    cmap = plt.get_cmap("tab10")
    for ax, demo in zip(axes[:, 0], demos):
        sd = speeds[speeds["demo"] == demo]
        top = max(float(sd["speed_raw"].quantile(0.995)), float(sd["speed"].max()), params.speed_threshold) * 1.15
        for i, (obj, so) in enumerate(sd.groupby("object_id", sort=True)):
            so = so.sort_values("time")
            c = cmap(i % 10)
            ax.plot(so["time"], so["speed_raw"], color=c, lw=0.6, alpha=0.45)
            ax.plot(so["time"], so["speed"], color=c, lw=1.8, label=obj)
        ax.axhspan(0, params.speed_threshold, color="tab:red", alpha=0.08, lw=0)
        ax.axhline(params.speed_threshold, color="tab:red", ls="--", lw=1,
                   label=f"threshold {params.speed_threshold:g} m/s")
        for omu in omus[omus["demo"] == demo].itertuples(index=False):
            ax.axvspan(omu.t_start, omu.t_end, color="tab:green", alpha=0.18, lw=0)
            ax.annotate("", xy=(omu.key_time, 0), xytext=(omu.key_time, top * 0.35),
                        arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
            ax.text((omu.t_start + omu.t_end) / 2, top * 0.93, f"OMU {omu.omu}: {omu.source_id}",
                    ha="center", va="top", fontsize=7)
        ax.set_ylim(0, top)
        ax.set_xlim(float(sd["time"].min()), float(sd["time"].max()))
        ax.set_title(f"demonstration {demo}: speeds at {params.target_fps:g} fps, LWR window {params.lowess_window_s:g} s",
                     fontsize=9)
        ax.set_ylabel("speed (m/s)")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()
