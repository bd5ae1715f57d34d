"""From the knoxel table to grounded concepts (paper sections 4.7-4.9), pure library code.

``learn(knoxels, params)`` (learner.py) runs the whole learner:
1. ``projections.search_projections``: the pruned projection search, from concrete to
   general, over every level where a cluster survives the relation prototype check (or is
   an absolute-position cluster), until every key event is explained;
2. ``clusters.cluster_tables``: cluster knoxels, prototype membership, the levels and the
   irredundancy rule, which projections are chosen;
3. ``grounding.ground_concepts``: concepts as JSON property maps plus a relation, and
   ``words`` for each.

Names are imported on first use (``knoxel._lazy``): the config reads ``LearnParams`` without
importing scipy and the learner.
"""

from typing import TYPE_CHECKING

from knoxel._lazy import lazy_exports

if TYPE_CHECKING:
    from knoxel.learn.learner import LearnResult, learn
    from knoxel.learn.params import LearnParams
    from knoxel.learn.projections import SearchResult, exhaustive_search, search_projections

__getattr__, __dir__, __all__ = lazy_exports(__name__, __file__)
