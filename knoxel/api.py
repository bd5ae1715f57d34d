"""knoxel from Python: run a scenario, read any artifact, hand a data dir to Kedro.

The same flows, store and shared Prefect server as the command line; nothing is printed
unless ``verbose=True``. Tables come back as pandas DataFrames, the outcome as an ``Outcome``.

    import knoxel
    result = knoxel.run("experiment1", data="data/e1", overrides={"vision.sigma": 0.005})
    result.concepts, result.plan, result.outcome.goal_satisfied
    knoxel.load("data/e1")["knoxels"]          # the current version of any artifact
    knoxel.kedro_catalog("data/e1").load("concepts")
"""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import knoxel.service.prefect_env  # noqa: F401  (Prefect's settings before Prefect is imported)

if TYPE_CHECKING:
    import pandas as pd
    from kedro.io import DataCatalog

    from knoxel.store import ArtifactRef, Store


@dataclass(frozen=True)
class Outcome:
    """The reproduction's outcome (the fields of `knoxel show outcome --json`)."""

    goal_satisfied: bool          # the goal holds as the learning robot perceives the final scene
    goal_satisfied_truth: bool    # the goal holds by the simulator's exact final poses
    relations: int                # relations of the learned kinds in the final scene, as perceived
    plan_length: int
    plan_cost: float
    planner: str | None
    optimal: bool | None          # the plan is proven optimal
    replans: int
    record: Mapping[str, Any]     # the whole record, every field

    @classmethod
    def of(cls, record: Mapping[str, Any]) -> "Outcome":
        return cls(goal_satisfied=bool(record.get("goal_satisfied")),
                   goal_satisfied_truth=bool(record.get("goal_satisfied_truth")),
                   relations=int(record.get("relations") or 0), plan_length=int(record.get("plan_length") or 0),
                   plan_cost=float(record.get("plan_cost") or 0.0), planner=record.get("planner"),
                   optimal=record.get("optimal"), replans=int(record.get("replans") or 0), record=dict(record))

    @property
    def reached(self) -> bool:
        """The goal holds both as perceived and by the truth."""
        return self.goal_satisfied and self.goal_satisfied_truth


class DataDir:
    """A data dir's artifacts: ``d["frames"]`` is the current version, ``d.read(name, version)`` any.

    "Current" is what the commands show: the version the most recent run (a whole run or a
    single stage) used or made, else the newest on disk."""

    def __init__(self, data: str | Path):
        from knoxel.store import Store

        self.path = Path(data)
        self.store: Store = Store(self.path)

    def ref(self, name: str, version: str | None = None) -> "ArtifactRef":
        return self.store.current(name, version)

    def read(self, name: str, version: str | None = None) -> Any:
        """An artifact's version: a DataFrame for a table, a PIL image, text or a dict otherwise.

        Read as `knoxel show` reads it (``Store.peek``): its checksum checked, a table with plain
        pandas; its schema was checked when it was written, and pandera's import costs seconds."""
        return self.store.peek(self.ref(name, version))

    def __getitem__(self, name: str) -> Any:
        return self.read(name)

    def versions(self, name: str) -> list[str]:
        """Every version of ``name`` on disk, oldest first."""
        return self.store.versions(name)

    def manifest(self, name: str, version: str | None = None) -> dict[str, Any]:
        """How a version was made: input versions, parameters, code version, time."""
        return self.store.manifest(self.ref(name, version))

    @property
    def artifacts(self) -> list[str]:
        """The artifacts of the catalog that have a version here."""
        return [e.name for e in self.store.catalog if self.store.versions(e.name)]

    @property
    def outcome(self) -> Outcome:
        return Outcome.of(self.read("outcome"))

    def __repr__(self) -> str:
        return f"DataDir({str(self.path)!r}: {len(self.artifacts)} artifacts)"


@dataclass(frozen=True)
class RunResult:
    """What ``knoxel.run`` did: each stage's state and the run's main artifacts.

    The tables are read when first asked for (and kept): a run whose caller wants only the
    outcome costs what the command line costs, without pandas' import."""

    data: DataDir
    outcome: Outcome | None
    verdict: Mapping[str, bool] | None  # the scenario's judging rule (docs/scenarios.md), when it has `expect`
    trace: Any = field(repr=False)     # the flow's trace: each stage's result and the versions it used or made

    @cached_property
    def stages(self) -> "pd.DataFrame":
        """stage, state (Completed | Cached | Failed | Skipped), seconds."""
        import pandas as pd

        return pd.DataFrame([{"stage": r.stage, "state": r.state, "seconds": round(r.seconds, 3)}
                             for r in self.trace.results], columns=["stage", "state", "seconds"])

    @cached_property
    def concepts(self) -> "pd.DataFrame | None":
        """None when the run stopped before the stage (so for goals and plan)."""
        return self._table("concepts")

    @cached_property
    def goals(self) -> "pd.DataFrame | None":
        return self._table("goals")

    @cached_property
    def plan(self) -> "pd.DataFrame | None":
        return self._table("plan")

    def _table(self, name: str):
        # as `knoxel show` reads it: checksum checked, no schema import (DataDir.read)
        refs = self.trace.refs
        return self.data.store.peek(refs[name]) if name in refs else None

    @property
    def passed(self) -> bool:
        return bool(self.verdict and self.verdict.get("passed"))


def load(data: str | Path) -> DataDir:
    """The artifacts of a data dir (see ``DataDir``); a path that is no knoxel data dir is an ``InputError``."""
    from knoxel.errors import InputError
    from knoxel.store import RUNS

    path = Path(data)
    if not path.is_dir():
        raise InputError(f"{path}: no such data dir" if not path.exists() else f"{path}: not a folder, so no data dir")
    d = DataDir(path)
    # a data dir has run records or an artifact's folder: anything else is the wrong path, not an empty result
    if not (d.store.root / RUNS).is_dir() and not any(d.store.artifact_dir(e.name).is_dir() for e in d.store.catalog):
        raise InputError(f"{path}: not a knoxel data dir (no artifacts, no run records)")
    return d


def run(scenario: str | Path, data: str | Path = "data", overrides: Mapping[str, Any] | None = None,
        seed: int | None = None, until: str | None = None, verbose: bool = False) -> RunResult:
    """Run ``scenario`` (a file, or a shipped scenario's name) end to end into ``data``.

    ``overrides``: parameters as ``{"section.name": value}`` (`knoxel params` lists them);
    ``seed`` replaces the scenario's; ``until`` stops after that stage. A stage that fails
    raises its error (a ``knoxel.errors.KnoxelError``); a goal not reached is in the result's
    ``outcome`` and ``verdict``, as for a sweep. Uses the shared background Prefect server (or
    ``PREFECT_API_URL``) as the command line does."""
    from knoxel.config import load_config
    from knoxel.errors import InputError
    from knoxel.store.resources import scenario_file
    from knoxel.scenario import load_scenario

    path = scenario_file(Path(scenario))
    scen = load_scenario(path)  # bad input stops here, before anything is written
    load_config(dict(overrides or {}))
    from knoxel.tasks import ORDER, RunSpec

    if until is not None and until not in ORDER:
        raise InputError(f"until={until!r}: unknown stage; stages: {', '.join(ORDER)}")
    spec = RunSpec(scenario_path=str(path), data_dir=str(data), overrides=dict(overrides or {}), seed=seed)
    from knoxel.service.prefect_server import connect

    connect()
    from knoxel.flows.run import run_on_store

    quiet = contextlib.nullcontext() if verbose else _silenced()
    with quiet:
        trace = run_on_store(spec, until)  # a lost server loses nothing: the result is the work's
    return _result(DataDir(data), trace, scen.reproduction.expect)


def _result(data: DataDir, trace, expect) -> RunResult:
    from knoxel.report import views

    refs, store = trace.refs, data.store
    kept = views.recorded_facts(store, refs)  # as the command line's summary: a warm run reads no table
    facts = json.loads(kept["facts"]) if kept else None
    record = store.peek(refs["outcome"]) if "outcome" in refs else None
    verdict = None
    if expect is not None and "concepts" in refs:
        from knoxel.evaluation.judge import judge

        learned = facts["concepts"] if facts else views.concepts(store, refs["concepts"]).records
        verdict = judge(learned, record, expect)
    return RunResult(data=data, outcome=Outcome.of(record) if record is not None else None, verdict=verdict,
                     trace=trace)


@contextlib.contextmanager
def _silenced():
    """No progress bars and no stray prints from the libraries a run calls."""
    import os

    old = os.environ.get("KNOXEL_PROGRESS")
    os.environ["KNOXEL_PROGRESS"] = "0"
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        if old is None:
            os.environ.pop("KNOXEL_PROGRESS", None)
        else:
            os.environ["KNOXEL_PROGRESS"] = old


def kedro_catalog(data: str | Path, current: bool = True) -> "DataCatalog":
    """A Kedro ``DataCatalog`` over a data dir, built from ``catalog.yaml``.

    Every dataset is versioned (knoxel's layout is Kedro's: ``<data>/<filepath>/<version>/<file>``).
    With ``current`` (the default) each dataset loads the version knoxel treats as current
    (``DataDir``), which after a single-stage rerun with other parameters need not be the newest
    on disk; ``current=False`` gives Kedro's own rule, the newest version."""
    from kedro.io import DataCatalog

    d = DataDir(data)
    config = {e.name: dict(e.kedro, filepath=str(d.path / e.kedro["filepath"]), versioned=True)
              for e in d.store.catalog}
    versions = {name: d.ref(name).version for name in d.artifacts} if current else None
    return DataCatalog.from_config(config, load_versions=versions)
