"""Flow `run`: the whole chain for one scenario, and flow `stage`: one stage alone."""

from __future__ import annotations

from prefect import flow

from knoxel.flows._trace import Trace
from knoxel.flows.learn import learn_steps
from knoxel.flows.publish import publish_run, run_summary
from knoxel.flows.reproduce import reproduce_steps
from knoxel.store import ArtifactRef
from knoxel.tasks import ORDER, STAGES, RunSpec


def _finish(trace: Trace, summary=None) -> Trace:
    record = trace.record()
    facts = summary.facts() if summary is not None else None
    if facts is not None:  # the next run with the same versions publishes these without loading a table
        record["summary"] = facts
    trace.spec.store.record_run(record)
    return trace


def _run_name() -> str:
    """A flow run's name in Prefect's UI: the scenario and seed (``experiment1-seed1``)."""
    from prefect.runtime import flow_run

    spec = flow_run.parameters["spec"]
    spec = spec if isinstance(spec, RunSpec) else RunSpec.model_validate(spec)
    seed = spec.seed if spec.seed is not None else spec.scenario.seed
    return f"{spec.scenario.name}-seed{seed}"


def _stage_run_name() -> str:
    from prefect.runtime import flow_run

    return f"{_run_name()}-{flow_run.parameters['name']}"


def stored_before(store, start: str) -> dict[str, ArtifactRef]:
    """The current version of every artifact a stage before ``start`` wrote; a missing one is an
    ``InputError`` naming it (nothing has run yet)."""
    before = ORDER[:ORDER.index(start)]
    return {art: store.current(art) for name in before for art in STAGES[name].outputs}


@flow(name="knoxel-run", log_prints=False, flow_run_name=_run_name)
def run(spec: RunSpec, until: str | None = None, start: str | None = None) -> Trace:
    """The whole chain; with ``until``, stop after that stage; with ``start``, run from that stage on,
    each earlier stage's outputs the versions the data dir's latest run used (``Store.current``)."""
    pinned = stored_before(spec.store, start) if start is not None else None
    trace = Trace(spec, pinned=pinned, until=until, start=start)
    with spec.store.in_use():  # gc removes nothing while this runs (knoxel.retention)
        try:
            reproduce_steps(learn_steps(trace))
        finally:
            summary = run_summary(trace)  # never raises: None after a warning
            _finish(trace, summary)
            if summary is not None:
                publish_run(trace, summary)  # never raises: a refused Prefect artifact is a warning
    return trace


@flow(name="knoxel-stage", log_prints=False, flow_run_name=_stage_run_name)
def stage(spec: RunSpec, name: str, pins: dict[str, str | None]) -> Trace:
    """Run one stage on stored inputs: the pinned versions, else those of the latest run."""
    store = spec.store
    with store.in_use():
        refs: dict[str, ArtifactRef] = {i: store.current(i, pins.get(i)) for i in STAGES[name].inputs}
        trace = Trace(spec, pinned=refs)
        try:
            trace.step(name)
        finally:
            _finish(trace)
    return trace
