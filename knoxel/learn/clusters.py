"""Cluster knoxels and relation prototype membership (paper sections 4.7-4.8).

A cluster's mean knoxel, its check against its domain's prototype, which levels' clusters are
kept, and which redundant ones are dropped: docs/design/projection-search.md.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from knoxel.space.relations import PROTOTYPES
from knoxel.schemas.knoxels import PROPERTIES, RELATION_DIMENSIONS
from knoxel.schemas.learning import Clusters, Memberships, Projections


def cluster_mean(ids: np.ndarray, rel: np.ndarray, knoxel_ids: Sequence[int]) -> dict[str, float]:
    """Mean of the relation dimensions of the knoxels with these ids (the cluster knoxel).

    ``ids``: all knoxel ids, sorted ascending, shape (m,); ``rel``: their relation
    dimensions (``RELATION_DIMENSIONS`` order), shape (m, 7).
    """
    mean = rel[np.searchsorted(ids, np.asarray(knoxel_ids, dtype=np.int64))].mean(axis=0)
    return {d: float(v) for d, v in zip(RELATION_DIMENSIONS, mean)}


def relation_membership(domain: str, mean: Mapping[str, float]) -> tuple[str | None, float | None]:
    """(relation, distance in radii) of a cluster knoxel found in ``domain``.

    ``at``: always ('at', None). ``on``/``in``: the distance to the domain's prototype in
    its context, divided by the radius; the relation is the prototype's name when that is
    <= 1, else None (the distance is reported either way).
    """
    if domain == "at":
        return "at", None
    proto = PROTOTYPES[domain]
    point = np.array([mean[d] for d in proto.domain.dims])
    dist = float(proto.distance(point)) / proto.radius
    return (proto.name if dist <= 1.0 else None), dist


def drop_redundant(members: Mapping[int, frozenset[int]], strength: Mapping[int, tuple]) -> set[int]:
    """The clusters kept by the irredundancy rule (module docstring).

    ``members``: cluster id -> member knoxel ids of the candidates (prototype members);
    ``strength``: cluster id -> a sort key, smallest = weakest (dropped first among the
    redundant ones). Returns the ids of the clusters that remain.
    """
    remaining = set(members)
    while True:
        count: dict[int, int] = {}
        for c in remaining:
            for k in members[c]:
                count[k] = count.get(k, 0) + 1
        redundant = [c for c in remaining if all(count[k] >= 2 for k in members[c])]
        if not redundant:
            return remaining
        remaining.remove(min(redundant, key=lambda c: strength[c]))


def keep_across_levels(members: Mapping[int, frozenset[int]], strength: Mapping[int, tuple],
                       level: Mapping[int, int], events: Mapping[int, frozenset]) -> set[int]:
    """The clusters kept over all levels (module docstring, "Levels").

    Level by level from concrete to general: the candidates of a level are its prototype
    members none of whose key events (``events``: cluster id -> (demo, keyframe) pairs) a
    kept cluster of a more concrete level explains; ``drop_redundant`` chooses among them;
    the key events of those kept are explained from then on."""
    kept: set[int] = set()
    explained: set = set()
    for lv in sorted(set(level.values())):
        fresh = {c: members[c] for c in members if level[c] == lv and not (events[c] & explained)}
        chosen = drop_redundant(fresh, strength)
        kept |= chosen
        for c in chosen:
            explained |= events[c]
    return kept


def cluster_tables(knoxels: pd.DataFrame, search) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(Clusters, Memberships, Projections with ``chosen`` set) from a ``SearchResult``.

    Every cluster found at the stopping level is listed (kept or not); a projection is
    chosen when at least one of its clusters is kept.
    """
    knoxels = knoxels.sort_values("knoxel_id", kind="stable").reset_index(drop=True)
    kx = knoxels.set_index("knoxel_id", drop=False)
    ids = knoxels["knoxel_id"].to_numpy(dtype=np.int64)
    rel = knoxels[RELATION_DIMENSIONS].to_numpy(dtype=float)
    rows, member_rows = [], []
    members, strength, level, events = {}, {}, {}, {}
    for cid, fc in enumerate(search.clusters):
        proj = search.by_id[fc.projection_id]
        sub = kx.loc[list(fc.knoxel_ids)]
        mean = cluster_mean(ids, rel, fc.knoxel_ids)
        relation, dist = relation_membership(fc.domain, mean)
        first = sub.iloc[0]
        row = {"cluster_id": cid, "projection_id": fc.projection_id, "n_knoxels": len(sub), "n_events": fc.n_events}
        for side, kept_props in (("src", proj.src), ("tgt", proj.tgt)):
            for p in PROPERTIES:
                row[f"{side}_{p}"] = str(first[f"{side}_{p}"]) if p in kept_props else None
        row["target_kind"] = "origin" if fc.domain == "at" else "object"
        row.update(mean)
        row.update({"relation": relation, "prototype_distance": dist, "kept": False})
        rows.append(row)
        member_rows.extend({"cluster_id": cid, "projection_id": fc.projection_id, "knoxel_id": k} for k in fc.knoxel_ids)
        if relation is not None:
            members[cid] = frozenset(fc.knoxel_ids)
            strength[cid] = (int(sub["demo"].nunique()), fc.n_events, len(sub), -fc.projection_id, -cid)
            level[cid] = proj.level
            events[cid] = frozenset(map(tuple, sub[["demo", "keyframe"]].to_numpy().tolist()))
    kept = keep_across_levels(members, strength, level, events)
    for row in rows:
        row["kept"] = row["cluster_id"] in kept
    clusters = pd.DataFrame(rows, columns=list(Clusters.to_schema().columns))
    for c in [f"{s}_{p}" for s in ("src", "tgt") for p in PROPERTIES] + ["relation"]:
        clusters[c] = clusters[c].astype(object)
    clusters["prototype_distance"] = clusters["prototype_distance"].astype(float)
    clusters["kept"] = clusters["kept"].astype(bool)
    memberships = pd.DataFrame(member_rows, columns=list(Memberships.to_schema().columns))
    projections = search.projections.copy()
    chosen_ids = {r["projection_id"] for r in rows if r["kept"]}
    projections["chosen"] = projections["projection_id"].isin(chosen_ids)
    return Clusters.validate(clusters), Memberships.validate(memberships), Projections.validate(projections)
