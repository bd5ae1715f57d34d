"""The learner cut at the pipeline's stage boundaries, each side working on stored tables.

- ``search_tables`` (stage ``projections``, section 4.7): the projection search; a projection
  is ``chosen`` when the search stopped at its level and it yields at least one cluster that
  passes its relation prototype (or an absolute-position cluster). ``Memberships`` lists
  every cluster found at the stopping level.
- ``clusters_table`` (stage ``clusters``, 4.8): cluster knoxels, prototype membership, and
  which clusters are kept (the redundancy rule of ``knoxel.learn.clusters``), rebuilt from
  those two tables alone.
- ``knoxel.learn.grounding.ground_concepts`` (stage ``concepts``, 4.9).

``learn`` in ``knoxel.learn`` runs the same three in one call; a test checks both agree.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from knoxel.learn.clusters import cluster_tables
from knoxel.learn.params import LearnParams
from knoxel.learn.projections import FoundCluster, Projection, SearchResult, _survives, search_projections
from knoxel.schemas.knoxels import RELATION_DIMENSIONS, Knoxels
from knoxel.schemas.learning import Memberships, Projections


def search_tables(knoxels: pd.DataFrame, params: LearnParams | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(Projections, Memberships) of the pruned projection search on a ``Knoxels`` table."""
    knoxels = Knoxels.validate(knoxels).sort_values("knoxel_id", kind="stable").reset_index(drop=True)
    search = search_projections(knoxels, params or LearnParams())
    ids = knoxels["knoxel_id"].to_numpy(dtype=np.int64)
    rel = knoxels[RELATION_DIMENSIONS].to_numpy(dtype=float)
    surviving = {fc.projection_id for fc in search.clusters if _survives(ids, rel, fc)}
    projections = search.projections.copy()
    projections["chosen"] = projections["projection_id"].isin(surviving)
    rows = [
        {"cluster_id": cid, "projection_id": fc.projection_id, "knoxel_id": k}
        for cid, fc in enumerate(search.clusters) for k in fc.knoxel_ids
    ]
    memberships = pd.DataFrame(rows, columns=list(Memberships.to_schema().columns))
    return Projections.validate(projections), Memberships.validate(memberships)


def _projection(row) -> Projection:
    split = lambda s: tuple(p for p in str(s).split(",") if p)  # noqa: E731
    return Projection(int(row.projection_id), str(row.relation_domain), split(row.src_properties), split(row.tgt_properties))


def clusters_table(knoxels: pd.DataFrame, projections: pd.DataFrame, memberships: pd.DataFrame) -> pd.DataFrame:
    """The ``Clusters`` table from the search's stored tables (see the module docstring)."""
    knoxels = Knoxels.validate(knoxels)
    by_id = {int(r.projection_id): _projection(r) for r in projections.itertuples()}
    events = knoxels.set_index("knoxel_id")[["demo", "keyframe"]]
    found = []
    for cid, members in memberships.groupby("cluster_id", sort=True):
        pid = int(members["projection_id"].iloc[0])
        kids = tuple(sorted(int(k) for k in members["knoxel_id"]))
        n_events = int(events.loc[list(kids)].drop_duplicates().shape[0])
        found.append(FoundCluster(pid, by_id[pid].domain, kids, n_events))
    search = SearchResult(projections, found, None, 0, 0, by_id)
    clusters, _, _ = cluster_tables(knoxels, search)
    return clusters
