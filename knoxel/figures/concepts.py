"""Figure of the learned concepts: knoxels under the chosen projections, in their relation domains.

One panel per chosen projection, a 2-D view of its relation domain (``on``: dx-gap_z,
``in``: ix-iz, ``at``: dx-dy relative to the desk origin). Grey dots: every knoxel of that
domain; coloured dots: the members of each cluster found under the projection (filled: the
cluster became a concept, hollow: dropped); crosses: the cluster knoxels; the dashed ellipse:
the relation prototype's region (the slice through its centre of the hyper-ellipsoid of
``knoxel.space.relations``; ``at`` has no prototype).
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402

from knoxel.space.relations import PROTOTYPES  # noqa: E402
from knoxel.schemas.knoxels import ORIGIN, PROPERTIES  # noqa: E402

VIEWS = {"on": ("dx", "gap_z"), "in": ("ix", "iz"), "at": ("dx", "dy")}


def _label(row: pd.Series) -> str:
    def side(s):
        vals = [str(row[f"{s}_{p}"]) for p in PROPERTIES if isinstance(row[f"{s}_{p}"], str)]
        return "/".join(vals) or "any"

    tgt = "desk" if row["target_kind"] == ORIGIN else side("tgt")
    rel = row["relation"] if isinstance(row["relation"], str) else "none"
    return f"{side('src')} -> {tgt} ({rel}{'' if row['kept'] else ', dropped'})"


def _prototype_patch(domain: str, xdim: str, ydim: str) -> Ellipse | None:
    proto = PROTOTYPES.get(domain)
    if proto is None:
        return None
    dims = proto.domain.dims
    w = proto.context.vector()
    i, j = dims.index(xdim), dims.index(ydim)
    a, b = proto.radius / np.sqrt(w[i]), proto.radius / np.sqrt(w[j])
    return Ellipse((proto.centre[i], proto.centre[j]), 2 * a, 2 * b, fill=False, ls="--", lw=1.5,
                   color="black", label=f"prototype {proto.name}")


def concept_figure(knoxels: pd.DataFrame, memberships: pd.DataFrame, clusters: pd.DataFrame,
                   projections: pd.DataFrame) -> bytes:
    """PNG bytes of the figure (tables as in ``schemas.knoxels`` / ``schemas.learning``)."""
    chosen = projections.loc[projections["chosen"]].sort_values("projection_id")
    n = max(len(chosen), 1)
    fig, axes = plt.subplots(1, n, figsize=(5.5 * n, 5.6), squeeze=False)
    if chosen.empty:
        ax = axes[0, 0]
        ax.text(0.5, 0.5, "no concept learned", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
    kx = knoxels.set_index("knoxel_id", drop=False)
    colours = plt.get_cmap("tab10")
    for ax, (_, proj) in zip(axes[0], chosen.iterrows()):
        domain = proj["relation_domain"]
        xdim, ydim = VIEWS[domain]
        in_domain = (knoxels["target_kind"] == ORIGIN) if domain == "at" else (knoxels["target_kind"] != ORIGIN)
        dom = knoxels.loc[in_domain]
        ax.scatter(dom[xdim], dom[ydim], s=12, c="0.8", label="knoxels", zorder=1)
        patch = _prototype_patch(domain, xdim, ydim)
        if patch is not None:
            ax.add_patch(patch)
        mine = clusters.loc[clusters["projection_id"] == proj["projection_id"]].sort_values(["kept", "cluster_id"], ascending=[False, True])
        n_dropped = int((~mine["kept"]).sum())
        for k, (_, c) in enumerate(mine.iterrows()):
            ids = memberships.loc[memberships["cluster_id"] == c["cluster_id"], "knoxel_id"]
            pts = kx.loc[ids.to_list()]
            if c["kept"] or n_dropped <= 4:
                col, label = colours(k % 10), _label(c)
            else:  # many junk clusters: one legend entry for all of them
                col, label = "0.35", (f"{n_dropped} dropped clusters" if k == len(mine) - n_dropped else None)
            ax.scatter(pts[xdim], pts[ydim], s=36, zorder=2, label=label,
                       facecolors=col if c["kept"] else "none", edgecolors=col)
            ax.scatter([c[xdim]], [c[ydim]], marker="X" if c["kept"] else "x", s=120 if c["kept"] else 50,
                       color=col, edgecolors="black" if c["kept"] else None, zorder=3)
        ax.set_xlabel(f"{xdim}{' (m)' if domain != 'in' else ' (fraction)'}")
        ax.set_ylabel(f"{ydim}{' (m)' if domain != 'in' else ' (fraction)'}")
        src = proj["src_properties"] or "-"
        tgt = "desk origin" if domain == "at" else (proj["tgt_properties"] or "-")
        ax.set_title(f"projection {proj['projection_id']} [{domain}], level {proj['level']}\nsrc: {src} | tgt: {tgt}", fontsize=9)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()
