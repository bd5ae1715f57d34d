"""Point 2 of issue 14: the learner's blindfold holds by construction.

Every path from a stage that learns to the scenario, its ``expect`` block, the
demonstration steps or the true poses is tried, through the objects the product really
hands to a stage (``Stage.context`` and ``Stage.parameters``, the same calls
``execute_stage`` makes), and each must be refused with a clear ``BlindfoldError``.
What lies beyond the context (the store in its closure, ``sys.argv``, the stack, the
simulator's modules) is sealed off by the process the learning stages run in:
``test_sealed_learner.py``.
"""

from __future__ import annotations

import pytest

from knoxel.errors import BlindfoldError
from knoxel.scenario import Scenario
from knoxel.store import ArtifactRef, Catalog, Store
from knoxel.tasks import STAGES, RunSpec
from knoxel.tasks._stage import Stage, execute_stage
from tests.support import SCENARIOS

LEARNING = ("keyframes", "knoxels", "projections", "clusters", "concepts")
EVALUATION_ONLY = [e.name for e in Catalog() if e.evaluation_only]


@pytest.fixture
def spec(tmp_path) -> RunSpec:
    return RunSpec(scenario_path=str(SCENARIOS / "experiment1.yaml"), data_dir=str(tmp_path / "data"))


def _context(stage: Stage, spec: RunSpec):
    inputs = {name: ArtifactRef(name=name, version="2026-01-01T00.00.00.000Z") for name in stage.inputs}
    return stage.context(spec, stage.parameters(spec), inputs)


def test_the_learning_stages_are_blind():
    assert {n for n, s in STAGES.items() if s.blind} >= set(LEARNING)
    assert EVALUATION_ONLY and {"true_poses", "demo_steps"} <= set(EVALUATION_ONLY)


@pytest.mark.parametrize("name", LEARNING)
def test_no_path_from_a_learning_stage_reaches_the_scenario(name, spec):
    ctx = _context(STAGES[name], spec)
    for attr in ("spec", "scenario", "store", "stage", "inputs", "demonstrations", "reproduction", "expect"):
        with pytest.raises(BlindfoldError, match=rf"stage {name} learns: it may not reach '{attr}'"):
            getattr(ctx, attr)
    for artifact in EVALUATION_ONLY:
        with pytest.raises(BlindfoldError, match=rf"stage {name} learns: it may not load evaluation-only '{artifact}'"):
            ctx.load(artifact)
    undeclared = next(e.name for e in Catalog() if e.name not in STAGES[name].inputs and not e.evaluation_only)
    with pytest.raises(BlindfoldError, match=f"did not declare input '{undeclared}'"):
        ctx.load(undeclared)
    with pytest.raises(BlindfoldError):
        ctx.params = {}  # nor can a stage put something into its own context


def _reachable(root, depth: int = 6):
    """Objects reachable from ``root`` through attributes, items and slots (not module globals)."""
    seen, out, todo = set(), [], [(root, 0)]
    while todo:
        obj, d = todo.pop()
        if id(obj) in seen or d > depth or isinstance(obj, (type, str, bytes, int, float, bool)) or obj is None:
            continue
        seen.add(id(obj))
        out.append(obj)
        children = []
        if isinstance(obj, dict):
            children += [*obj.keys(), *obj.values()]
        elif isinstance(obj, (list, tuple, set, frozenset)):
            children += list(obj)
        for attr in [*getattr(type(obj), "__slots__", ()), *getattr(obj, "__dict__", {})]:
            try:
                children.append(object.__getattribute__(obj, attr))
            except AttributeError:
                pass
        todo += [(c, d + 1) for c in children]
    return out


@pytest.mark.parametrize("name", LEARNING)
def test_nothing_reachable_from_a_learning_stage_is_the_scenario_or_the_store(name, spec):
    stage = STAGES[name]
    for root in (_context(stage, spec), spec.known(), stage.parameters(spec)):
        kinds = {type(o).__name__ for o in _reachable(root)}
        assert not kinds & {"RunSpec", "Scenario", "Reproduction", "Demonstration", "Store", "Expect"}, kinds


def test_a_learning_stages_parameters_come_from_what_it_may_know(spec):
    known = spec.known()
    assert known.name == spec.scenario.name and dict(known.desks) == {d.id: tuple(d.xy) for d in spec.scenario.desks}
    for attr in ("scenario", "spec", "reproduction", "demonstrations", "expect", "seed"):
        with pytest.raises(BlindfoldError, match=f"'{attr}' is not among them"):
            getattr(known, attr)
    seen = []
    probe = Stage(name="keyframes", inputs=(), params=lambda k: seen.append(k) or {}, run=lambda ctx: {})
    probe.parameters(spec)
    assert type(seen[0]).__name__ == "Known" and not isinstance(seen[0], (RunSpec, Scenario))


def test_a_stage_that_reaches_for_the_expect_block_is_refused_when_it_runs(spec):
    """The real execution path: execute_stage on a real store, with a stage that tries."""
    tries = {
        "expect": lambda ctx: ctx.spec.scenario.reproduction.expect,
        "scenario": lambda ctx: ctx.scenario,
        "true poses": lambda ctx: ctx.load("true_poses"),
        "store": lambda ctx: ctx.store,
    }
    for what, attempt in tries.items():
        stage = Stage(name="keyframes", inputs=(), params=lambda known: {}, run=attempt)
        with pytest.raises(BlindfoldError):
            execute_stage(stage, spec, {})
    assert Store(spec.data_dir).versions("keyframes") == []  # nothing was written
    # the same stage, sighted, may read the scenario: the refusal is the blindfold, not a bug
    seer = Stage(name="keyframes", inputs=(), params=lambda s: {}, run=lambda ctx: ctx.scenario and {}, reads_scenario=True)
    assert seer.context(spec, {}, {}).scenario.name == spec.scenario.name
