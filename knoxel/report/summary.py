"""What one run made, gathered from the store: the facts both the HTML report and the Prefect
artifacts (``flows/publish.py``) show.

A run is a mapping artifact name -> version (a run record's ``artifacts``, or a flow's
``Trace.refs``) plus its stage results. Anything the run did not make is *missing*, with the
reason (the stage that writes it was skipped, failed, or never ran); an artifact that cannot
be read (damaged, wrong schema) is missing with that error. Nothing here raises for a run
that stopped early.

A run's *facts* (its concepts, plan and outcome) depend only on the versions of
``FACT_ARTIFACTS``, which never change once written, and on this module's code: a run record
keeps them under ``summary`` (``facts()``), and a later run that reads the same versions (a
warm rerun, every stage Cached) takes them from there instead of loading the tables again
(``from_refs(..., earlier=...)``). The execution log is loaded only when asked for (the HTML
report shows it; the Prefect artifacts do not).
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

from knoxel.errors import InputError, KnoxelError
from knoxel.store import ArtifactRef, Store

from knoxel.tasks import ORDER as STAGE_ORDER  # every stage of the chain, in order (derived; imports no Prefect)

FIGURES = ["speed_plot", "concept_plot", "scene_before", "scene_after"]
FACT_ARTIFACTS = ("concepts", "goals", "plan", "outcome")  # what ``_gather`` reads


def slug(text: str) -> str:
    """Lowercase letters, digits and dashes only (Prefect's rule for artifact keys)."""
    s = re.sub(r"[^a-z0-9]+", "-", str(text).lower()).strip("-")
    return s or "run"


def _args(v: Any) -> list[str]:
    if isinstance(v, str):
        try:
            v = json.loads(v)
        except ValueError:
            return [v]
    try:
        return [str(a) for a in list(v)]
    except TypeError:
        return [str(v)]


def _json(v: Any) -> Any:
    if isinstance(v, str):
        try:
            return json.loads(v)
        except ValueError:
            return v
    return v


@dataclass
class Stage:
    stage: str
    state: str          # Completed | Cached | Stored (before `run --from`) | Failed | Skipped | missing
    seconds: float | None = None
    message: str = ""


@dataclass
class RunSummary:
    """The facts of one run, each None / empty when the run did not make it."""

    scenario: str
    scenario_path: str
    data_dir: Path
    refs: dict[str, ArtifactRef]
    stages: list[Stage]
    concepts: list[dict[str, Any]] = field(default_factory=list)
    plan: list[dict[str, Any]] = field(default_factory=list)
    outcome: dict[str, Any] | None = None
    problems: dict[str, str] = field(default_factory=dict)  # artifact -> why it could not be read
    store: Store | None = field(default=None, repr=False)
    _execution: list[dict[str, Any]] | None = field(default=None, repr=False)
    _facts_key: str | None = field(default=None, repr=False)  # its refs never change: computed once

    # -- building ---------------------------------------------------------------------
    @classmethod
    def from_refs(cls, store: Store, refs: Mapping[str, ArtifactRef | str], stages: list[Any] | None = None,
                  scenario: str | None = None, scenario_path: str = "",
                  earlier: Iterable[Mapping[str, Any] | None] = ()) -> "RunSummary":
        """Gather a run: ``refs`` maps artifact name -> ArtifactRef or version string; ``stages``
        are StageResults or their dicts (a run record's ``stages``). ``earlier``: facts kept by
        earlier runs (``facts()``); those with this run's ``facts_key`` are taken as they are."""
        refs = {n: (r if isinstance(r, ArtifactRef) else ArtifactRef(name=n, version=str(r)))
                for n, r in refs.items() if n in store.catalog.entries}
        s = cls(scenario=scenario or (Path(scenario_path).stem if scenario_path else "run"),
                scenario_path=scenario_path, data_dir=store.root, refs=refs, stages=_stages(stages or []),
                store=store)
        kept = next((f for f in earlier if f and f.get("key") == s.facts_key()), None)
        if kept is None:
            s._gather()
        else:
            facts = json.loads(kept["facts"])
            s.concepts, s.plan, s.outcome = facts["concepts"], facts["plan"], facts["outcome"]
        return s

    @classmethod
    def latest(cls, store: Store) -> "RunSummary":
        """The most recent run recorded in the data dir (InputError when there is none)."""
        runs = store.runs()
        if not runs:
            raise InputError(f"no run recorded in {store.root} (run `knoxel run SCENARIO --data {store.root}` first)")
        run = runs[-1]
        path = str(run.get("scenario") or "")
        return cls.from_refs(store, run.get("artifacts") or {}, run.get("stages") or [],
                             scenario=_scenario_name(store, run.get("artifacts") or {}, path), scenario_path=path)

    # -- facts kept in the run record ------------------------------------------------
    def facts_key(self) -> str:
        """What the facts are a function of: the versions of ``FACT_ARTIFACTS`` this run has and
        the code version of this module (``tasks._code``), so a changed extraction is not reused."""
        if self._facts_key is not None:
            return self._facts_key
        from knoxel.tasks._code import code_version

        versions = {n: self.refs[n].version for n in FACT_ARTIFACTS if n in self.refs}
        blob = json.dumps({"versions": versions, "code": code_version(__name__)}, sort_keys=True)
        self._facts_key = hashlib.sha256(blob.encode()).hexdigest()[:32]
        return self._facts_key

    def facts(self) -> dict[str, Any] | None:
        """The facts for a run record (JSON); None when an artifact could not be read, so that
        a run never inherits a reading problem."""
        if self.problems:
            return None
        # one JSON string: the run record is written with sorted keys, and the order of the
        # outcome's and of a concept's properties is the order they are shown in
        facts = json.dumps({"concepts": self.concepts, "plan": self.plan, "outcome": self.outcome})
        return {"key": self.facts_key(), "facts": facts}

    @property
    def execution(self) -> list[dict[str, Any]]:
        """The execution log's steps (loaded on first use)."""
        if self._execution is None:
            self._execution = []
            log = self.load("execution_log")
            if log is not None:
                for r in log.itertuples(index=False):
                    self._execution.append(dict(attempt=int(r.attempt), step=int(r.step), action=str(r.action),
                                                arguments=_args(r.arguments), t_start=float(r.t_start),
                                                t_end=float(r.t_end), robot_desk=str(r.robot_desk),
                                                observed=bool(r.observed), note=str(r.note or "")))
        return self._execution

    # -- reading ----------------------------------------------------------------------
    def load(self, name: str) -> Any | None:
        """The artifact as the run used it; None when missing or unreadable (see ``problems``)."""
        ref = self.refs.get(name)
        if ref is None:
            return None
        try:
            return self.store.load(ref)
        except (KnoxelError, OSError, ValueError) as e:
            self.problems[name] = str(e)
            return None

    def file_bytes(self, name: str) -> bytes | None:
        """The artifact's file as stored (checksum verified); None when missing or damaged."""
        ref = self.refs.get(name)
        if ref is None:
            return None
        path = self.store.file(ref)
        try:
            data = path.read_bytes()
            expected = self.store.manifest(ref).get("checksum")
        except (KnoxelError, OSError) as e:
            self.problems[name] = str(e)
            return None
        if expected and hashlib.sha256(data).hexdigest() != expected:
            self.problems[name] = f"{ref}: checksum mismatch in {path} (the file is damaged)"
            return None
        return data

    def file(self, name: str) -> Path | None:
        ref = self.refs.get(name)
        return None if ref is None else self.store.file(ref)

    def stage_of(self, name: str) -> Stage:
        stage = self.store.catalog[name].stage
        for st in self.stages:
            if st.stage == stage:
                return st
        return Stage(stage=stage, state="missing")

    def why_missing(self, name: str) -> str:
        """One line: why the run has no (readable) ``name``."""
        if name in self.problems:
            return f"{name}: unreadable: {self.problems[name]}"
        if name in self.refs:
            return ""
        st = self.stage_of(name)
        if st.state == "missing":
            return f"{name}: missing (stage {st.stage} did not run)"
        return f"{name}: missing (stage {st.stage}: {st.state}{': ' + st.message if st.message else ''})"

    @property
    def goal_holds(self) -> tuple[bool | None, bool | None]:
        o = self.outcome or {}
        return o.get("goal_satisfied"), o.get("goal_satisfied_truth")

    @property
    def verdict(self) -> str:
        """One line about the outcome (or why there is none)."""
        if not self.outcome:
            why = self.why_missing("outcome").removeprefix("outcome: ")
            return f"no outcome: {why or 'the run made none'}"
        o = self.outcome
        cost = o.get("plan_cost")
        cost = f"{cost:g}" if isinstance(cost, (int, float)) else str(cost)
        return (f"goal satisfied: perceived {o.get('goal_satisfied')}, true {o.get('goal_satisfied_truth')}; "
                f"plan {o.get('plan_length')} steps, cost {cost} ({o.get('planner')}), {o.get('replans')} replans; "
                f"relations {o.get('relations')} (true {o.get('relations_truth')})")

    # -- internals --------------------------------------------------------------------
    def _gather(self) -> None:
        concepts = self.load("concepts")
        goals = self.load("goals")
        by_id = {}
        if goals is not None:
            by_id = {int(r.concept_id): r for r in goals.itertuples(index=False)}
        if concepts is not None:
            for r in concepts.itertuples(index=False):
                g = by_id.get(int(r.concept_id))
                self.concepts.append(dict(
                    concept_id=int(r.concept_id), words=str(r.words), relation=str(r.relation),
                    source=_json(r.source), target=_json(r.target),
                    formula=None if g is None else str(g.formula),
                    goal_pddl=None if g is None else str(g.goal_pddl),
                    n_sources=None if g is None else int(g.n_sources),
                    n_capacity=None if g is None else int(g.n_capacity)))
        plan = self.load("plan")
        if plan is not None:
            for r in plan.sort_values("step").itertuples(index=False):
                self.plan.append(dict(step=int(r.step), action=str(r.action), arguments=_args(r.arguments),
                                      cost=float(r.cost), planner=str(r.planner)))
        outcome = self.load("outcome")
        self.outcome = outcome if isinstance(outcome, dict) else None


def _stages(results: list[Any]) -> list[Stage]:
    """Every stage of the chain in order, with how this run ended it ('missing' if absent)."""
    seen: dict[str, Stage] = {}
    for r in results:
        d = r.model_dump(mode="json") if hasattr(r, "model_dump") else dict(r)
        seen[d["stage"]] = Stage(stage=d["stage"], state=str(d.get("state", "")),
                                 seconds=d.get("seconds"), message=str(d.get("message") or ""))
    ordered = [seen.pop(s, Stage(stage=s, state="missing")) for s in STAGE_ORDER]
    return ordered + list(seen.values())


def _scenario_name(store: Store, artifacts: Mapping[str, str], path: str) -> str:
    """The scenario's name as the run's manifests recorded it, else the scenario file's."""
    for name in ("execution_log", "problem", "goals", "domain"):
        v = artifacts.get(name)
        if v:
            try:
                n = store.manifest(ArtifactRef(name=name, version=v)).get("params", {}).get("name")
            except KnoxelError:
                n = None
            if n:
                return str(n)
    if path:
        try:
            from knoxel.scenario import load_scenario

            for p in candidate_paths(store, path):
                if p.is_file():
                    return load_scenario(p).name
        except (KnoxelError, OSError, ValueError):
            pass
        return Path(path).stem
    return "run"


def candidate_paths(store: Store, path: str) -> list[Path]:
    """Where a run record's (possibly relative) scenario path may be: as given (from the
    current directory), beside the data dir, and in the project."""
    from knoxel.service.prefect_env import PROJECT_ROOT

    p = Path(path)
    if p.is_absolute():
        return [p]
    return [Path.cwd() / p, store.root.parent / p, PROJECT_ROOT / p]
