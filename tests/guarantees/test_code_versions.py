"""Point 1 of issue 14: a stage's code version covers every project module it can run.

The test edits each project module in a temporary copy of the project and checks, through
the product's own cache-key computation on that copy, that exactly the stages that can run
the module, and the stages downstream of them, would rerun. "Can run" is computed here
independently of the product: from the compiled bytecode's IMPORT_NAME instructions (the
product reads the source's ``ast``), with the same rule for packages (a package passed
through on the way to a module contributes its own ``__init__`` and the modules whose names
its top-level code loads, not its mere re-exports).
One real ``knoxel run`` on the copy checks the wiring end to end.
"""

from __future__ import annotations

import dis
import inspect
import json
from pathlib import Path

import pytest

from knoxel.tasks import ORDER, STAGES
from knoxel.store import ArtifactRef
from tests.support import ROOT
from tests.guarantees.copies import PACKAGES, copy_project, knoxel_in, source_file

# ------------------------------------------------------------------ the test's own import graph
def _file_of(name: str, root: Path) -> Path | None:
    return source_file(name, root)


def _bytecode_imports(path: Path, package: str) -> set[str]:
    """Module names the compiled code's IMPORT_NAME instructions can load (nested code too)."""
    found: set[str] = set()
    todo = [compile(path.read_text(), str(path), "exec")]
    while todo:
        code = todo.pop()
        todo.extend(c for c in code.co_consts if hasattr(c, "co_code"))
        instrs = list(dis.get_instructions(code))
        for i, ins in enumerate(instrs):
            if ins.opname != "IMPORT_NAME":
                continue
            level, fromlist = instrs[i - 2].argval, instrs[i - 1].argval
            name = ins.argval
            if level:
                parent = package.rsplit(".", level - 1)[0] if level > 1 else package
                name = f"{parent}.{name}" if name else parent
            found.add(name)
            for item in fromlist or ():
                if item != "*":
                    found.add(f"{name}.{item}")
    return found


def _resolve(name: str, level: int, package: str) -> str:
    if not level:
        return name
    parent = package.rsplit(".", level - 1)[0] if level > 1 else package
    return f"{parent}.{name}" if name else parent


COMPREHENSIONS = ("<listcomp>", "<dictcomp>", "<setcomp>", "<genexpr>")


def _bytecode_run_at_import(path: Path, package: str) -> set[str]:
    """Modules whose imported names the module's top-level code (and its class bodies and
    comprehensions, which run at import; not function bodies) loads."""
    top = compile(path.read_text(), str(path), "exec")
    bound: dict[str, set[str]] = {}
    instrs = list(dis.get_instructions(top))
    module = None
    for i, ins in enumerate(instrs):
        if ins.opname == "IMPORT_NAME":
            module = _resolve(ins.argval, instrs[i - 2].argval, package)
            if i + 1 < len(instrs) and instrs[i + 1].opname == "STORE_NAME":  # import a.b (binds a)
                bound.setdefault(instrs[i + 1].argval, set()).add(module)
        elif ins.opname == "IMPORT_FROM" and instrs[i + 1].opname == "STORE_NAME":
            bound.setdefault(instrs[i + 1].argval, set()).update({module, f"{module}.{ins.argval}"})
    used: set[str] = set()
    todo = [top]
    while todo:
        code = todo.pop()
        used |= {ins.argval for ins in dis.get_instructions(code) if ins.opname in ("LOAD_NAME", "LOAD_GLOBAL")}
        todo += [c for c in code.co_consts if hasattr(c, "co_code")
                 and (not c.co_flags & inspect.CO_OPTIMIZED or c.co_name in COMPREHENSIONS)]
    return {m for name in used for m in bound.get(name, ())}


def _runs(module: str, root: Path) -> set[Path]:
    """Files of the project modules ``module`` can execute."""
    files: dict[str, Path] = {}
    followed: set[str] = set()
    todo = [(module, True)]
    while todo:
        name, follow = todo.pop()
        f = _file_of(name, root)
        if f is None or name in followed or (name in files and not follow):
            continue
        files[name] = f
        parts = name.split(".")
        todo += [(".".join(parts[:k]), False) for k in range(1, len(parts))]
        pkg = name if f.name == "__init__.py" else name.rpartition(".")[0]
        if follow:
            followed.add(name)
            todo += [(n, True) for n in _bytecode_imports(f, pkg)]
        else:  # a package passed through: what its own top-level code uses
            todo += [(n, True) for n in _bytecode_run_at_import(f, pkg)]
    return {f.resolve() for f in files.values()}


def _downstream(direct: set[str]) -> set[str]:
    """``direct`` and every stage that reads (transitively) an artifact one of them writes."""
    writer = {artifact: name for name, stage in STAGES.items() for artifact in stage.outputs}  # as declared
    result = set(direct)
    for name in ORDER:  # pipeline order: every writer comes before its readers
        if any(writer.get(i) in result for i in STAGES[name].inputs):
            result.add(name)
    return result


# ------------------------------------------------------------------ the checks
@pytest.fixture(scope="module")
def project_copy(tmp_path_factory) -> Path:
    return copy_project(tmp_path_factory.mktemp("project"))


def _keys(root: Path) -> dict[str, str]:
    refs = {}
    return {name: stage.cache_key(None, refs, {}, root=root) for name, stage in STAGES.items()}


def _edit(path: Path) -> bytes:
    old = path.read_bytes()
    path.write_bytes(old + b"\n# edited by the code-version test\n")
    return old


@pytest.mark.slow  # every stage's key computed again for each of 100+ module edits: 50 s
def test_every_module_edit_reruns_exactly_the_stages_that_run_it(project_copy):
    root = project_copy.resolve()
    # a stage declared in one module whose code is in another (a sealed one) runs both
    stage_files = {name: _runs(STAGES[name].module or STAGES[name].run.__module__, root) for name in ORDER}
    base = _keys(root)
    modules = sorted({p.resolve() for pkg in PACKAGES for p in (root / pkg).rglob("*.py")})
    assert len(modules) > 60
    reached = 0
    for path in modules:
        old = _edit(path)
        try:
            changed = {name for name, key in _keys(root).items() if key != base[name]}
        finally:
            path.write_bytes(old)
        expected = {name for name, files in stage_files.items() if path in files}
        rel = path.relative_to(root)
        assert changed == expected, f"{rel}: cache key changed for {sorted(changed)}, expected {sorted(expected)}"
        assert _downstream(changed) == _downstream(expected)
        reached += bool(expected)
    assert _keys(root) == base
    assert 30 < reached < len(modules)  # the graph is neither empty nor everything


# A hand-checked table: module -> the stages whose own code version must change.
# (The examples: the outcome perceives relations through planning.problem; the
# learning robot looks through sim.camera and judges effects with relations; the scene is
# built with the robot and the simulator's parameters.)
TABLE = {
    # the domain is written from the problem's task (it declares only the types the problem has objects of)
    "knoxel/planning/problem.py": {"domain", "problem", "plan", "execute", "outcome"},
    # the measured camera's module set: the simulator records body states for it, the camera stage renders
    "knoxel/sim/camera.py": {"simulate", "camera", "scene", "execute"},
    "knoxel/space/relations.py": {"knoxels", "projections", "clusters", "concepts", "domain", "problem", "plan", "execute",
                            "outcome"},
    # the camera stage rebuilds the demonstration's robot to render it
    "knoxel/sim/robot.py": {"simulate", "camera", "scene", "execute"},
    "knoxel/evaluation/outcome.py": {"outcome"},
    # the simulator's modules take pybullet from it; knoxel/sim/__init__.py no longer calls it (lazy package)
    "knoxel/sim/_quiet.py": {"simulate", "camera", "scene", "execute"},
    # every stage loads the config, whose parameter modules sit in lazy packages: their __init__ runs it
    "knoxel/_lazy.py": set(ORDER),
    "knoxel/perception/keyframe_params.py": set(ORDER),  # the config's keyframes section
    # imported only inside a function (the stage's run, not at the top of any module): still counts
    "knoxel/perception/keyframes.py": {"keyframes"},
    "knoxel/planning/planners.py": {"plan", "execute"},
    # re-exported by a lazy package (PEP 562) and imported from it inside the stages' run functions
    "knoxel/sim/reproduction.py": {"simulate", "camera", "scene", "execute"},
    "knoxel/execution/executor.py": {"execute"},
    "knoxel/learn/words.py": {"concepts"},
    "knoxel/cli/__init__.py": set(),
    "knoxel/report/html.py": set(),
    "flows/run.py": set(),
}


@pytest.mark.parametrize("module", sorted(TABLE))
def test_hand_checked_modules(project_copy, module):
    base = _keys(project_copy)
    old = _edit(project_copy / module)
    try:
        changed = {name for name, key in _keys(project_copy).items() if key != base[name]}
    finally:
        (project_copy / module).write_bytes(old)
    assert changed == TABLE[module]


def test_no_hand_written_module_list_remains():
    for name, stage in STAGES.items():
        assert not hasattr(stage, "code"), f"stage {name} still declares its code by hand"


def _run(root: Path, data: Path, until: str) -> dict[str, str]:
    proc = knoxel_in(root, "run", "scenarios/experiment1.yaml", "--data", str(data), "--until", until)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    record = json.loads(max((data / "runs").glob("*.json"), key=lambda p: p.stat().st_mtime_ns).read_text())
    return {s["stage"]: s["state"] for s in record["stages"]}


@pytest.mark.slow
def test_a_real_run_reruns_the_stage_whose_code_changed(project_copy, tmp_path, prefect_server):
    """knoxel/figures/__init__.py is executed by the keyframes stage (it draws the speed
    figure) and was in no hand-written list: editing it must rerun keyframes, not the
    simulation or the camera."""
    data = tmp_path / "data"
    first = _run(project_copy, data, "keyframes")
    assert [first[s] for s in ("simulate", "camera", "keyframes")] == ["Completed"] * 3
    module = project_copy / "knoxel" / "figures" / "__init__.py"
    old = _edit(module)
    try:
        second = _run(project_copy, data, "keyframes")
    finally:
        module.write_bytes(old)
    assert [second[s] for s in ("simulate", "camera", "keyframes")] == ["Cached", "Cached", "Completed"]


def test_a_remembered_code_version_follows_every_edit(project_copy):
    """Code versions are remembered across commands with each file's size and modification time;
    an edit that keeps the size (one character swapped) still changes the version."""
    from knoxel.tasks import _code

    stage = STAGES["outcome"]
    before = stage.code_version(project_copy)
    key = f"{project_copy.resolve()}|{stage.run.__module__}"
    assert _code._read_cache()[key]["version"] == before  # remembered for the next command
    assert stage.code_version(project_copy) == before
    path = project_copy / "knoxel" / "evaluation" / "outcome.py"
    old = path.read_bytes()
    i = old.index(b'"""') + 3  # the first character of the module's docstring
    path.write_bytes(old[:i] + (b"x" if old[i:i + 1] != b"x" else b"y") + old[i + 1:])
    try:
        assert path.stat().st_size == len(old)
        edited = stage.code_version(project_copy)
        assert edited != before
        assert edited == _code._hash(_code.module_closure(stage.run.__module__, project_copy))
    finally:
        path.write_bytes(old)
    assert stage.code_version(project_copy) == before
