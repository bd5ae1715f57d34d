"""Issue 20 point 1: a stage declares everything it touches, once.

Its inputs, outputs and the parameters it reads are declared on its ``Stage``; its code gets
exactly those parameters (a stage reading another one fails), its cache key holds exactly
those, and which stage writes an artifact and the order of the stages are derived from the
declarations, written nowhere by hand.
"""

from __future__ import annotations

import random
import re

import pandas as pd
import pytest
import yaml

from knoxel.store import ArtifactRef, Catalog, Store
from knoxel.tasks import ORDER, STAGES, RunSpec
from knoxel.tasks._stage import Stage, UndeclaredParameter, execute_stage
from tests.support import ROOT, SCENARIOS

V = "2026-01-01T00.00.00.000Z"


def _spec(tmp_path, **overrides) -> RunSpec:
    return RunSpec(scenario_path=str(SCENARIOS / "experiment1.yaml"), data_dir=str(tmp_path / "data"),
                   overrides=overrides)


def _context(name: str, spec: RunSpec):
    stage = STAGES[name]
    return stage.context(spec, stage.parameters(spec), {i: ArtifactRef(name=i, version=V) for i in stage.inputs})


# ------------------------------------------------------------------ parameters
def test_the_problem_stage_gets_the_costs_and_not_the_planners_settings(tmp_path):
    """tasks/problem.py keys on planning.costs: its code can read those and nothing else."""
    ctx = _context("problem", _spec(tmp_path))
    assert ctx.config.planning.costs.move == 10
    for read in (lambda: ctx.config.planning.planner, lambda: ctx.config.planning.timeout,
                 lambda: ctx.config.learn, lambda: ctx.config.sim.desk_height):
        with pytest.raises(UndeclaredParameter, match="stage problem reads parameter"):
            read()


def test_a_running_stage_that_reads_an_undeclared_parameter_fails_and_writes_nothing(tmp_path):
    spec = _spec(tmp_path)
    sneaky = Stage(name="knoxels", inputs=(), outputs=("knoxels",), config=("learn.place_decimals",),
                   run=lambda ctx: {"knoxels": ctx.config.learn.linkage})
    with pytest.raises(UndeclaredParameter, match=r"reads parameter learn\.linkage but does not declare it"):
        execute_stage(sneaky, spec, {})
    assert Store(spec.data_dir).versions("knoxels") == []
    with pytest.raises(UndeclaredParameter, match="does not have: learn.no_such"):
        Stage(name="knoxels", inputs=(), config=("learn.no_such",), run=lambda ctx: {}).parameters(spec)


def test_every_stage_declares_parameters_the_config_has_and_keys_on_them(tmp_path):
    spec = _spec(tmp_path)
    sections = {s: set(type(m).model_fields) for s, m in spec.config.sections.items()}
    for name, stage in STAGES.items():
        params = stage.parameters(spec)
        for declared in stage.config:
            section, _, field = declared.partition(".")
            assert section in sections and (not field or field in sections[section]), (name, declared)
            assert declared in params, f"stage {name}: declared {declared} is not in its key"


def test_a_parameter_reruns_only_the_stages_that_read_it(tmp_path):
    """learn.place_decimals is read by the grounding (concepts) only, not by the projection search."""
    base = {n: s.parameters(_spec(tmp_path)) for n, s in STAGES.items()}
    for override, readers in (({"learn.place_decimals": 5}, {"concepts"}),
                              ({"learn.linkage": "single"}, {"projections"}),
                              ({"planning.timeout": 30.0}, {"plan", "execute"}),
                              ({"planning.costs": {"move": 3, "pick": 1, "place": 1}},
                               {"domain", "problem", "plan", "execute", "outcome"})):
        spec = _spec(tmp_path, **override)
        changed = {n for n, s in STAGES.items() if s.parameters(spec) != base[n]}
        assert changed == readers, override


# ------------------------------------------------------------------ writers and order
def test_the_catalog_names_no_pipeline_writer():
    raw = yaml.safe_load((ROOT / "catalog.yaml").read_text())
    assert not [n for n, e in raw.items() if "stage" in e["metadata"]["knoxel"]]
    catalog = Catalog()
    declared = {o: n for n, s in STAGES.items() for o in s.outputs}
    for entry in catalog:
        assert entry.stage == declared.get(entry.name, entry.stage)
        assert entry.name in declared or entry.stages in (("sweep",),)
    assert catalog["frames"].stages == ("camera", "import")
    assert catalog.written_by("keyframes") == ["omus", "keyframes", "speed_plot"]


def test_a_catalog_that_names_a_writer_is_refused(tmp_path):
    path = tmp_path / "catalog.yaml"
    path.write_text("a: {type: json.JSONDataset, filepath: a.json, metadata: {knoxel: {stage: sa}}}\n")
    with pytest.raises(ValueError, match="declare a in the outputs"):
        Catalog(path, writers={})
    path.write_text("a: {type: json.JSONDataset, filepath: a.json, metadata: {knoxel: {}}}\n")
    with pytest.raises(ValueError, match="no stage declares it"):
        Catalog(path, writers={})
    assert Catalog(path, writers={"a": "sa"})["a"].stage == "sa"


def test_the_order_is_the_data_dependencies():
    """Every stage module is in the order, each after the writers of its inputs (found here from
    the outputs each stage declares), and the stages ready first are the learner's."""
    modules = sorted(p.stem for p in (ROOT / "tasks").glob("*.py") if not p.stem.startswith("_"))
    assert sorted(ORDER) == modules and list(STAGES) == ORDER
    writer = {o: n for n, s in STAGES.items() for o in s.outputs}
    for i, name in enumerate(ORDER):
        for artifact in STAGES[name].inputs:
            assert writer[artifact] in ORDER[:i], f"{name} reads {artifact} before {writer[artifact]} writes it"
    assert ORDER[:7] == ["simulate", "camera", "keyframes", "knoxels", "projections", "clusters", "concepts"]
    assert ORDER[-1] == "outcome"


def test_the_order_does_not_depend_on_how_the_stages_are_listed():
    from knoxel.tasks import DEPENDENCIES, topological_order

    names = list(DEPENDENCIES)
    for seed in range(5):
        random.Random(seed).shuffle(names)
        assert topological_order({n: DEPENDENCIES[n] for n in names}) == ORDER


def test_no_stage_order_is_written_by_hand():
    pattern = re.compile(r'"(simulate|keyframes)",\s*"(camera|knoxels)"')
    for path in [*(ROOT / "tasks").glob("*.py"), *(ROOT / "flows").glob("*.py")]:
        assert not pattern.search(path.read_text()), f"{path.relative_to(ROOT)} lists stages by hand"
    assert not (ROOT / "flows" / "reproduce.py").exists()  # no flow nobody calls


def test_the_recording_flow_runs_the_learning_stages_after_the_frames():
    from knoxel.flows.learn import FROM_FRAMES

    assert FROM_FRAMES == ("keyframes", "knoxels", "projections", "clusters", "concepts")


def test_the_store_writes_what_the_stage_declares(tmp_path):
    store = Store(tmp_path / "data")
    with pytest.raises(ValueError, match="must write"):
        store.commit("clusters", {"clusters": pd.DataFrame()}, {}, expected=("clusters", "concepts"))
