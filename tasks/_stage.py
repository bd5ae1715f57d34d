"""What every stage has in common: its declaration, its cache key, and its Prefect task.

A stage is declared once (``Stage``): the artifacts it reads, the parameters it depends on,
and a function ``run(ctx) -> {artifact: data}``; the code it runs is found from its module's
imports (``tasks._code``), never listed by hand. From that
declaration ``prefect_task`` makes one typed Prefect task that

- takes a ``RunSpec`` and the ``ArtifactRef``s of its inputs (never DataFrames),
- keys its cache on input versions + parameters + code version (+ the data dir),
- loads inputs through the store, calls the pure code, commits the outputs atomically,
- returns the ``ArtifactRef``s of its outputs.

The store is the source of truth for caching: Prefect reports a stage as Cached only when
the versions it would return are still in the data dir, and a stage whose outputs are in the
data dir is never run again, even if Prefect's own cache was wiped.
"""

from __future__ import annotations

import hashlib
import json
import time
import uuid
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

from pydantic import BaseModel, ConfigDict

from knoxel.config import Config, load_config
from knoxel.errors import InputError, KnoxelError
from knoxel.scenario import Scenario, load_scenario
from knoxel.store import ArtifactRef, Store
from knoxel.tasks._blind import BlindContext, Known, blind_loader
from knoxel.tasks._code import code_version


class RunSpec(BaseModel):
    """What a run is about: the scenario file, the data dir and parameter overrides."""

    model_config = ConfigDict(frozen=True)
    scenario_path: str
    data_dir: str
    overrides: dict[str, Any] = {}
    seed: int | None = None  # replaces the scenario's seed (regression sweeps over seeds)

    @cached_property
    def scenario(self) -> Scenario:
        scenario = load_scenario(self.scenario_path)
        return scenario if self.seed is None else scenario.model_copy(update={"seed": self.seed})

    @cached_property
    def config(self) -> Config:
        return load_config(self.overrides)

    @cached_property
    def store(self) -> Store:
        return Store(self.data_dir)

    def known(self) -> Known:
        """What a blind stage may know of this run (``tasks._blind``)."""
        return Known.of(self.scenario, self.config)


@dataclass
class StageContext:
    """What a sighted stage's ``run`` sees: its parameters and its inputs, loaded on demand.

    Only stages declared ``reads_scenario`` (the demonstrator, the simulator, the learning
    robot's world) get the scenario; only ``reads_truth`` stages may load evaluation-only
    artifacts. Every other stage is blind: it gets a ``BlindContext`` (``tasks._blind``),
    which holds neither the spec nor the store.
    """

    stage: "Stage"
    spec: RunSpec
    params: dict[str, Any]
    inputs: dict[str, ArtifactRef]
    # facts of this run a stage reports in its manifest (the simulator: attempts per demonstration)
    notes: dict[str, Any] = field(default_factory=dict)

    def load(self, name: str) -> Any:
        if name not in self.inputs:
            raise KeyError(f"stage {self.stage.name} did not declare input {name!r}")
        return self.spec.store.load(self.inputs[name])

    @property
    def scenario(self) -> Scenario:
        if not self.stage.reads_scenario:
            raise PermissionError(f"stage {self.stage.name} may not read the scenario")
        return self.spec.scenario

    @property
    def config(self) -> Config:
        return self.spec.config


@dataclass(frozen=True)
class Stage:
    """One stage of the pipeline, declared once."""

    name: str
    inputs: tuple[str, ...]
    params: Callable[[Any], dict[str, Any]]  # of a ``Known`` when blind, of the ``RunSpec`` otherwise
    run: Callable[[Any], dict[str, Any]]     # of a ``BlindContext`` when blind, of a ``StageContext`` otherwise
    reads_scenario: bool = False
    reads_truth: bool = False
    description: str = ""

    @property
    def blind(self) -> bool:
        """A stage that neither drives the simulator nor evaluates: it learns, plans, or writes PDDL."""
        return not (self.reads_scenario or self.reads_truth)

    def parameters(self, spec: RunSpec) -> dict[str, Any]:
        """The stage's parameters; a blind stage's are computed from what it may know only."""
        return self.params(spec.known() if self.blind else spec)

    def context(self, spec: RunSpec, params: dict[str, Any], inputs: dict[str, ArtifactRef]):
        """The object the stage's ``run`` gets."""
        if not self.blind:
            return StageContext(stage=self, spec=spec, params=params, inputs=dict(inputs))
        store = spec.store
        hidden = {e.name for e in store.catalog if e.evaluation_only}
        return BlindContext(self.name, params, spec.config, blind_loader(self.name, inputs, hidden, store.load))

    @property
    def outputs(self) -> list[str]:
        from knoxel.store import Catalog

        return Catalog().written_by(self.name)

    def code_version(self, root: Path | None = None) -> str:
        """A hash of every project module the stage's module can execute (``tasks._code``);
        ``root`` is the folder holding the project's packages (default: this one)."""
        return code_version(self.run.__module__, root)

    def cache_key(self, spec: RunSpec, inputs: dict[str, ArtifactRef], params: dict[str, Any],
                  root: Path | None = None) -> str:
        blob = json.dumps(
            {
                "stage": self.name,
                "inputs": {k: v.version for k, v in sorted(inputs.items())},
                "params": params,
                "code": self.code_version(root),
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:32]


class StageResult(BaseModel):
    """What a flow reports per stage: how it ended, what it wrote, how long it took."""

    stage: str
    state: str  # Completed | Cached | Failed | Skipped
    outputs: dict[str, ArtifactRef] = {}
    seconds: float = 0.0
    message: str = ""


def execute_stage(stage: Stage, spec: RunSpec, inputs: dict[str, ArtifactRef]) -> tuple[dict[str, ArtifactRef], bool]:
    """Run a stage (or find its earlier run); returns its output refs and whether it ran."""
    missing = set(stage.inputs) - set(inputs)
    if missing:
        raise InputError(f"stage {stage.name}: inputs not given: {sorted(missing)}")
    params = stage.parameters(spec)
    key = stage.cache_key(spec, inputs, params)
    store = spec.store
    found = store.find_run(stage.name, key)
    if found is not None:
        return found, False
    ctx = stage.context(spec, params, inputs)
    for name in stage.inputs:
        if store.catalog[name].evaluation_only and not stage.reads_truth:
            raise PermissionError(f"stage {stage.name} may not read evaluation-only {name}")
    code = stage.code_version()  # the code as it was when the stage started
    started = time.time()
    outputs = stage.run(ctx)
    notes = {} if stage.blind else ctx.notes  # only a seeing stage (the simulator) reports facts of its run
    manifest = {
        "inputs": {k: v.version for k, v in inputs.items()},
        "params": params,
        "code_version": code,
        "cache_key": key,
        "seconds": round(time.time() - started, 3),
        "scenario": spec.scenario_path,
        **({"notes": notes} if notes else {}),
    }
    return store.commit(stage.name, outputs, manifest), True


def prefect_task(stage: Stage):
    """The Prefect task of a stage (see the module docstring)."""
    from prefect import task
    from prefect.states import Completed

    def cache_key_fn(_ctx, parameters: dict[str, Any]) -> str | None:
        spec: RunSpec = parameters["spec"]
        inputs: dict[str, ArtifactRef] = parameters["inputs"]
        try:
            key = stage.cache_key(spec, inputs, stage.parameters(spec))
        except KnoxelError:
            return None
        scoped = hashlib.sha256(f"{Path(spec.data_dir).resolve()}|{key}".encode()).hexdigest()
        # Only a run whose versions are still in the data dir may be served from Prefect's cache.
        if spec.store.find_run(stage.name, key) is None:
            return f"{stage.name}-{scoped}-{uuid.uuid4().hex}"
        return f"{stage.name}-{scoped}"

    def body(spec: RunSpec, inputs: dict[str, ArtifactRef]) -> dict[str, ArtifactRef]:
        refs, ran = execute_stage(stage, spec, inputs)
        if not ran:
            return Completed(data=refs, name="Cached", message="outputs already in the data dir")
        return refs

    body.__name__ = stage.name
    body.__doc__ = stage.description
    return task(
        body,
        name=stage.name,
        task_run_name=stage.name,  # the UI shows the stage, not a generated "camera-a1b"
        cache_key_fn=cache_key_fn,
        persist_result=True,
        retries=0,
    )
