"""Projection enumeration, pruning == exhaustive search, parameters, the irredundancy rule."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from pydantic import ValidationError

from knoxel.learn import LearnParams, exhaustive_search, search_projections
from knoxel.learn.clusters import drop_redundant, relation_membership
from knoxel.learn.projections import enumerate_projections

from .synthetic import experiment1_demos, experiment2_demos, knoxels_of, origin_demos, random_demos


def _same(a, b):
    """Same projections considered (in order, same cluster counts) and the same clusters."""
    cols = ["projection_id", "level", "src_properties", "tgt_properties", "relation_domain", "n_clusters"]
    pd.testing.assert_frame_equal(a.projections[cols], b.projections[cols])
    assert a.level == b.level
    assert [(c.projection_id, c.knoxel_ids, c.n_events) for c in a.clusters] == \
           [(c.projection_id, c.knoxel_ids, c.n_events) for c in b.clusters]


def test_enumeration_order_and_count():
    projs = enumerate_projections()
    assert len(projs) == 64 + 64 + 8
    assert [p.projection_id for p in projs] == list(range(len(projs)))
    assert [p.level for p in projs] == sorted(p.level for p in projs)
    assert projs[0].level == 0 and projs[0].src == projs[0].tgt == ("color", "shape", "instance_of")
    assert {p.domain for p in projs if p.level == 0} == {"on", "in"}
    # the origin's constant target properties count as dropped: a place is never more
    # concrete than a relation keeping the same source properties and any target property
    assert min(p.level for p in projs if p.domain == "at") == 3
    assert all(p.tgt == ("color", "shape", "instance_of") for p in projs if p.domain == "at")
    assert len({(p.domain, p.src, p.tgt) for p in projs}) == len(projs)


@pytest.mark.parametrize("seed", range(1, 11))
@pytest.mark.parametrize("demos", [experiment1_demos, experiment2_demos, origin_demos], ids=["exp1", "exp2", "origin"])
def test_pruned_equals_exhaustive_paper_cases(demos, seed):
    k = knoxels_of(demos(), seed=seed)
    pruned, full = search_projections(k), exhaustive_search(k)
    _same(pruned, full)
    assert pruned.clusters and pruned.n_pairs < full.n_pairs / 3
    assert not pruned.projections["evaluated"].all()  # something was pruned
    assert (pruned.projections.loc[~pruned.projections["evaluated"], "n_clusters"] == 0).all()


@pytest.mark.parametrize("linkage", ["complete", "single", "average", "weighted"])
def test_pruned_equals_exhaustive_every_projection(linkage):
    """No stopping: all 136 projections on a random many-demo table, every allowed linkage."""
    k = knoxels_of(random_demos(250, seed=3), seed=3)
    params = LearnParams(linkage=linkage, distance_threshold=1.5)
    pruned, full = search_projections(k, params, stop=False), exhaustive_search(k, params, stop=False)
    assert len(pruned.projections) == 136
    _same(pruned, full)
    assert len(full.clusters) > 20


def test_min_events_prunes_everything_when_too_high():
    k = knoxels_of(experiment1_demos(), seed=1)
    r = search_projections(k, LearnParams(min_events=5))
    assert not r.projections["evaluated"].any() and r.clusters == [] and r.level is None
    assert len(r.projections) == 136


def test_threshold_matters():
    """A cut far below the noise finds nothing; the default finds the concepts."""
    k = knoxels_of(experiment1_demos(), seed=2)
    assert search_projections(k, LearnParams(distance_threshold=0.001)).level is None
    assert search_projections(k).level == 4


def test_params_reject_weak_discrete_weight():
    with pytest.raises(ValidationError):
        LearnParams(distance_threshold=2.0, discrete_weight=4.0)
    with pytest.raises(ValidationError):
        LearnParams(linkage="ward")
    with pytest.raises(ValidationError):
        LearnParams(min_events=0)
    assert LearnParams(distance_threshold=1.9, discrete_weight=4.0).distance_threshold == 1.9


def test_relation_membership():
    assert relation_membership("on", {"dx": 0.01, "dy": -0.01, "gap_z": 0.002})[0] == "on"
    rel, d = relation_membership("on", {"dx": 0.0, "dy": 0.0, "gap_z": 0.05})
    assert rel is None and d == pytest.approx(0.05 / 0.012)
    assert relation_membership("in", {"ix": 1.0, "iy": 1.0, "iz": 0.8})[0] == "in"
    assert relation_membership("in", {"ix": 1.0, "iy": 1.0, "iz": 0.0})[0] is None
    assert relation_membership("at", {}) == ("at", None)


def test_drop_redundant():
    members = {0: frozenset({1, 2}), 1: frozenset({3, 4}), 2: frozenset({1, 3})}
    strength = {0: (2, 2, 2, 0, 0), 1: (2, 2, 2, 0, -1), 2: (1, 2, 2, -5, -2)}
    assert drop_redundant(members, strength) == {0, 1}
    # duplicates: the weaker (later projection) goes
    assert drop_redundant({0: frozenset({1}), 1: frozenset({1})}, {0: (1, 1, 1, -3, 0), 1: (1, 1, 1, -7, -1)}) == {0}
    # overlapping but each explains a knoxel of its own: both stay
    assert drop_redundant({0: frozenset({1, 2}), 1: frozenset({2, 3})}, {0: (1,), 1: (2,)}) == {0, 1}


def test_groups_are_the_agreeing_knoxels():
    """Group codes equal pandas' grouping on the kept constant columns (all 6 kept, many constants)."""
    from knoxel.learn.projections import _Domain

    k = knoxels_of(random_demos(400, seed=9), seed=9)
    dom = _Domain(k, "on", np.zeros(len(k), dtype=bool))
    cols = ["src_color", "src_shape", "src_instance_of", "tgt_color", "tgt_shape", "tgt_instance_of"]
    sub = k[k["target_kind"] == "object"]
    for c in (cols, cols[:2], cols[3:5], ["tgt_instance_of"], []):
        ours = dom.groups(c)
        ref = sub.groupby(c, sort=True).ngroup().to_numpy() if c else ours * 0
        assert len(set(zip(ours, ref))) == len(set(ours)) == len(set(ref))


def test_levels_keep_a_general_cluster_only_for_unexplained_key_events():
    from knoxel.learn.clusters import keep_across_levels

    members = {0: frozenset({1, 2}), 1: frozenset({1, 2, 3, 4}), 2: frozenset({5, 6})}
    events = {0: frozenset({(0, 0), (1, 0)}), 1: frozenset({(0, 0), (1, 0), (0, 1)}), 2: frozenset({(0, 2), (1, 1)})}
    strength = {c: (1, 1, 1, -c, -c) for c in members}
    # 0 (level 2) explains two key events; 1 (level 4) generalises it over them: dropped;
    # 2 (level 4) explains key events of its own: kept beside 0
    assert keep_across_levels(members, strength, {0: 2, 1: 4, 2: 4}, events) == {0, 2}
    # all at one level: the irredundancy rule alone (1 explains knoxels 3, 4 nobody else does)
    assert keep_across_levels(members, strength, {0: 4, 1: 4, 2: 4}, events) == {1, 2}


def test_origin_knoxels_of_supported_key_events_are_not_places():
    """A source resting on another object at a key event takes no part in ``at``."""
    from knoxel.learn.projections import supported_events

    k = knoxels_of(experiment1_demos(), seed=1)
    sup = supported_events(k)
    origin = k["target_kind"] == "origin"
    # every key event of experiment 1 stacks something: all its origin knoxels are excluded
    assert sup[origin.to_numpy()].all()
    k2 = knoxels_of(origin_demos(distractor=False), seed=1)
    assert not supported_events(k2).any()  # put down on the desk top: places
