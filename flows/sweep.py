"""Flow `sweep` (EVALUATION ONLY): each scenario for each seed as a full run, judged by the rule of docs/scenarios.md.

Every run is the ``run`` flow of ``flows.run`` (the same stages, as a Prefect subflow named
``<scenario>-seed<n>``, as a plain ``knoxel run`` names it; the sweep's own flow run is
``sweep-<scenarios>-seeds<seeds>``) with ``RunSpec(seed=n)``, in its own data dir
``DATA/<scenario>/seed-<n>/`` so that ``knoxel show ... --data DATA/<scenario>/seed-<n>``
shows what it learned. Each run is wrapped in one Prefect task, ``sweep-run``, which judges
the run by ``knoxel.evaluation.judge.judge`` against the scenario's ``expect`` block (evaluation only:
the learner's stages never see it) and returns the run's row, a plain dict. A run that fails
is a row with its one-line error; the sweep goes on. The rows become the ``sweep`` artifact,
committed into ``DATA/``.

Runners. ``sequential`` calls the runs one after another in the flow's own process.
``dask`` submits the ``sweep-run`` tasks to Prefect's ``DaskTaskRunner`` (prefect-dask): a
local cluster of two single-threaded worker processes, or the existing cluster at
``address``. A task gets a fresh ``RunSpec`` (scenario path, data dir, overrides, seed: all
plain and picklable) and returns a dict; pybullet worlds are made and closed inside the
stage that needs them, so each worker process has its own physics clients and nothing
pybullet-related crosses a process boundary. Inside a worker, the run is still the real
``run`` flow with its Prefect stage tasks (Prefect 3 runs flows and tasks nested in a task),
so caching is exactly that of ``knoxel run`` and every stage shows in the Prefect UI. That
needs the workers to reach the same Prefect API as the sweep (``PREFECT_API_URL``): with
Prefect's temporary server, each worker process would start a server of its own, so a dask
sweep without ``PREFECT_API_URL`` hands its local workers the address of the temporary server
the sweep itself runs on (``_shared_api``).
"""

import knoxel.service.prefect_env  # noqa: F401  (Prefect's settings before Prefect is imported)

import contextlib
import os
import time
import warnings
from pathlib import Path
from typing import Any, Iterator, Literal

from prefect import flow, task
from prefect.cache_policies import NO_CACHE

from knoxel.evaluation import sweep as helpers
from knoxel.evaluation.sweep import plan_runs
from knoxel.store import ArtifactRef, Store
from knoxel.tasks import RunSpec

# Dask's own log lines (scheduler, nanny, worker start and stop) would drown knoxel's table;
# set here, before distributed is imported, and inherited by local worker processes. Not even
# its ERROR lines: at shutdown a worker whose heartbeat was in flight when the scheduler closed
# logs a traceback (seen once in CI) although nothing failed. Nothing is lost: a run that fails
# in a worker is its row's error, and a worker that dies fails its future, which is a row too.
os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "critical")
# Each worker's statistical profiler samples every thread's stack every 10 ms, for the dashboard's
# profile page: a two-run sweep of `place` took ~3 s more CPU with it (45-48 s against 43-45 s of
# user and system CPU, the workers' included). Set DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=true
# to have it back.
os.environ.setdefault("DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED", "false")

LOCAL_CLUSTER = {"n_workers": 2, "threads_per_worker": 1, "processes": True}


def _artifacts(spec: RunSpec, trace, records_before: int | None) -> tuple[dict[str, str], list[dict]]:
    """The artifact versions and stage results of the run just made: its trace, else its record.

    A failed run has no trace, but `run` still wrote its record (in a `finally`); it is used
    only when it is new (more records than ``records_before``), never an earlier run's.
    """
    if trace is not None:
        rec = trace.record()
    else:
        runs = Store(spec.data_dir).runs() if records_before is not None else []
        rec = runs[-1] if len(runs) > (records_before or 0) else {}
    return dict(rec.get("artifacts", {})), list(rec.get("stages", []))


def judge_run(spec: RunSpec, name: str, trace=None, error: str = "", seconds: float = 0.0,
              records_before: int | None = None) -> dict[str, Any]:
    """The row of one run: what it learned, its outcome, the verdict by docs/scenarios.md's judging rule."""
    from knoxel.report import views
    from knoxel.evaluation.judge import judge

    store = Store(spec.data_dir)
    versions, stages = _artifacts(spec, trace, records_before)
    learned: list[dict] = []
    result: dict | None = None
    try:
        if "concepts" in versions:
            learned = views.concepts(store, ArtifactRef(name="concepts", version=versions["concepts"])).records
        if "outcome" in versions:
            result = store.load(ArtifactRef(name="outcome", version=versions["outcome"]))
    except Exception as e:  # noqa: BLE001 - a run whose artifacts cannot be read fails, with that line
        error = error or f"judging: {helpers.one_line(e)}"
    failed = [s["stage"] for s in stages if s.get("state") == "Failed"]
    if error and failed and not error.startswith("stage "):
        error = f"stage {failed[0]}: {error}"  # say where, as `knoxel run` does for a stage's own errors
    if not error and result is None:
        error = "the run wrote no outcome"
    verdict = judge(learned, result, spec.scenario.reproduction.expect)
    return helpers.row(scenario=name, scenario_path=spec.scenario_path, seed=spec.seed, data_dir=spec.data_dir,
                       family=spec.scenario.family,
                       concepts=learned, outcome=result, verdict=verdict, stages=helpers.stage_seconds(stages),
                       seconds=seconds, error=error)


@task(name="sweep-run", task_run_name="{name}-seed{spec.seed}", cache_policy=NO_CACHE, persist_result=False,
      retries=0)
def sweep_run(spec: RunSpec, name: str) -> dict[str, Any]:
    """One full run of the sweep, judged; never raises for a failing run (the row has the error)."""
    from knoxel.flows.run import run as run_flow

    started = time.time()
    records_before = len(Store(spec.data_dir).runs())
    trace, error = None, ""
    try:
        trace = run_flow(spec)  # named by the run flow itself, as a plain `knoxel run` is
    except Exception as e:  # noqa: BLE001 - the sweep records it and goes on
        error = helpers.one_line(e)
    return judge_run(spec, name, trace, error, time.time() - started, records_before)


def _dask_runner(address: str | None):
    import logging

    from prefect_dask import DaskTaskRunner

    # the environment variable above reaches the workers; this process's distributed may have read
    # its configuration before it was set (a nanny's "worker still alive, killing" at shutdown showed)
    logging.getLogger("distributed").setLevel(logging.CRITICAL)

    if address:
        return DaskTaskRunner(address=address)
    # the sealed learner a worker's run starts is a plain subprocess: daemonic workers may start it
    return DaskTaskRunner(cluster_kwargs=dict(LOCAL_CLUSTER))


@contextlib.contextmanager
def _shared_api() -> Iterator[None]:
    """Make sure Dask workers report to the sweep's own Prefect API.

    With ``PREFECT_API_URL`` set (a real server), nothing to do: worker processes inherit
    it. Without it the sweep runs on Prefect's temporary server, which only this process
    can reach; workers would each start one of their own (seconds each, over one SQLite
    file). A local cluster's workers inherit the environment, so point them at the temporary
    server this process already runs.
    """
    from prefect.settings import PREFECT_API_URL

    if PREFECT_API_URL.value() or os.environ.get("PREFECT_API_URL"):
        yield
        return
    from prefect.client.orchestration import get_client

    with get_client(sync_client=True) as client:  # starts (or finds) the temporary server
        url = str(client.api_url).rstrip("/")
    old = os.environ.get("PREFECT_API_URL")
    os.environ["PREFECT_API_URL"] = url
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("PREFECT_API_URL", None)
        else:
            os.environ["PREFECT_API_URL"] = old


def _run_dask(runs: list[tuple[str, RunSpec]], address: str | None) -> list[dict[str, Any]]:
    from knoxel import progress

    rows = []
    with _shared_api(), warnings.catch_warnings(), _dask_runner(address) as runner, progress.board() as show:
        warnings.filterwarnings("ignore", message="Port .* is already in use")  # the dashboard takes another
        futures = [(name, spec, runner.submit(sweep_run, {"spec": spec, "name": name})) for name, spec in runs]
        for k, (name, spec, _) in enumerate(futures, 1):  # its stages run in a worker, out of this display's sight
            show(str(k), f"{_which(k, len(runs), name, spec)}: on a Dask worker")
        for k, (name, spec, future) in enumerate(futures, 1):
            try:
                rows.append(future.result())
            except Exception as e:  # noqa: BLE001 - a crashed worker is a failed run, not a failed sweep
                rows.append(judge_run(spec, name, None, f"worker: {helpers.one_line(e)}"))
            show(str(k), None)
            _said(len(rows), len(runs), rows[-1])
    return rows


def _said(k: int, n: int, row: dict[str, Any]) -> None:
    """"run k of N" on stdout as each run ends: a sweep is minutes of otherwise blank screen."""
    print(helpers.progress_line(k, n, row), flush=True)


def _which(k: int, n: int, name: str, spec: RunSpec) -> str:
    return f"run {k} of {n}: {name} seed {spec.seed}"


def _run_sequential(runs: list[tuple[str, RunSpec]]) -> list[dict[str, Any]]:
    from knoxel import progress

    rows = []
    for k, (name, spec) in enumerate(runs, 1):
        with progress.within(_which(k, len(runs), name, spec)):  # the live line says which run it is
            rows.append(sweep_run(spec, name))
        _said(len(rows), len(runs), rows[-1])
    return rows


def _seeds_name(seeds: list[int]) -> str:
    """``1-3`` for a range of consecutive seeds, else ``1,4,7``."""
    seeds = list(dict.fromkeys(int(s) for s in seeds))
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}-{seeds[-1]}"
    return ",".join(map(str, seeds))


def sweep_run_name(scenarios: list[str], seeds: list[int]) -> str:
    """A sweep's flow run name in Prefect's UI: ``sweep-experiment1-seeds1-2`` (its scenarios and seeds)."""
    from knoxel.scenario import load_scenario

    names = []
    for path in scenarios:
        try:
            names.append(load_scenario(path).name)
        except Exception:  # noqa: BLE001 - a bad scenario fails in the flow's body, with its own error
            names.append(Path(path).stem)
    return f"sweep-{'+'.join(dict.fromkeys(names))}-seeds{_seeds_name(seeds)}"


def _flow_run_name() -> str:
    from prefect.runtime import flow_run

    return sweep_run_name(flow_run.parameters["scenarios"], flow_run.parameters["seeds"])


@flow(name="knoxel-sweep", log_prints=False, validate_parameters=True, flow_run_name=_flow_run_name)
def sweep(scenarios: list[str], seeds: list[int], data_dir: str,
          runner: Literal["sequential", "dask"] = "sequential", address: str | None = None,
          overrides: dict[str, Any] | None = None, min_pass: float = helpers.MIN_PASS):
    """Each scenario for each seed as a full run, judged; the ``sweep`` artifact in DATA; returns the table.

    The table and its summary are published as Prefect artifacts (``flows.publish.publish_sweep``).
    Below ``min_pass`` (a fraction of runs) the flow raises ``BelowMinPass`` after both, so the
    flow run ends Failed with everything written, and Prefect's automations can act on it.
    """
    helpers.check_runner(runner, address)
    min_pass = helpers.check_min_pass(min_pass)
    runs = plan_runs(scenarios, seeds, data_dir, overrides)
    started = time.time()
    if runner == "dask":
        rows = _run_dask(runs, address)
    else:
        rows = _run_sequential(runs)
    df = helpers.table(rows)
    manifest = {
        "scenarios": [str(Path(s).resolve()) for s in scenarios],
        "seeds": [int(s) for s in seeds],
        "runner": runner,
        "address": address,
        "overrides": dict(overrides or {}),
        "min_pass": min_pass,
        "runs": len(df),
        "passed": int(df["passed"].sum()),
        "seconds": round(time.time() - started, 3),
    }
    store = Store(data_dir)
    refs = store.commit("sweep", {"sweep": df}, manifest)
    df.attrs["version"] = refs["sweep"].version
    df.attrs["seconds"] = manifest["seconds"]
    from knoxel.flows.publish import publish_sweep

    publish_sweep(store)
    below = helpers.below_min_pass(df, min_pass)
    if below:
        raise helpers.BelowMinPass(below, refs["sweep"].version)
    return df
