"""The learner's blind spots (issue 12, point 2) on real simulated demonstrations.

The chain is the pipeline's own code without Prefect (as in ``test_learn_seeds_sim``):
simulate -> camera -> keyframes -> knoxels -> learn; judged by the rule of docs/scenarios.md against
each file's ``expect``, which only this test reads. ``test_*_end_to_end`` run the same files
through the real CLI (planning, the learning robot, the outcome).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from knoxel.evaluation.judge import judge, one_to_one
from knoxel.perception.keyframes import KeyframeParams, extract_keyframes
from knoxel.perception.knoxels import build_knoxels, desk_origins, ground_objects
from knoxel.learn import learn
from knoxel.scenario import load_scenario
from knoxel.sim import SimParams, observe, simulate_demonstrations
from tests.support import SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow
HERE = Path(__file__).parent / "scenarios"


def _learn(path: Path):
    sc = load_scenario(path)
    record = simulate_demonstrations(sc)
    frames = observe(record.true_poses, sc.vision.sigma, sc.seed)
    _, keyframes = extract_keyframes(frames, KeyframeParams())
    knoxels = build_knoxels(keyframes, record.objects, desk_origins(sc.desks, SimParams().desk_height))
    return sc, record, learn(knoxels)


def _dicts(concepts):
    return [{"relation": r.relation, "source": json.loads(r.source), "target": json.loads(r.target)}
            for r in concepts.itertuples()]


def _expected(sc):
    return [c.model_dump() for c in sc.reproduction.expect.concepts]


def test_towers_at_the_same_desk_spot_learn_the_on_concepts():
    sc, _, r = _learn(HERE / "same_spot_towers.yaml")
    learned = _dicts(r.concepts)
    assert one_to_one(learned, _expected(sc)), learned
    assert "at" not in {c["relation"] for c in learned}


def test_at_is_learned_where_objects_are_put_down_with_nothing_under_them():
    sc, _, r = _learn(HERE / "tower_at_spot.yaml")
    learned = _dicts(r.concepts)
    assert one_to_one(learned, _expected(sc)), learned
    at = [c for c in learned if c["relation"] == "at"]
    # the green object stands on the desk top: its demonstrated height (bottom above the top) is ~0
    assert len(at) == 1 and abs(at[0]["target"]["height"]) < 0.01
    # levels: the place (src colour, origin: level 5) and the relations (level 4) are both kept
    levels = dict(zip(r.projections.projection_id, r.projections.level))
    kept = r.clusters[r.clusters.kept]
    assert sorted(levels[p] for p in kept.projection_id) == [4, 4, 5]


def test_stacking_and_sorting_in_the_same_demonstrations_learn_both():
    sc, record, r = _learn(HERE / "stack_and_sort.yaml")
    learned = _dicts(r.concepts)
    assert one_to_one(learned, _expected(sc)), learned
    words = set(r.concepts.words)
    assert "Put every red object into a white pallet." in words
    assert "Put every blue object on a green object." in words
    # the pallets are perceived (rendered) white: grounded by the achromatic prototype
    objs = ground_objects(record.objects)
    assert set(objs.loc[objs["shape"] == "pallet", "color"]) == {"white"}


def test_experiment2_pallets_are_white_and_black_and_the_orange_cylinder_red():
    sc, record, r = _learn(SCENARIOS / "experiment2.yaml")
    assert one_to_one(_dicts(r.concepts), _expected(sc))
    targets = {json.loads(t)["instance_of"]: json.loads(t)["color"] for t in r.concepts.target}
    assert targets == {"bright_pallet": "white", "dark_pallet": "black"}
    sc1, record1, r1 = _learn(SCENARIOS / "experiment1.yaml")
    objs = ground_objects(record1.objects).set_index("object_id")
    assert objs.loc["orange_cylinder_2", "color"] == "red"
    assert one_to_one(_dicts(r1.concepts), _expected(sc1))


@pytest.fixture(scope="module")
def e2e(tmp_path_factory, prefect_server):
    root = tmp_path_factory.mktemp("blind")
    out = {}
    for name in ("tower_at_spot", "stack_and_sort"):
        data = root / name
        out[name] = (data, knoxel_cli("run", HERE / f"{name}.yaml", "--data", data))
    return out


@pytest.mark.parametrize("name", ["tower_at_spot", "stack_and_sort"])
def test_blind_spot_scenarios_end_to_end(e2e, name):
    data, r = e2e[name]
    assert r.returncode == 0, r.stderr + r.stdout[-2000:]
    concepts = json.loads(knoxel_cli("show", "concepts", "--data", data, "--json").stdout)
    outcome = json.loads(knoxel_cli("show", "outcome", "--data", data, "--json").stdout)
    verdict = judge(concepts, outcome, load_scenario(HERE / f"{name}.yaml").reproduction.expect)
    assert verdict["passed"], (verdict, concepts, outcome)
