"""From the knoxel table to grounded concepts (paper sections 4.7-4.9), pure library code.

``learn(knoxels, params)`` runs the whole learner:
1. ``projections.search_projections``: the pruned projection search, from concrete to
   general, stopping at the most concrete level where a cluster survives the relation
   prototype check (or is an absolute-position cluster);
2. ``clusters.cluster_tables``: cluster knoxels, prototype membership, the irredundancy rule,
   which projections are chosen;
3. ``grounding.ground_concepts``: concepts as JSON property maps plus a relation, and
   ``words`` for each.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from knoxel.learn.clusters import cluster_tables
from knoxel.learn.grounding import ground_concepts
from knoxel.learn.params import LearnParams
from knoxel.learn.projections import SearchResult, exhaustive_search, search_projections
from knoxel.schemas.knoxels import Knoxels

__all__ = ["LearnParams", "LearnResult", "learn", "search_projections", "exhaustive_search", "SearchResult"]


@dataclass(frozen=True)
class LearnResult:
    """The learner's four tables (``schemas.learning``)."""

    projections: pd.DataFrame
    memberships: pd.DataFrame
    clusters: pd.DataFrame
    concepts: pd.DataFrame


def learn(knoxels: pd.DataFrame, params: LearnParams | None = None) -> LearnResult:
    """Learn grounded concepts from a ``Knoxels`` table."""
    params = params or LearnParams()
    knoxels = Knoxels.validate(knoxels)
    search = search_projections(knoxels, params)
    clusters, memberships, projections = cluster_tables(knoxels, search)
    concepts = ground_concepts(clusters, params)
    return LearnResult(projections, memberships, clusters, concepts)
