"""What every stage has in common: its declaration, its cache key, and its Prefect task.

A stage is declared once (``Stage``): the artifacts it reads and writes, the parameters it
reads, and a function ``run(ctx) -> {artifact: data}``; the code it runs is found from its
module's imports and the package data they declare (``tasks._code``), never listed by hand.
Which stage writes an artifact and the order of the stages are derived from these
declarations (``tasks/__init__.py``). From a declaration ``prefect_task`` makes one typed
Prefect task that

- takes a ``RunSpec`` and the ``ArtifactRef``s of its inputs (never DataFrames),
- keys on the content hashes of its inputs + its declared parameters + its code version,
- loads inputs through the store, calls the pure code with exactly its declared parameters
  (``ConfigView``) — a ``sealed`` stage's in the sealed learner (``knoxel.learn.sealed``), a
  spawned process handed those tables and parameters only — commits the outputs atomically,
- returns the ``ArtifactRef``s of its outputs.

The store is the cache: a stage whose outputs for its key are in the data dir is never run
again, and Prefect reports it as Cached; Prefect itself caches nothing (``NO_CACHE``).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

from pydantic import BaseModel, ConfigDict

from knoxel._gc import older_objects_frozen
from knoxel.config import Config, load_config
from knoxel.config_view import ConfigView, SectionView, UndeclaredParameter  # noqa: F401  (re-exported)
from knoxel.errors import InputError
from knoxel.scenario import Scenario, load_scenario, scenario_fingerprint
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


def scenario_vision(spec: RunSpec) -> dict:
    """The scenario's ``vision`` values the configured camera reads: the measured camera has no use
    for ``sigma`` (eq. 2's noise), so a new sigma reruns nothing of it."""
    v = scenario_fingerprint(spec.scenario)["vision"]
    return v if spec.config.vision.model == "eq2" else {k: x for k, x in v.items() if k != "sigma"}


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
    config: "ConfigView"  # the parameters the stage declared, and no others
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


def _no_facts(_: Any) -> dict[str, Any]:
    return {}


@dataclass(frozen=True)
class Stage:
    """One stage of the pipeline, declared once: what it reads, writes and depends on.

    ``config`` names the parameters its code reads (``"learn.linkage"``, or ``"keyframes"`` for a
    whole section); they are in its cache key and are all its code gets (``ConfigView``).
    ``params`` computes the further facts of the run it depends on (desk places, the camera's
    noise) from a ``Known`` when it is blind, from the ``RunSpec`` otherwise.
    """

    name: str
    inputs: tuple[str, ...]
    run: Callable[[Any], dict[str, Any]]     # of a ``BlindContext`` when blind, of a ``StageContext`` otherwise
    outputs: tuple[str, ...] = ()
    config: tuple[str, ...] = ()
    params: Callable[[Any], dict[str, Any]] = _no_facts
    reads_scenario: bool = False
    reads_truth: bool = False
    description: str = ""
    # runs in the sealed learner (knoxel.learn.sealed): a spawned process handed its input tables
    # and declared parameters only; ``run`` must then be a module-level function there
    sealed: bool = False
    module: str = ""  # the module declaring the stage, when not its run's: its code version covers both

    @property
    def code_module(self) -> str:
        """The module whose import closure is the stage's code (``tasks._code``)."""
        return self.module or self.run.__module__

    @property
    def blind(self) -> bool:
        """A stage that neither drives the simulator nor evaluates: it learns, plans, or writes PDDL."""
        return not (self.reads_scenario or self.reads_truth)

    def config_view(self, spec: RunSpec) -> ConfigView:
        return ConfigView(self.name, spec.config, self.config)

    def parameters(self, spec: RunSpec) -> dict[str, Any]:
        """The stage's declared parameters and facts; a blind stage's facts come from what it may know only."""
        view = self.config_view(spec)
        facts = self.params(Known.of(spec.scenario, view) if self.blind else spec)
        values = view.values()
        clash = sorted(set(facts) & set(values))
        if clash:
            raise ValueError(f"stage {self.name}: facts {clash} have the names of declared parameters")
        return {**facts, **values}

    def context(self, spec: RunSpec, params: dict[str, Any], inputs: dict[str, ArtifactRef]):
        """The object the stage's ``run`` gets."""
        view = self.config_view(spec)
        if not self.blind:
            return StageContext(stage=self, spec=spec, params=params, inputs=dict(inputs), config=view)
        store = spec.store
        hidden = {e.name for e in store.catalog if e.evaluation_only}
        return BlindContext(self.name, params, view, blind_loader(self.name, inputs, hidden, store.load))

    def code_version(self, root: Path | None = None) -> str:
        """A hash of every project module the stage's module can execute and of the package
        data those modules declare (``tasks._code``); ``root`` is the folder holding the
        project's packages (default: this one)."""
        return code_version(self.code_module, root)

    def cache_key(self, spec: RunSpec | None, inputs: dict[str, ArtifactRef], params: dict[str, Any],
                  root: Path | None = None) -> str:
        """Of the *content* of its inputs (each version's content hash, kept in its manifest:
        no table is read), its parameters and its code: a rerun upstream that writes the same
        bytes again leaves this key, and so this stage, unchanged."""
        store = spec.store if inputs else None
        blob = json.dumps(
            {
                "stage": self.name,
                "inputs": {k: store.content_hash(v) for k, v in sorted(inputs.items())},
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
    found = store.find_run(stage.name, key, stage.outputs)
    if found is not None:
        return found, False
    ctx = stage.context(spec, params, inputs)
    for name in stage.inputs:
        if store.catalog[name].evaluation_only and not stage.reads_truth:
            raise PermissionError(f"stage {stage.name} may not read evaluation-only {name}")
    code = stage.code_version()  # the code as it was when the stage started
    started = time.time()
    with older_objects_frozen():  # knoxel._gc: full collections skip Prefect's and the imports' objects
        outputs = _run_sealed(stage, spec, params, inputs) if stage.sealed else stage.run(ctx)
    notes = {} if stage.blind else ctx.notes  # only a seeing stage (the simulator) reports facts of its run
    manifest = {
        "inputs": {k: v.version for k, v in inputs.items()},
        "input_content": {k: store.content_hash(v) for k, v in inputs.items()},
        "params": params,
        "code_version": code,
        "cache_key": key,
        "seconds": round(time.time() - started, 3),
        "scenario": spec.scenario_path,
        **({"notes": notes} if notes else {}),
    }
    return store.commit(stage.name, outputs, manifest, expected=stage.outputs), True


def _run_sealed(stage: Stage, spec: RunSpec, params: dict[str, Any], inputs: dict[str, ArtifactRef]) -> dict[str, Any]:
    """A sealed stage's outputs: its inputs are loaded here and handed, with its declared
    parameters, to the sealed learner, which runs its code (``knoxel.learn.sealed``)."""
    from knoxel.learn.sealed.runner import run_sealed

    if not stage.blind or "<" in stage.run.__qualname__ or "." in stage.run.__qualname__:
        raise ValueError(f"stage {stage.name}: a sealed stage is blind and its run a module-level function")
    tables = {name: spec.store.load(ref) for name, ref in inputs.items()}
    return run_sealed(f"{stage.run.__module__}:{stage.run.__qualname__}", stage.name, params,
                      stage.config_view(spec).handed(), tables, hide=(spec.data_dir, spec.scenario_path))


def prefect_task(stage: Stage):
    """The Prefect task of a stage (see the module docstring).

    The store is the cache (``NO_CACHE``: Prefect keeps no key and no result of its own); a
    stage found there ends in a Completed state named Cached, which is what Prefect's UI shows."""
    from prefect import task
    from prefect.cache_policies import NO_CACHE
    from prefect.states import Completed

    def body(spec: RunSpec, inputs: dict[str, ArtifactRef]) -> dict[str, ArtifactRef]:
        refs, ran = execute_stage(stage, spec, inputs)
        if not ran:
            return Completed(data=refs, name="Cached", message="outputs already in the data dir")
        return refs

    body.__name__ = stage.name
    body.__doc__ = stage.description
    # the UI shows the stage's name for each task run, not a generated "camera-a1b"
    return task(body, name=stage.name, task_run_name=stage.name, cache_policy=NO_CACHE, persist_result=False,
                retries=0)
