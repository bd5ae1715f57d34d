"""A stage's code version, derived from the code it can run: no module list is written by hand.

The code version of a stage is a hash of the source of every project module its stage
module can execute: the closure of its project imports (at any depth, also the imports
inside functions, which is where stages import the core), together with the ``__init__``
of every package on the way (importing ``knoxel.sim.camera`` executes ``knoxel/sim/__init__.py``).
A package passed through on the way to one of its modules counts with its own source and
with the modules its own top-level code calls into (``knoxel/sim/__init__.py`` calls
``knoxel._lazy.lazy_exports``), but its mere re-exports are not followed: those modules are
never executed for the stage (``knoxel.config`` imports ``knoxel.execution.params``; the
executor, which ``knoxel/execution/__init__.py`` re-exports, is not code the simulator runs).
A package imported by name (``from knoxel.sim import build_reproduction``) is followed like a
module: to every module its re-exports name (a lazy package writes them as import statements
under ``if TYPE_CHECKING:``, which are read here like any other).
Package data is code too: a module that reads a file shipped beside it declares it once,
``PACKAGE_DATA = ("focal_colours.csv",)`` (names relative to the module's folder, string
literals or module-level string constants), and the file's bytes are part of the code version
of every stage that can run the module. ``tests/guarantees/test_package_data.py`` checks that
every data file in the package is declared.
Imports and declarations are read statically (``ast``), so an edit to any module or data file
a stage can reach changes the stage's cache key, and an edit anywhere else does not.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
from functools import lru_cache
from pathlib import Path

# The top-level package of this project; imports of anything else (the standard library,
# numpy, prefect, ...) are versioned by the environment, not by the code version.
PROJECT_PACKAGES = ("knoxel",)
# Subpackages whose source lies outside knoxel/ in the repo (pyproject.toml's package-dir, which
# a test checks this against): knoxel.tasks is tasks/ in the repo and knoxel/tasks/ installed.
PACKAGE_DIRS = {"knoxel.tasks": "tasks", "knoxel.flows": "flows", "knoxel.schemas": "schemas"}
DATA_DECLARATION = "PACKAGE_DATA"  # the module-level name that lists the data files a module reads
CACHE = "code-versions.json"  # code versions remembered across commands, in knoxel's state folder


def project_root() -> Path:
    """The folder that holds the project's packages (the repo, or site-packages)."""
    import knoxel

    return Path(knoxel.__file__).resolve().parent.parent


def module_file(name: str, root: Path) -> Path | None:
    """The source file of project module ``name`` under ``root``; None if it is not one."""
    parts = name.split(".")
    if parts[0] not in PROJECT_PACKAGES:
        return None
    bases = [root.joinpath(*parts)]
    mapped = PACKAGE_DIRS.get(".".join(parts[:2]))
    if mapped is not None:  # installed inside knoxel/, or in the repo's own folder
        bases.append(root.joinpath(mapped, *parts[2:]))
    for base in bases:
        for candidate in (base.with_suffix(".py"), base / "__init__.py"):
            if candidate.is_file():
                return candidate
    return None


@lru_cache(maxsize=4096)
def _imported_names(path: Path, mtime_ns: int, size: int, package: str) -> tuple[str, ...]:
    """Every module name an import statement in ``path`` may name (keyed on the file's stat)."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    names: list[str] = []
    for node in _statements(tree):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _base(node, package)
            names.append(base)
            # `from pkg import sub` may import the submodule pkg.sub
            names.extend(f"{base}.{alias.name}" for alias in node.names if alias.name != "*")
    return tuple(names)


def _statements(tree: ast.Module):
    """Every statement of the module at any depth (in functions, classes, branches, handlers).
    An import is a statement, so expressions, the bulk of a tree, need not be visited."""
    todo: list[ast.AST] = list(tree.body)
    while todo:
        node = todo.pop()
        yield node
        for name in ("body", "orelse", "finalbody", "handlers", "cases"):
            block = getattr(node, name, None)
            if isinstance(block, list):
                todo.extend(block)


def _base(node: ast.ImportFrom, package: str) -> str:
    if not node.level:
        return node.module or ""
    parts = package.split(".")
    base = ".".join(parts[: len(parts) - node.level + 1])
    return f"{base}.{node.module}" if node.module else base


def _executed_names(tree: ast.Module) -> set[str]:
    """Names the module's own top-level code uses when it is imported (function bodies run
    only when called; decorators, defaults, class bodies and comprehensions run at import)."""
    used: set[str] = set()
    todo: list[ast.AST] = [n for n in tree.body if not isinstance(n, (ast.Import, ast.ImportFrom))]
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            todo.extend(getattr(node, "decorator_list", []))
            todo.extend(node.args.defaults + [d for d in node.args.kw_defaults if d is not None])
            continue
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load):
            used.add(node.id)
        todo.extend(ast.iter_child_nodes(node))
    return used


@lru_cache(maxsize=4096)
def _imports_run_at_import(path: Path, mtime_ns: int, size: int, package: str) -> tuple[str, ...]:
    """The modules whose names ``path``'s top-level code uses: what a package passed through
    on the way to one of its modules really executes (``knoxel/sim/__init__.py`` calls
    ``lazy_exports`` from ``knoxel._lazy``)."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    used = _executed_names(tree)
    names: list[str] = []
    for node in tree.body:
        if isinstance(node, ast.Import):
            names.extend(a.name for a in node.names if (a.asname or a.name.split(".")[0]) in used)
        elif isinstance(node, ast.ImportFrom):
            base = _base(node, package)
            for a in node.names:
                if (a.asname or a.name) in used:
                    names.extend((base, f"{base}.{a.name}"))
    return tuple(names)


def _parents(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def module_closure(module: str, root: Path | None = None) -> dict[str, Path]:
    """Every project module ``module`` can execute, by name, with its file under ``root``."""
    root = Path(root) if root is not None else project_root()
    found: dict[str, Path] = {}
    followed: set[str] = set()
    not_project: set[str] = set()  # names already looked up and found to be no project module
    todo = [(module, True)]  # (name, follow its imports): only a package passed through is not followed
    while todo:
        name, follow = todo.pop()
        if name in followed or name in not_project or (name in found and not follow):
            continue
        path = found.get(name) or module_file(name, root)
        if path is None:
            not_project.add(name)
            continue
        found[name] = path
        todo.extend((parent, False) for parent in _parents(name))
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        st = path.stat()
        if follow:
            followed.add(name)
            todo.extend((imported, True) for imported in _imported_names(path, st.st_mtime_ns, st.st_size, package))
        else:  # passed through: only what its own top-level code calls into
            todo.extend((imported, True) for imported in _imports_run_at_import(path, st.st_mtime_ns, st.st_size, package))
    return found


@lru_cache(maxsize=4096)
def _declared_data(path: Path, mtime_ns: int, size: int) -> tuple[str, ...]:
    """The data files module ``path`` declares in ``PACKAGE_DATA`` (keyed on the file's stat)."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    strings: dict[str, str] = {}
    for node in tree.body:
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)):
            continue
        target, value = node.targets[0].id, node.value
        if isinstance(value, ast.Constant) and isinstance(value.value, str):
            strings[target] = value.value
        elif target == DATA_DECLARATION:
            if not isinstance(value, (ast.Tuple, ast.List)):
                raise ValueError(f"{path}: {DATA_DECLARATION} must be a tuple of file names")
            names = []
            for item in value.elts:
                if isinstance(item, ast.Constant) and isinstance(item.value, str):
                    names.append(item.value)
                elif isinstance(item, ast.Name) and item.id in strings:
                    names.append(strings[item.id])
                else:
                    raise ValueError(f"{path}: {DATA_DECLARATION}: {ast.unparse(item)} is not a file name "
                                     f"(a string, or a string constant defined above it)")
            return tuple(names)
    return ()


def data_files(closure: dict[str, Path]) -> dict[str, Path]:
    """The package data the modules of ``closure`` declare, as ``module:file`` -> its path."""
    out: dict[str, Path] = {}
    for name, path in closure.items():
        st = path.stat()
        for rel in _declared_data(path, st.st_mtime_ns, st.st_size):
            data = path.parent / rel
            if not data.is_file():
                raise FileNotFoundError(f"{path}: declares package data {rel}, which is not there ({data})")
            out[f"{name}:{rel}"] = data
    return out


def _hash(closure: dict[str, Path]) -> str:
    h = hashlib.sha256()
    for name, path in [*sorted(closure.items()), *sorted(data_files(closure).items())]:
        h.update(name.encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def _stats(closure: dict[str, Path]) -> dict[str, list[int]] | None:
    try:
        files = [*closure.values(), *data_files(closure).values()]
        return {str(p): [(st := p.stat()).st_mtime_ns, st.st_size] for p in files}
    except OSError:
        return None


def _unchanged(files: dict[str, list[int]]) -> bool:
    try:
        return all([(st := os.stat(f)).st_mtime_ns, st.st_size] == list(v) for f, v in files.items())
    except OSError:
        return False


def _cache_file() -> Path:
    from knoxel.service.prefect_env import prefect_home

    return prefect_home() / CACHE


_READ: dict[Path, tuple[tuple[int, int], dict]] = {}  # cache file -> (its stat when read, its entries)


def _read_cache() -> dict:
    """The remembered versions, parsed once per process while the file stays as it was read (a
    stage asks twice, for its key and as it starts, and a run has a dozen stages)."""
    path = _cache_file()
    try:
        st = path.stat()
        stamp = (st.st_mtime_ns, st.st_size)
        held = _READ.get(path)
        if held is not None and held[0] == stamp:
            return held[1]
        cache = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    _READ[path] = (stamp, cache)
    return cache


def _remember(key: str, entry: dict) -> None:
    path = _cache_file()
    # the entries of project copies since removed (a test's temporary folder) are dropped, so the
    # file holds the checkouts that exist rather than every one there ever was
    cache = {k: v for k, v in _read_cache().items() if Path(k.split("|", 1)[0]).is_dir()}
    cache[key] = entry
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(json.dumps(cache))
        os.replace(tmp, path)  # concurrent commands: the last complete write wins, none is torn
    except OSError:
        tmp.unlink(missing_ok=True)  # a read-only home only costs the walk next time


def code_version(module: str, root: Path | None = None) -> str:
    """A hash of the source of every project module ``module`` can execute and of the
    package data those modules declare.

    Remembered across commands (``CACHE`` in knoxel's state folder) with the size and
    modification time of every file it covers, as Python keeps its bytecode: any edit to one of
    them changes its stat and the version is computed again, so a warm command skips reading
    and parsing the stage's modules, not the check."""
    root = Path(root) if root is not None else project_root()
    key = f"{root.resolve()}|{module}"
    entry = _read_cache().get(key)
    if entry and _unchanged(entry["files"]):
        return entry["version"]
    closure = module_closure(module, root)
    before = _stats(closure)
    version = _hash(closure)
    # kept only if nothing it covers changed while it was computed (the walk reads the files too)
    if before is not None and module_closure(module, root) == closure and _stats(closure) == before:
        _remember(key, {"version": version, "files": before})
    return version
