"""The learner cut at stage boundaries gives what the one-call learner gives."""

import pytest

from knoxel.learn import learn
from knoxel.learn.stages import clusters_table, search_tables

from .synthetic import experiment1_demos, experiment2_demos, knoxels_of


@pytest.mark.parametrize("make", [experiment1_demos, experiment2_demos])
@pytest.mark.parametrize("seed", [1, 2])
def test_stage_split_equals_one_call(make, seed):
    knoxels = knoxels_of(make(), seed=seed)
    whole = learn(knoxels)
    projections, memberships = search_tables(knoxels)
    clusters = clusters_table(knoxels, projections, memberships)
    assert clusters.equals(whole.clusters)
    assert memberships.equals(whole.memberships)
    cols = ["projection_id", "level", "src_properties", "tgt_properties", "relation_domain", "evaluated", "n_clusters"]
    assert projections[cols].equals(whole.projections[cols])
    # chosen by the search is a superset of the projections whose clusters are finally kept
    kept = set(whole.projections.loc[whole.projections.chosen, "projection_id"])
    assert kept <= set(projections.loc[projections.chosen, "projection_id"])
