"""`knoxel demo`: each scenario end to end into DATA/<name>, then a summary per scenario.

Scenarios are independent (each its own data dir), so with more than one they run at once,
one process each up to ``--jobs`` (default: one per core): a flow is one Python thread, and a
second core would otherwise sit idle while the first simulates. The summaries still print in
the order the scenarios were given, each as soon as it and those before it are done. Every
process shares the one background Prefect server (``knoxel.prefect_server``), so each run is
in Prefect's UI as it is when run alone. ``--jobs 1`` (and ``--debug``, which needs the
traceback in this process) runs them one after another here.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import typer

from knoxel.errors import InputError, KnoxelError


@dataclass(frozen=True)
class Finished:
    """What a scenario's run left for the summary: its artifact refs and how each stage ended."""

    refs: dict
    results: list
    seconds: float


@dataclass(frozen=True)
class Broke:
    """A run that raised, as the one line the command prints (exceptions need not pickle)."""

    line: str


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _run(spec) -> Finished:
    from knoxel.cli import _connect
    from knoxel.flows.run import run as run_flow

    _connect()
    started = time.time()
    trace = run_flow(spec)
    return Finished(refs=trace.refs, results=trace.results, seconds=time.time() - started)


def _run_in_worker(spec) -> Finished | Broke:
    """A worker process's run; a failure comes back as its line, printed in the scenario's turn."""
    try:
        return _run(spec)
    except KnoxelError as e:
        return Broke(e.line())
    except Exception as e:  # noqa: BLE001 - one line for the user, as in-process
        return Broke(str(e))


def _quiet_worker() -> None:
    os.environ["KNOXEL_PROGRESS"] = "0"  # two processes' bars on one terminal would overwrite each other


def _report(scenario: Path, spec, finished: Finished) -> None:
    """Print one scenario's stage table and summary; raise ``GoalNotReached`` after them if it missed."""
    from knoxel import views
    from knoxel.cli import _check_goal, _print_stage_table, out

    _print_stage_table(finished, f"{scenario}  (data: {spec.data_dir}, {finished.seconds:.0f} s)", outputs=False)
    views.summary(spec.store, finished, spec.scenario.reproduction.expect).print(out)
    _check_goal(spec, finished)  # after the summary, so a scenario that missed its goal is shown, then fails


def demo(scenarios: list[Path] = typer.Argument(..., help="scenario files"),
         data: Path = typer.Option(Path("data"), "--data", help="the data dir artifacts are versioned in"),
         set_: Optional[list[str]] = typer.Option(None, "--set", help="override a parameter: SECTION.NAME=VALUE "
                                                  "(see `knoxel params`)"),
         jobs: Optional[int] = typer.Option(None, "--jobs", help="scenarios run at once (default: one per core)"),
         debug: bool = typer.Option(False, "--debug", help="show tracebacks (runs one scenario at a time)")) -> None:
    """Run each scenario end to end into DATA/<scenario name> and print a summary per scenario."""
    from knoxel.cli import _checked, _fail, err

    if jobs is not None and jobs < 1:
        _fail(InputError(f"--jobs {jobs}: expected a number of processes, 1 or more"), debug)
    code = 0  # the exit code: 2 if a file was bad input, else 1 if a run failed or missed its goal

    def fail(scenario: Path, line: str, exit_code: int = 1) -> None:
        nonlocal code
        code = max(code, exit_code)
        named = line if line.startswith(str(scenario)) else f"{scenario}: {line}"  # input errors name their file
        err.print(f"knoxel: {named}", markup=False, highlight=False, soft_wrap=True)

    checked = []  # every file is read first: a broken one is reported before anything runs
    for scenario in scenarios:
        try:
            checked.append((scenario, *_checked(scenario, set_)))
        except (KnoxelError, Exception) as e:  # noqa: BLE001
            if debug:
                raise
            if isinstance(e, KnoxelError):
                fail(scenario, e.line(), e.exit_code)
            else:
                fail(scenario, f"{type(e).__name__}: {e}")
    workers = 1 if debug else min(jobs or cores(), len(checked))
    if workers > 1:
        from knoxel.prefect_server import start_soon

        start_soon()  # the server starts while the run specs are made and the workers start up
        from knoxel.cli import out

        out.print(f"running {len(checked)} scenarios side by side, {workers} at a time; each is reported "
                  "when it and those before it are done", soft_wrap=True, highlight=False)
    from knoxel.tasks import RunSpec  # imports Prefect

    specs = [(scenario, RunSpec(scenario_path=str(path), data_dir=str(Path(data) / loaded.name), overrides=overrides))
             for scenario, path, loaded, overrides in checked]
    if workers <= 1:
        for scenario, spec in specs:
            try:
                _report(scenario, spec, _run(spec))
            except (KnoxelError, Exception) as e:  # noqa: BLE001
                if debug:
                    raise
                fail(scenario, e.line() if isinstance(e, KnoxelError) else str(e))
    else:
        from concurrent.futures import ProcessPoolExecutor
        from multiprocessing import get_context

        # spawn, not fork: this process has threads (the server's start), and a fork copies their locks
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_quiet_worker) as pool:
            futures = [pool.submit(_run_in_worker, spec) for _, spec in specs]
            for (scenario, spec), future in zip(specs, futures):
                try:
                    result = future.result()
                    if isinstance(result, Broke):
                        fail(scenario, result.line)
                        continue
                    _report(scenario, spec, result)
                except (KnoxelError, Exception) as e:  # noqa: BLE001 - a worker killed, or a goal not reached
                    fail(scenario, e.line() if isinstance(e, KnoxelError) else f"{type(e).__name__}: {e}")
    if code:
        raise typer.Exit(code)


def register(app) -> None:
    app.command()(demo)
