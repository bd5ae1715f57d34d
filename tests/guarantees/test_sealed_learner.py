"""Issue 20 point 4: a sealed learner.

The learning stages (keyframes to concepts) run in a spawned process handed their declared
input tables and parameters only: no store, no data dir or scenario path, a clean
``sys.argv``, a working directory of its own, an environment without knoxel's and Prefect's
paths, and imports of the simulator, the scenario loader, the store, planning and execution
refused. Checked here: the import graph of their code, statically (an ``ast`` walk of this
test's own) and in a fresh interpreter; the real stages in the real child on experiment1's
camera frames; and each of the five ways out of the blindfold issue 20 found, planted in a
stage's code (``sealed_probes``), reaching the truth in the pipeline's process and not in the
sealed learner.
"""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from knoxel.store import Store
from knoxel.tasks import ORDER, STAGES, RunSpec
from knoxel.tasks._stage import Stage, execute_stage
from tests.guarantees import sealed_probes as probes
from tests.support import SCENARIOS

LEARNING = ("keyframes", "knoxels", "projections", "clusters", "concepts")
FORBIDDEN = ("knoxel.sim", "knoxel.scenario", "knoxel.store", "knoxel.planning", "knoxel.execution")
ROOT = Path(__file__).resolve().parents[2]
SCENARIO = SCENARIOS / "experiment1.yaml"


def _forbidden(name: str) -> bool:
    return any(name == f or name.startswith(f + ".") for f in FORBIDDEN)


# ------------------------------------------------------------------ the import graph, statically
def _file(module: str) -> Path | None:
    base = ROOT.joinpath(*module.split("."))
    return next((p for p in (base.with_suffix(".py"), base / "__init__.py") if p.is_file()), None)


def _imports(module: str, path: Path) -> set[str]:
    """Every module an import statement anywhere in ``path`` (in functions too) may load."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            names |= {base} | {f"{base}.{a.name}" for a in node.names}
    return names


def _closure(*start: str) -> set[str]:
    """The knoxel modules ``start`` can load, at any depth, with the packages on the way."""
    found, todo = set(), list(start)
    while todo:
        name = todo.pop()
        path = _file(name) if name.split(".")[0] == "knoxel" else None
        if name in found or path is None:
            continue
        found.add(name)
        todo += [name.rsplit(".", i)[0] for i in range(1, name.count(".") + 1)]  # its packages run first
        todo += _imports(name, path)
    return found


def _code_modules() -> dict[str, str]:
    return {name: STAGES[name].run.__module__ for name in LEARNING}


def test_the_learning_stages_are_sealed_and_their_code_lives_in_the_sealed_learner():
    assert {n for n, s in STAGES.items() if s.sealed} == set(LEARNING)
    assert _code_modules() == {n: f"knoxel.learn.sealed.{n}" for n in LEARNING}


def test_the_learning_code_imports_nothing_of_the_truth_statically():
    child_side = ("knoxel.learn.sealed.child", "knoxel.learn.sealed.guard")
    for name, module in _code_modules().items():
        reached = _closure(module, *child_side)
        assert not {m for m in reached if _forbidden(m)}, (name, sorted(reached))
    # the walk follows imports inside functions, where the stages import their core
    assert {"knoxel.perception.keyframes", "knoxel.figures.speeds", "knoxel.perception.keyframe_params"} <= _closure(_code_modules()["keyframes"])
    assert {"knoxel.perception.knoxels", "knoxel.perception.colour", "knoxel.space.relations", "knoxel.space"} <= _closure(_code_modules()["knoxels"])
    assert {"knoxel.learn.grounding", "knoxel.learn.words"} <= _closure(_code_modules()["concepts"])
    # and it sees a forbidden import where there is one: the report's animation replays the simulator
    assert {"knoxel.sim", "knoxel.scenario"} <= _closure("knoxel.figures.animation")


def test_the_learning_code_imports_nothing_of_the_truth_in_a_fresh_interpreter():
    modules = sorted(_closure(*_code_modules().values(), "knoxel.learn.sealed.child", "knoxel.learn.sealed.runner"))
    code = ("import importlib, json, sys\n"
            f"for m in {modules!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted(sys.modules)))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    loaded = set(json.loads(proc.stdout))
    assert set(modules) <= loaded
    assert not {m for m in loaded if _forbidden(m) or m == "prefect" or m.startswith("prefect.")}


# ------------------------------------------------------------------ the real stages in the real child
@pytest.fixture(scope="module")
def camera_data(tmp_path_factory) -> Path:
    """experiment1's demonstrations recorded and seen by the camera: the pipeline's own stages
    simulate and camera, run in this process on a real store (without a flow: the learning stages
    that follow are what is under test, and they run as a flow run runs them)."""
    data = tmp_path_factory.mktemp("sealed") / "data"
    spec = RunSpec(scenario_path=str(SCENARIO), data_dir=str(data))
    refs = {}
    for name in ("simulate", "camera"):
        outputs, ran = execute_stage(STAGES[name], spec, {i: refs[i] for i in STAGES[name].inputs})
        assert ran
        refs.update(outputs)
    return data


@pytest.fixture
def run_spec(camera_data, tmp_path, monkeypatch) -> RunSpec:
    """A copy of the data dir, and a pipeline process that shows the run's paths everywhere a
    stage's code could look: its arguments, its environment and its working directory."""
    data = tmp_path / "data"
    shutil.copytree(camera_data, data)
    monkeypatch.setattr(sys, "argv", ["knoxel", "run", str(SCENARIO), "--data", str(data)])
    monkeypatch.setenv("KNOXEL_DATA", str(data))
    monkeypatch.setenv("RUN_FOLDER", str(data))  # a name the child cannot know: dropped by its value
    monkeypatch.chdir(data)
    return RunSpec(scenario_path=str(SCENARIO), data_dir=str(data))


def _refs(spec: RunSpec, names) -> dict:
    return {n: spec.store.current(n) for n in names}


def test_the_real_learning_stages_run_in_one_sealed_child(run_spec):
    from knoxel.learn.sealed.runner import learner

    refs = _refs(run_spec, ("frames", "objects"))
    hide = (run_spec.data_dir, run_spec.scenario_path)
    started = []  # the flow's hook (it imports the planning code meanwhile): once, when the child starts
    with learner(on_start=lambda: started.append(os.getpid())) as child:
        before = child.run("tests.guarantees.sealed_probes:report", "report", {}, {}, {}, hide)
        for name in LEARNING:
            outputs, ran = execute_stage(STAGES[name], run_spec, {i: refs[i] for i in STAGES[name].inputs})
            assert ran, name
            refs.update(outputs)
        after = child.run("tests.guarantees.sealed_probes:report", "report", {}, {}, {}, hide)
    assert before["pid"] == after["pid"] != os.getpid()  # one child for the five stages, not this process
    assert started == [os.getpid()]
    assert {"knoxel.perception.keyframes", "knoxel.perception.knoxels", "knoxel.learn.stages", "knoxel.learn.grounding"} <= set(after["modules"])
    assert not [m for m in after["modules"] if _forbidden(m) or m.split(".")[0] == "prefect"]
    assert after["argv"] == after["orig_argv"] == ["knoxel-learner"]
    assert Path(after["cwd"]).name.startswith("knoxel-learner-") and after["cwd_files"] == []
    assert Path(after["cwd"]).resolve() != Path.cwd().resolve()
    env = after["environ"]
    assert not [k for k in env if k.startswith(("KNOXEL", "PREFECT")) or k == "RUN_FOLDER"]
    assert not [k for k, v in env.items() if run_spec.data_dir in v or run_spec.scenario_path in v]
    assert env.get("PWD") == after["cwd"] and "OLDPWD" not in env
    assert "HOME" in env  # stripped of the run's places, not emptied
    _learns_what_the_learning_code_learns_in_process(run_spec, refs)


def _learns_what_the_learning_code_learns_in_process(run_spec: RunSpec, refs: dict) -> None:
    """The sealed stages' outputs against the same library calls made in this process."""
    from knoxel.config import load_config
    from knoxel.perception.keyframes import extract_keyframes
    from knoxel.perception.knoxels import build_knoxels
    from knoxel.learn.grounding import ground_concepts
    from knoxel.learn.stages import clusters_table, search_tables

    store, config = Store(run_spec.data_dir), load_config()
    frames, objects = store.load(refs["frames"]), store.load(refs["objects"])
    _, keyframes = extract_keyframes(frames, config.keyframes, objects)
    top = config.sim.desk_height
    origins = {d.id: (float(d.xy[0]), float(d.xy[1]), top) for d in run_spec.scenario.desks}
    knoxels = build_knoxels(keyframes, objects, origins)
    projections, memberships = search_tables(knoxels, config.learn)
    concepts = ground_concepts(clusters_table(knoxels, projections, memberships), config.learn)
    for name, mine in (("keyframes", keyframes), ("knoxels", knoxels), ("concepts", concepts)):
        theirs = store.load(refs[name])
        pd.testing.assert_frame_equal(theirs.reset_index(drop=True), mine.reset_index(drop=True), check_dtype=False)
    assert len(concepts) > 0


def test_a_cached_learning_stage_spawns_no_child(run_spec):
    from knoxel.learn.sealed import runner

    refs = _refs(run_spec, ("frames", "objects"))
    inputs = {i: refs[i] for i in STAGES["keyframes"].inputs}
    execute_stage(STAGES["keyframes"], run_spec, inputs)
    started = []
    with runner.learner(on_start=lambda: started.append(1)) as child:
        _, ran = execute_stage(STAGES["keyframes"], run_spec, inputs)
        assert not ran and child._child is None
    assert started == []  # nothing is imported ahead for planning a cached learner never started


# ------------------------------------------------------------------ the five ways out, planted
ESCAPES = {
    # probe: (the error it meets in the sealed learner, and what that error says)
    "via_closure": (LookupError, "no store in the context's closure"),
    "via_data_dir": (LookupError, "no data dir in sys.argv"),
    "via_scenario": (LookupError, "no scenario file in sys.argv"),
    "via_simulator": (ImportError, "the sealed learner may not import knoxel.sim"),
    "via_stack": (LookupError, "no run spec on the stack"),
    # not among the five: the pipeline's process as /proc shows it (its command line names the run)
    "via_parent_process": (PermissionError, "may not look into another process"),
}


def _probe_stage(probe: str, sealed: bool) -> Stage:
    real = STAGES["keyframes"]
    return Stage(name="keyframes", inputs=real.inputs, outputs=real.outputs, config=real.config,
                 run=getattr(probes, probe), sealed=sealed)


@pytest.mark.parametrize("probe", sorted(ESCAPES))
def test_each_way_out_reaches_the_truth_in_process_and_not_in_the_sealed_learner(probe, run_spec):
    inputs = _refs(run_spec, STAGES["keyframes"].inputs)
    with pytest.raises(probes.Reached):  # the control: the way is open where the pipeline runs
        execute_stage(_probe_stage(probe, sealed=False), run_spec, inputs)
    error, says = ESCAPES[probe]
    with pytest.raises(error, match=says) as raised:
        execute_stage(_probe_stage(probe, sealed=True), run_spec, inputs)
    assert not isinstance(raised.value, probes.Reached)
    assert Store(run_spec.data_dir).versions("omus") == []  # nothing was written


def test_a_stage_that_removes_the_import_guard_still_cannot_import_the_simulator(run_spec):
    """The guard is an audit hook: stage code can clear ``sys.meta_path`` additions and
    ``sys.modules``, not the hook."""
    from knoxel.learn.sealed.runner import run_sealed

    with pytest.raises(ImportError, match="may not import knoxel.sim"):
        run_sealed("tests.guarantees.sealed_probes:via_simulator_unguarded", "keyframes", {}, {}, {})


# ------------------------------------------------------------------ the planning code imported ahead
@pytest.mark.slow  # two real flow runs of the learning stages
@pytest.mark.parametrize("until, ahead", [("domain", 1), ("concepts", 0)])
def test_the_flow_imports_the_planning_code_ahead_only_for_a_run_that_plans(until, ahead, run_spec, prefect_server,
                                                                          monkeypatch):
    """When a learning stage really runs, flow ``run`` starts importing the later stages' code on a
    thread (``import_ahead``) and waits for it before they run; a run that stops at learning does not."""
    from knoxel.flows import run as flow_module

    started, joined = [], []
    real = flow_module.import_ahead

    def recorded():
        thread = real()
        started.append(thread)
        return thread

    real_join = flow_module._join
    monkeypatch.setattr(flow_module, "import_ahead", recorded)
    monkeypatch.setattr(flow_module, "_join", lambda threads: (real_join(threads), joined.append(
        [t.is_alive() for t in threads])))
    trace = flow_module.run(run_spec, until=until, start="keyframes")
    assert {r.stage: r.state for r in trace.results}["concepts"] == "Completed"
    assert len(started) == ahead
    if ahead:
        assert joined and joined[0] == [False]  # done before the first stage after learning
        assert {"unified_planning", "knoxel.planning.planners"} <= set(sys.modules)
