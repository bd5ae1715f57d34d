"""One module per stage; each declares a ``Stage`` (see ``tasks._stage``).

Everything here is derived from those declarations, nothing is written by hand: the stages
are the modules of this package, ``WRITER`` says which stage writes each artifact (its
``outputs``), and ``ORDER`` is a topological order of the data dependencies (``graphlib``).
Among the stages ready at once, the one heading the longest chain still to come goes first,
so the demonstrations are learned from before the reproduction is looked at.
``TASKS`` holds their Prefect tasks (made on first use: reading declarations needs no Prefect).
"""

from __future__ import annotations

import pkgutil
from graphlib import TopologicalSorter
from importlib import import_module

from knoxel.tasks._stage import RunSpec, Stage, StageResult, prefect_task


def _discover() -> dict[str, Stage]:
    # A broken stage module is an error here: a pipeline that silently ran fewer stages could
    # report success. A missing one leaves an artifact without writer, which the catalog refuses.
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    stages = {name: import_module(f"{__name__}.{name}").STAGE for name in names}
    for name, stage in stages.items():
        if stage.name != name:
            raise ValueError(f"tasks/{name}.py declares a stage named {stage.name!r}")
    return stages


def writers(stages: dict[str, Stage]) -> dict[str, str]:
    """The stage that writes each artifact; an artifact two stages declare is an error."""
    out: dict[str, str] = {}
    for name, stage in stages.items():
        for artifact in stage.outputs:
            if artifact in out:
                raise ValueError(f"artifact {artifact!r} is declared as output by stages {out[artifact]} and {name}")
            out[artifact] = name
    return out


def dependencies(stages: dict[str, Stage], writer: dict[str, str]) -> dict[str, set[str]]:
    """For each stage, the stages that write its inputs."""
    deps = {}
    for name, stage in stages.items():
        unwritten = [i for i in stage.inputs if i not in writer]
        if unwritten:
            raise ValueError(f"stage {name} reads {', '.join(unwritten)}, which no stage writes "
                             f"(no module of tasks/ declares it among its outputs)")
        deps[name] = {writer[i] for i in stage.inputs}
    return deps


def _chain_lengths(deps: dict[str, set[str]]) -> dict[str, int]:
    """Per stage, the number of stages on the longest chain of readers after it."""
    readers: dict[str, set[str]] = {name: set() for name in deps}
    for name, before in deps.items():
        for b in before:
            readers[b].add(name)
    lengths: dict[str, int] = {}
    for name in reversed(list(TopologicalSorter(deps).static_order())):
        lengths[name] = max((lengths[r] + 1 for r in readers[name]), default=0)
    return lengths


def topological_order(deps: dict[str, set[str]]) -> list[str]:
    """The stages in an order where every writer comes before its readers (a cycle is
    ``graphlib.CycleError``); ties go to the longest chain ahead, then the name."""
    sorter = TopologicalSorter(deps)
    sorter.prepare()
    lengths = _chain_lengths(deps)
    ready: set[str] = set()
    order: list[str] = []
    while sorter.is_active():
        ready |= set(sorter.get_ready())
        best = min(ready, key=lambda n: (-lengths[n], n))
        ready.remove(best)
        order.append(best)
        sorter.done(best)
    return order


def upstream(name: str) -> set[str]:
    """Stage ``name`` and every stage whose outputs it needs, at any depth."""
    found, todo = set(), [name]
    while todo:
        n = todo.pop()
        if n not in found:
            found.add(n)
            todo.extend(DEPENDENCIES[n])
    return found


_UNORDERED = _discover()
WRITER: dict[str, str] = writers(_UNORDERED)
DEPENDENCIES: dict[str, set[str]] = dependencies(_UNORDERED, WRITER)
ORDER: list[str] = topological_order(DEPENDENCIES)
STAGES: dict[str, Stage] = {name: _UNORDERED[name] for name in ORDER}

_TASKS: dict = {}


def __getattr__(name: str):
    if name == "TASKS":  # Prefect is imported only by what runs a stage
        if not _TASKS:
            _TASKS.update({n: prefect_task(stage) for n, stage in STAGES.items()})
        return _TASKS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["DEPENDENCIES", "ORDER", "STAGES", "TASKS", "WRITER", "RunSpec", "Stage", "StageResult", "upstream"]
