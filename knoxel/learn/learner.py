"""``learn``: the whole learner in one call, from a knoxel table to grounded concepts."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from knoxel.learn.clusters import cluster_tables
from knoxel.learn.grounding import ground_concepts
from knoxel.learn.params import LearnParams
from knoxel.learn.projections import search_projections
from knoxel.schemas.knoxels import Knoxels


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
