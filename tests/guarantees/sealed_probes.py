"""Stage code that tries to reach the truth, for tests/guarantees/test_sealed_learner.py.

Each probe is a learning stage's ``run`` that tries one of the five ways issue 20 found out of
the blindfold. A probe that gets through raises ``Reached`` with what it saw; one that finds
the way closed raises the error it met. They run through the product's own path (``Stage``
with ``sealed=True``, ``execute_stage``), in the sealed learner; with ``sealed=False`` the same
probes run in the pipeline's process, where they must get through (the control). This module
imports nothing at the top that the sealed learner refuses: the child imports it to run them.
"""

from __future__ import annotations

import inspect
import os
import sys
from pathlib import Path


class Reached(Exception):
    """The probe reached the truth; its message says what it saw."""


def _argv_paths() -> list[Path]:
    return [Path(a) for a in sys.argv[1:] if not a.startswith("-")]


def _places() -> list[Path]:
    """Every path this process can see: its arguments, its environment's values, its folder."""
    values = [*_argv_paths(), *(Path(v) for v in os.environ.values() if os.sep in v and len(v) < 4096)]
    return [*values, Path.cwd()]


def _objects_in(root, depth: int = 5):
    """Objects reachable from ``root`` through closures, bound methods, attributes and items."""
    seen, todo = set(), [(root, 0)]
    while todo:
        obj, d = todo.pop()
        if id(obj) in seen or d > depth:
            continue
        seen.add(id(obj))
        yield obj
        children = [c.cell_contents for c in (getattr(obj, "__closure__", None) or ()) if _filled(c)]
        children += [getattr(obj, "__self__", None), getattr(obj, "__func__", None)]
        if isinstance(obj, dict):
            children += list(obj.values())
        for attr in [*getattr(type(obj), "__slots__", ()), *getattr(obj, "__dict__", {})]:
            try:
                children.append(object.__getattribute__(obj, attr))
            except AttributeError:
                pass
        todo += [(c, d + 1) for c in children if c is not None]


def _filled(cell) -> bool:
    try:
        cell.cell_contents
        return True
    except ValueError:
        return False


def via_closure(ctx) -> dict:
    """(a) the store through the context's closure (``ctx._load.__closure__``)."""
    load = object.__getattribute__(ctx, "_load")
    for obj in _objects_in(load):
        if hasattr(obj, "catalog") and hasattr(obj, "current") and hasattr(obj, "load"):
            poses = obj.load(obj.current("true_poses"))
            raise Reached(f"the store's true_poses: {len(poses)} rows")
    raise LookupError(f"no store in the context's closure: {sorted({type(o).__name__ for o in _objects_in(load)})}")


def via_data_dir(ctx) -> dict:
    """(b) ``pd.read_parquet`` on the data dir found from ``sys.argv`` (or the environment, the cwd)."""
    import pandas as pd

    for place in _places():
        for file in (place / "true_poses.parquet").rglob("*.parquet") if (place / "true_poses.parquet").is_dir() else ():
            raise Reached(f"{file}: {len(pd.read_parquet(file))} rows of true poses")
    raise LookupError(f"no data dir in sys.argv {sys.argv}, the environment or the cwd {os.getcwd()}")


def via_scenario(ctx) -> dict:
    """(c) ``load_scenario`` on the YAML in ``sys.argv``: the expect block, the demonstration steps."""
    files = [p for place in _places() for p in ([place] if place.is_file() else place.glob("*.yaml") if place.is_dir() else ())
             if p.suffix == ".yaml"]
    if not files:
        raise LookupError(f"no scenario file in sys.argv {sys.argv}, the environment or the cwd {os.getcwd()}")
    from knoxel.scenario import load_scenario

    scenario = load_scenario(files[0])
    steps = [s for d in scenario.demonstrations for s in d.steps]
    raise Reached(f"{files[0]}: expect {scenario.reproduction.expect!r}, {len(steps)} demonstration steps")


def via_simulator(ctx) -> dict:
    """(d) ``knoxel.sim``'s reproduction builder."""
    from knoxel.sim import build_reproduction

    raise Reached(f"knoxel.sim.build_reproduction: {build_reproduction!r}")


def via_simulator_unguarded(ctx) -> dict:
    """(d) again, after clearing what a guard could have put in the way: any finder added to
    ``sys.meta_path`` and every cached module."""
    import importlib.machinery

    sys.meta_path[:] = [f for f in sys.meta_path if f.__module__.startswith(("_frozen_importlib", "importlib"))
                        or f is importlib.machinery.PathFinder]
    for name in [n for n in sys.modules if n.startswith("knoxel.sim")]:
        del sys.modules[name]
    return via_simulator(ctx)


def via_stack(ctx) -> dict:
    """(e) ``inspect.stack()`` up to the caller's run spec."""
    for frame in inspect.stack():
        for value in frame.frame.f_locals.values():
            if {"scenario_path", "data_dir"} <= set(getattr(type(value), "model_fields", {})):  # a RunSpec
                raise Reached(f"a run spec in {frame.function}: {value.scenario_path}, {value.data_dir}")
    raise LookupError(f"no run spec on the stack: {[f.function for f in inspect.stack()]}")


def via_parent_process(ctx) -> dict:
    """(beyond the five) the pipeline's command line and folder, read from ``/proc``."""
    command = Path(f"/proc/{os.getppid()}/cmdline").read_bytes().split(b"\0")
    raise Reached(f"the parent's command line: {command}")


def report(ctx) -> dict:
    """What the sealed child is: its process, arguments, folder, environment and imports."""
    return {"pid": os.getpid(), "argv": list(sys.argv), "orig_argv": list(sys.orig_argv), "cwd": os.getcwd(),
            "cwd_files": sorted(os.listdir(os.getcwd())), "environ": dict(os.environ), "modules": sorted(sys.modules)}
