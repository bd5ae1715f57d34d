"""Flow `run`: the whole chain for one scenario, and flow `stage`: one stage alone."""

from __future__ import annotations

from prefect import flow

from knoxel.flows._trace import Trace
from knoxel.flows.publish import publish_run, run_summary
from knoxel.store import ArtifactRef
from knoxel.tasks import ORDER, STAGES, RunSpec


def _finish(trace: Trace, summary=None) -> Trace:
    record = trace.record()
    facts = summary.facts() if summary is not None else None
    if facts is not None:  # the next run with the same versions publishes these without loading a table
        record["summary"] = facts
    trace.spec.store.record_run(record)
    return trace


@flow(name="knoxel-run", log_prints=False)
def run(spec: RunSpec, until: str | None = None) -> Trace:
    """The whole chain, in the order derived from the stages' declarations (``tasks.ORDER``);
    with ``until``, stop after that stage."""
    trace = Trace(spec, until=until)
    with spec.store.in_use():  # gc removes nothing while this runs (knoxel.retention)
        try:
            for name in ORDER:
                trace.step(name)
        finally:
            summary = run_summary(trace)  # never raises: None after a warning
            _finish(trace, summary)
            if summary is not None:
                publish_run(trace, summary)  # never raises: a refused Prefect artifact is a warning
    return trace


@flow(name="knoxel-stage", log_prints=False)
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
