"""The paper scenarios are learned on the real simulator whatever the seed: seeds 1..3 here.

The ten seeds of the issue's criterion (10 of 10 each) are a statistic, kept by the benchmark
that measures it with the same chain and camera: ``benchmarks/bench_noise.py``, the row
sigma 0.0033 m at 30 fps (docs/benchmarks.md); the suite checks the behaviour on three.
The seed drives every random draw (the demonstrator's placement jitter, the camera noise).
The chain is the pipeline's own code without Prefect: simulate -> camera -> keyframes ->
knoxels -> learn. Judged by docs/scenarios.md against ``expect``, which only this test reads.
"""

import json

import pytest

from knoxel.evaluation.judge import one_to_one
from knoxel.perception.keyframes import KeyframeParams, extract_keyframes
from knoxel.perception.knoxels import build_knoxels, desk_origins
from knoxel.learn import learn
from knoxel.scenario import load_scenario
from knoxel.sim import SimParams, observe, simulate_demonstrations
from tests.support import SCENARIOS

pytestmark = pytest.mark.slow
SEEDS = range(1, 4)


def learned_concepts(scenario):
    record = simulate_demonstrations(scenario)
    frames = observe(record.true_poses, scenario.vision.sigma, scenario.seed)
    _, keyframes = extract_keyframes(frames, KeyframeParams())
    knoxels = build_knoxels(keyframes, record.objects, desk_origins(scenario.desks, SimParams().desk_height))
    concepts = learn(knoxels).concepts
    return [{"relation": r.relation, "source": json.loads(r.source), "target": json.loads(r.target)}
            for r in concepts.itertuples()]


# each scenario in an xdist group of its own: nothing is shared, both workers can take one
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xdist_group(f"seeds-{n}"))
                                  for n in ("experiment1", "experiment2")])
def test_every_seed_learns_the_expected_concepts(name):
    base = load_scenario(SCENARIOS / f"{name}.yaml")
    expected = [c.model_dump() for c in base.reproduction.expect.concepts]
    failures = {}
    for seed in SEEDS:
        learned = learned_concepts(base.model_copy(update={"seed": seed}))
        if not one_to_one(learned, expected):
            failures[seed] = learned
    assert not failures, failures
