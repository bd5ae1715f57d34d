"""Flow `run`: the whole chain for one scenario, and flow `stage`: one stage alone."""

from __future__ import annotations

import threading
from importlib import import_module

from prefect import flow

from knoxel.service import orchestrator
from knoxel.errors import KnoxelError
from knoxel.flows._trace import Trace
from knoxel.flows.publish import publish_run, run_summary
from knoxel.learn.sealed.runner import learner
from knoxel.store import ArtifactRef
from knoxel.tasks import ORDER, STAGES, RunSpec
from knoxel.tasks._code import module_closure


def _finish(trace: Trace, summary=None, error: BaseException | None = None) -> Trace:
    record = trace.record()
    facts = summary.facts() if summary is not None else None
    if facts is not None:  # the next run with the same versions publishes these without loading a table
        record["summary"] = facts
    try:
        trace.spec.store.record_run(record)
    except KnoxelError:
        if error is None:
            raise  # after a failed stage (a full disk, say) that stage's error is the one to report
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


LAST_SEALED = [n for n in ORDER if STAGES[n].sealed][-1]
AFTER_LEARNING = ORDER[ORDER.index(LAST_SEALED) + 1:]


def _import_after_learning() -> None:
    try:
        modules = sorted(set().union(*(module_closure(STAGES[n].code_module) for n in AFTER_LEARNING)))
    except Exception:  # noqa: BLE001 - only a head start: the stages import what they need themselves
        return
    for name in modules:
        try:
            import_module(name)
        except Exception:  # noqa: BLE001 - the stage that needs it imports it again and says why
            pass


def import_ahead() -> threading.Thread:
    """Import the code of the stages after learning (planning and execution: unified-planning's
    import alone is 1.2-1.5 s of the domain stage) on a thread of its own, and return it.

    Called when the sealed learner's process starts (a learning stage really runs): while that
    process computes, this one mostly waits on its pipe, so the imports take a core that would be
    idle. The modules are the stages' own import closures (``tasks._code``), found on the thread
    too; a run whose learning is all cached imports nothing ahead."""
    thread = threading.Thread(target=_import_after_learning, name="knoxel-import-ahead", daemon=True)
    thread.start()
    return thread


def _join(threads: list[threading.Thread]) -> None:
    """Wait for the imports ahead before this thread's stages import their own code: the two would
    otherwise import the same modules at once, and in an import cycle one can find the other's
    module half made."""
    for thread in threads:
        thread.join()


# How the body of the last flow run in this process ended, (trace, error): what the work did,
# known even when Prefect could not record the flow run's end on a server that went away.
_ended: dict[str, tuple[Trace, BaseException | None]] = {}


@flow(name="knoxel-run", log_prints=False, flow_run_name=_run_name)
def run(spec: RunSpec, until: str | None = None, start: str | None = None) -> Trace:
    """The whole chain; with ``until``, stop after that stage; with ``start``, run from that stage on,
    each earlier stage's outputs the versions the data dir's latest run used (``Store.current``)."""
    orchestrator.quiet_when_lost()
    pinned = stored_before(spec.store, start) if start is not None else None
    trace = Trace(spec, pinned=pinned, until=until, start=start)
    error: BaseException | None = None
    # gc removes nothing while this runs (knoxel.store.retention); the learning stages share one sealed child
    plans = until not in ORDER or ORDER.index(until) > ORDER.index(LAST_SEALED)  # the planning stages run
    ahead: list = []
    with spec.store.in_use(), learner(on_start=(lambda: ahead.append(import_ahead())) if plans else None) as sealed:
        try:
            for name in ORDER:  # the order derived from the stages' declarations
                trace.step(name)
                if name == LAST_SEALED:
                    sealed.close()  # its process is not kept through planning and execution
                    _join(ahead)
        except BaseException as e:
            error = e
            raise
        finally:
            if error is None or isinstance(error, Exception):  # not on Ctrl-C: that stops at once
                _join(ahead)  # a failed stage: its summary and record import too
            summary = run_summary(trace)  # never raises: None after a warning
            _finish(trace, summary, error)
            if summary is not None and not orchestrator.lost():
                publish_run(trace, summary)  # never raises: a refused Prefect artifact is a warning
            _ended["run"] = (trace, error)
    return trace


def run_on_store(spec: RunSpec, until: str | None = None, start: str | None = None) -> Trace:
    """Flow ``run``, whose outcome is that of its work even if the Prefect server went away:
    the work's own error, or its trace, when only the flow run's records could not be written."""
    return _on_store("run", run, spec, until, start)


def _on_store(key: str, flow_fn, *args) -> Trace:
    _ended.pop(key, None)
    try:
        return flow_fn(*args)
    except BaseException:
        ended = _ended.get(key)
        if ended is None or not orchestrator.lost():
            raise
        trace, error = ended
        if error is not None:
            raise error from None
        return trace


@flow(name="knoxel-stage", log_prints=False, flow_run_name=_stage_run_name)
def stage(spec: RunSpec, name: str, pins: dict[str, str | None]) -> Trace:
    """Run one stage on stored inputs: the pinned versions, else those of the latest run."""
    orchestrator.quiet_when_lost()
    store = spec.store
    with store.in_use():
        refs: dict[str, ArtifactRef] = {i: store.current(i, pins.get(i)) for i in STAGES[name].inputs}
        trace = Trace(spec, pinned=refs)
        error: BaseException | None = None
        try:
            trace.step(name)
        except BaseException as e:
            error = e
            raise
        finally:
            _finish(trace, error=error)
            _ended["stage"] = (trace, error)
    return trace


def stage_on_store(spec: RunSpec, name: str, pins: dict[str, str | None]) -> Trace:
    """Flow ``stage``, whose outcome is that of its work even if the Prefect server went away."""
    return _on_store("stage", stage, spec, name, pins)
