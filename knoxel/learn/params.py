"""Parameters of concept learning (sections 4.7-4.9): the single place for their defaults."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


class LearnParams(BaseModel):
    """Projection search, clustering and grounding parameters.

    Distances are measured in *context units*: the relation dimensions of a projection's
    relation domain are weighted by that domain's context (``knoxel.space.relations.CONTEXTS``,
    w = 1 / semi_axis**2), so 1 unit is one prototype radius along every axis (e.g. 3 cm in
    dx, 1.2 cm in gap_z for ``on``; a 0.3 change of an intersection fraction for ``in``).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    distance_threshold: float = Field(
        1.0, gt=0,
        description="hierarchical clustering cut (context units): members of one cluster are at most this far "
        "apart (complete linkage) / connected by steps of at most this (single linkage)",
    )
    linkage: Literal["complete", "single", "average", "weighted"] = Field(
        "complete",
        description="agglomerative linkage (scipy). Complete linkage bounds a cluster's diameter, so a row of "
        "placements cannot chain into one cluster. Only linkages whose merge distance between two clusters "
        "depends on their members alone are allowed (this is what makes the pruned search exact)",
    )
    min_events: int = Field(
        2, ge=1,
        description="a cluster counts when its members come from at least this many distinct key frames "
        "(demo, keyframe)",
    )
    discrete_weight: float = Field(
        100.0, gt=0,
        description="weight of a mismatch (0/1) on a kept discrete property dimension. Its square root must "
        "exceed distance_threshold, so that two knoxels with different constants on a kept property are always "
        "farther apart than the cut and never share a cluster, whatever the linkage",
    )
    place_decimals: int = Field(
        3, ge=0, le=6,
        description="decimals of the desk place (m) of an absolute-position ('at') concept: 3 = millimetres",
    )

    @model_validator(mode="after")
    def _mismatch_separates(self) -> "LearnParams":
        if math.sqrt(self.discrete_weight) <= self.distance_threshold:
            raise ValueError(
                f"sqrt(discrete_weight) = {math.sqrt(self.discrete_weight):g} must exceed distance_threshold = "
                f"{self.distance_threshold:g}: otherwise knoxels with different property constants could share a cluster"
            )
        return self
