"""The paper's experiments (section 5) and the origin concept on synthetic knoxel tables."""

from __future__ import annotations

import json

import numpy as np
import pytest

from knoxel.learn import learn
from knoxel.schemas.learning import Clusters, Concepts, Memberships, Projections

from .judging import as_dicts, one_to_one
from .synthetic import experiment1_demos, experiment2_demos, knoxels_of, origin_demos

EXP1 = [{"source": {"color": "yellow"}, "target": {"color": "green"}, "relation": "on"},
        {"source": {"color": "red"}, "target": {"color": "yellow"}, "relation": "on"}]
EXP2 = [{"source": {"shape": "cube"}, "target": {"instance_of": "bright_pallet"}, "relation": "in"},
        {"source": {"shape": "cylinder"}, "target": {"instance_of": "dark_pallet"}, "relation": "in"}]
SEEDS = range(1, 11)


@pytest.fixture(scope="module")
def exp1_runs():
    return {s: learn(knoxels_of(experiment1_demos(), seed=s)) for s in SEEDS}


@pytest.fixture(scope="module")
def exp2_runs():
    return {s: learn(knoxels_of(experiment2_demos(), seed=s)) for s in SEEDS}


@pytest.mark.parametrize("seed", SEEDS)
def test_experiment1_learns_traffic_lights(exp1_runs, seed):
    r = exp1_runs[seed]
    assert one_to_one(r.concepts, EXP1), as_dicts(r.concepts)


@pytest.mark.parametrize("seed", SEEDS)
def test_experiment1_red_over_green_found_but_dropped(exp1_runs, seed):
    c = exp1_runs[seed].clusters
    rg = c[(c["src_color"] == "red") & (c["tgt_color"] == "green") & (c["target_kind"] == "object")
           & c["src_shape"].isna() & c["tgt_shape"].isna() & (c["projection_id"].isin(
               exp1_runs[seed].projections.query("relation_domain == 'on'")["projection_id"]))]
    assert len(rg) == 1
    row = rg.iloc[0]
    assert not row["kept"] and row["n_events"] == 2
    assert row["prototype_distance"] > 1 and not isinstance(row["relation"], str)
    assert row["gap_z"] == pytest.approx(0.05, abs=0.005)


def test_experiment1_shape_cluster_is_redundant(exp1_runs):
    """'cube on cube' (all-cube demo) is an on-member at the same level but explains nothing new."""
    c = exp1_runs[1].clusters
    cc = c[(c["src_shape"] == "cube") & (c["tgt_shape"] == "cube") & (c["relation"] == "on")]
    assert len(cc) == 1 and not cc.iloc[0]["kept"]


def test_experiment1_projection_is_colours_only(exp1_runs):
    p = exp1_runs[1].projections
    chosen = p[p["chosen"]]
    assert chosen[["src_properties", "tgt_properties", "relation_domain", "level"]].values.tolist() == [["color", "color", "on", 4]]
    assert p["level"].max() == 4  # the search stopped there


@pytest.mark.parametrize("seed", SEEDS)
def test_experiment2_learns_sorting_into_pallets(exp2_runs, seed):
    r = exp2_runs[seed]
    assert one_to_one(r.concepts, EXP2), as_dicts(r.concepts)


def test_experiment2_keeps_intersections_and_redundant_target_properties(exp2_runs):
    r = exp2_runs[3]
    chosen = r.projections[r.projections["chosen"]]
    assert chosen[["src_properties", "tgt_properties", "relation_domain"]].values.tolist() == [
        ["shape", "color,shape,instance_of", "in"]]
    targets = [json.loads(t) for t in r.concepts["target"]]
    assert {"color": "yellow", "shape": "pallet", "instance_of": "bright_pallet"} in targets


def test_experiment2_words(exp2_runs):
    assert set(exp2_runs[1].concepts["words"]) == {
        "Put every cube into a bright pallet.", "Put every cylinder into a dark pallet."}


def test_experiment1_words(exp1_runs):
    assert set(exp1_runs[1].concepts["words"]) == {
        "Put every yellow object on a green object.", "Put every red object on a yellow object."}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_origin_concept_and_distractor(seed):
    k = knoxels_of(origin_demos(distractor=True), seed=seed)
    r = learn(k)
    assert as_dicts(r.concepts) == [{"relation": "at", "source": {"color": "blue", "shape": "cube"},
                                     "target": {"place": pytest.approx([0.25, 0.20], abs=0.004)}}]
    place = json.loads(r.concepts.iloc[0]["target"])["place"]
    assert all(round(v, 3) == v for v in place)  # millimetres
    assert r.concepts.iloc[0]["words"] == "Put every blue cube at (0.25, 0.20) on its desk."
    # the distractor's key event is in no cluster at all
    distractor = set(k.loc[k["source_id"] == "red_prism_1", "knoxel_id"])
    assert not distractor & set(r.memberships["knoxel_id"])


def test_distractor_alone_forms_no_concept():
    """Each blue cube moved to a different place: no repeated event, nothing is learned."""
    demos = origin_demos(distractor=True)
    demos[1].steps = [("move", "blue_cube_2", (-0.10, 0.25))]
    r = learn(knoxels_of(demos, seed=4))
    assert r.concepts.empty and r.clusters.empty
    assert not r.projections["chosen"].any()


@pytest.mark.parametrize("which", ["exp1", "exp2"])
def test_tables_validate(exp1_runs, exp2_runs, which):
    r = (exp1_runs if which == "exp1" else exp2_runs)[2]
    Projections.validate(r.projections)
    Memberships.validate(r.memberships)
    Clusters.validate(r.clusters)
    Concepts.validate(r.concepts)
    for s, t in zip(r.concepts["source"], r.concepts["target"]):
        assert set(json.loads(s)) <= {"color", "shape", "instance_of"}
        assert set(json.loads(t)) <= {"color", "shape", "instance_of"}
    # concept -> kept cluster -> chosen projection
    kept = r.clusters.set_index("cluster_id").loc[r.concepts["cluster_id"]]
    assert kept["kept"].all()
    assert r.projections.set_index("projection_id").loc[kept["projection_id"], "chosen"].all()


def test_cluster_members_agree_on_kept_properties(exp2_runs):
    r = exp2_runs[5]
    k = knoxels_of(experiment2_demos(), seed=5).set_index("knoxel_id")
    proj = r.projections.set_index("projection_id")
    for cid, grp in r.memberships.groupby("cluster_id"):
        pid = grp["projection_id"].iloc[0]
        cols = [f"src_{p}" for p in proj.loc[pid, "src_properties"].split(",") if p] + \
               [f"tgt_{p}" for p in proj.loc[pid, "tgt_properties"].split(",") if p]
        assert (k.loc[grp["knoxel_id"], cols].nunique() == 1).all()
        assert k.loc[grp["knoxel_id"]].groupby(["demo", "keyframe"]).ngroups >= 2


def test_cluster_knoxel_is_member_mean(exp1_runs):
    r = exp1_runs[7]
    k = knoxels_of(experiment1_demos(), seed=7).set_index("knoxel_id")
    c = r.clusters.iloc[0]
    ids = r.memberships.loc[r.memberships["cluster_id"] == c["cluster_id"], "knoxel_id"]
    for d in ["dx", "dy", "dz", "gap_z", "ix", "iy", "iz"]:
        assert c[d] == pytest.approx(k.loc[ids, d].mean())
    assert c["n_knoxels"] == len(ids)
