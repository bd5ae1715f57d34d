"""Symbol grounding of kept clusters into concepts (paper section 4.9).

Three grounding types, as in the paper:
- *direct mapping* (a hash table) for the known discrete properties ``shape`` and
  ``instance_of``: the constant maps to the PDDL constant of the same name (identity; the
  PDDL writer is the one place that spells symbols);
- *nearest prototype* for colours: already done when the knoxel table was built (each
  colour constant is the nearest focal colour in HSV, ``knoxel.perception.colour``), so the constant is
  taken as it is;
- *prototype membership* for relations: the relation prototype a cluster knoxel is a member
  of (``knoxel.learn.clusters``) maps to the predicate of the same name; a cluster of the
  workdesk-origin domain becomes ``at``.

A ``Concepts`` row holds ``source`` and ``target`` as JSON objects property -> constant
(property names ``color``, ``shape``, ``instance_of``), with the properties the chosen
projection kept. For an ``at`` concept the target is the desk place instead:
``{"place": [x, y]}``, the cluster knoxel's (dx, dy) relative to the desk origin (the centre
of the desk top) in metres, rounded to ``LearnParams.place_decimals`` (mm), and the height
it was demonstrated at: ``"height"``, the source's bottom above the desk top (the cluster
knoxel's gap_z to the origin; 0 = standing on the desk), so that the goal keeps it.
"""

from __future__ import annotations

import json

import pandas as pd

from knoxel.learn.params import LearnParams
from knoxel.learn.words import concept_words
from knoxel.schemas.knoxels import PROPERTIES
from knoxel.schemas.learning import Concepts

# Direct mapping of discrete property constants to PDDL constants (identity by design).
DIRECT_MAPPING = {"shape": lambda c: c, "instance_of": lambda c: c, "color": lambda c: c}
# Prototype name -> relation predicate.
RELATION_PREDICATES = {"on": "on", "in": "in", "at": "at"}


def _properties(row: pd.Series, side: str) -> dict[str, str]:
    out = {}
    for p in PROPERTIES:
        v = row[f"{side}_{p}"]
        if v is not None and not (isinstance(v, float) and pd.isna(v)):
            out[p] = DIRECT_MAPPING[p](str(v))
    return out


def ground_concepts(clusters: pd.DataFrame, params: LearnParams | None = None) -> pd.DataFrame:
    """The ``Concepts`` table of the kept rows of a ``Clusters`` table, in cluster order."""
    params = params or LearnParams()
    rows = []
    for _, row in clusters.loc[clusters["kept"]].sort_values("cluster_id").iterrows():
        relation = RELATION_PREDICATES[row["relation"]]
        source = _properties(row, "src")
        if relation == "at":
            place = [round(float(row["dx"]), params.place_decimals), round(float(row["dy"]), params.place_decimals)]
            height = round(float(row["gap_z"]), params.place_decimals)
            target = {"place": [v + 0.0 for v in place], "height": height + 0.0}  # + 0.0: no "-0.0"
        else:
            target = _properties(row, "tgt")
        rows.append({
            "concept_id": len(rows), "cluster_id": int(row["cluster_id"]), "relation": relation,
            "source": json.dumps(source, sort_keys=False), "target": json.dumps(target, sort_keys=False),
            "words": concept_words(relation, source, target),
        })
    return Concepts.validate(pd.DataFrame(rows, columns=list(Concepts.to_schema().columns)))
