"""`knoxel demo`: each scenario end to end into DATA/<name>, then a summary per scenario.

Scenarios are independent (each its own data dir), so with more than one they run side by
side, each in a process of its own, up to ``--jobs`` at a time (default: one per core): a flow
is one Python thread, and one at a time left the second core idle. The summaries still print
in the order the scenarios were given, each once it and those before it are done. Every
process uses the one background Prefect server (``knoxel.service.prefect_server``), so each run is in
Prefect's UI as it is when run alone. ``--jobs 1`` (and ``--debug``, which needs the
traceback in this process) runs them one after another in this process.

Every file and ``--set`` is checked first: one that is bad input is reported (exit 2) before
anything runs, as `knoxel sweep` does.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Optional

import typer


@dataclass(frozen=True)
class Finished:
    """What a run leaves for its summary. Not the flow's ``Trace``: that carries the spec and its
    store across the process boundary; the summary needs only the refs and how each stage ended."""

    refs: dict
    results: list
    seconds: float


@dataclass(frozen=True)
class Broke:
    """A run that raised, as the line and exit code the command reports (an exception need not pickle)."""

    line: str
    exit_code: int = 1


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _run(spec) -> Finished:
    from knoxel.cli import connect

    connect()  # imports the flow too, with the garbage collector paused (knoxel._gc)
    from knoxel.flows.run import run as run_flow

    started = time.time()
    trace = run_flow(spec)
    return Finished(refs=trace.refs, results=trace.results, seconds=time.time() - started)


def _outcome(spec) -> Finished | Broke:
    from knoxel.cli import line_and_code

    try:
        return _run(spec)
    except Exception as e:  # noqa: BLE001 - one line for the user
        return Broke(*line_and_code(e))


@dataclass(frozen=True)
class Started:
    """A worker's stage has started (what the command shows while the runs run)."""

    stage: str


def _child(spec, conn) -> None:
    """A worker process: one run, each stage's start and then its outcome sent back to the command."""
    from knoxel import progress

    os.environ["KNOXEL_PROGRESS"] = "0"  # two processes' bars on one terminal would overwrite each other
    progress.tell(lambda stage: _tell(conn, Started(stage)))  # the command shows them instead
    try:
        conn.send(_outcome(spec))
    finally:
        conn.close()
    _end_now()


def _end_now() -> None:
    """End the worker once its outcome is sent: what a normal exit does first, in its order, and then
    not the interpreter's teardown, which freed the run's objects one by one for 1.5 s while the
    command waited for the process to end before it reported the run. ``threading._shutdown`` is
    where Prefect's events worker sends what it still holds (``threading._register_atexit``) and
    where other threads are joined; then the ``atexit`` handlers (logging's flush among them)."""
    import atexit
    import sys
    import threading

    threading._shutdown()
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _tell(conn, message: Started) -> None:
    try:
        conn.send(message)
    except OSError:  # the command is gone: what it would show matters no more than the run does
        pass


def _drain(receive, on_stage) -> Finished | Broke | None:
    """What a worker sent since last asked: its stages' starts go to ``on_stage``; its outcome, if
    it came, is returned. ``EOFError`` when the worker is gone without one."""
    while receive.poll():
        message = receive.recv()
        if not isinstance(message, Started):
            return message
        on_stage(message.stage)
    return None


def _died(exitcode: int | None) -> Broke:
    import signal

    if exitcode is not None and exitcode < 0:
        how = f"was killed by {signal.Signals(-exitcode).name}"
    else:
        how = f"exited with code {exitcode}"
    return Broke(f"its run's process {how} before the run ended (its artifacts so far are kept)")


def side_by_side(specs: list, workers: int, on_stage=lambda i, stage: None) -> Iterator[Finished | Broke]:
    """Each spec's outcome in the order given; each run in a spawned process of its own, at most
    ``workers`` at a time. A run whose data dir an earlier one also uses starts after that one
    ends (so it finds its cached results instead of racing it). A process that dies is that run's
    failure only. Closed early (the command interrupted), it ends every process it started.
    ``on_stage(i, stage)`` is told each stage the i-th run starts, and ``on_stage(i, None)`` its end."""
    from multiprocessing import get_context
    from multiprocessing.connection import wait

    ctx = get_context("spawn")  # not fork: this process has threads (the server's start), and a fork copies their locks
    waiting = list(range(len(specs)))
    running: dict[int, tuple] = {}  # index -> (process, the end its outcome arrives on)
    done: dict[int, Finished | Broke] = {}
    try:
        for turn in range(len(specs)):
            while turn not in done:
                for i in list(waiting):
                    if len(running) >= workers:
                        break
                    if any(specs[j].data_dir == specs[i].data_dir and j not in done for j in range(i)):
                        continue
                    receive, send = ctx.Pipe(duplex=False)
                    proc = ctx.Process(target=_child, args=(specs[i], send), name=f"knoxel-demo-{i}")
                    proc.start()
                    send.close()  # the child's copy is the only writer: its death reads as EOF here
                    running[i] = (proc, receive)
                    waiting.remove(i)
                if not running:  # cannot happen: the first run not ended is running or startable
                    raise RuntimeError(f"knoxel demo: nothing runs, yet scenario {turn + 1} has not ended")
                wait([c for _, c in running.values()] + [p.sentinel for p, _ in running.values()])
                for i, (proc, receive) in list(running.items()):
                    try:
                        result = _drain(receive, lambda stage: on_stage(i, stage))
                        if result is None and proc.is_alive():
                            continue
                        result = result or _drain(receive, lambda stage: on_stage(i, stage))
                        if result is None:
                            raise EOFError
                        done[i] = result
                        proc.join()
                    except EOFError:  # it ended without sending: killed, or crashed in the interpreter
                        proc.join()
                        done[i] = _died(proc.exitcode)
                    on_stage(i, None)
                    receive.close()
                    del running[i]
            yield done[turn]
    finally:
        for proc, _ in running.values():
            proc.terminate()
        for proc, receive in running.values():
            proc.join(10)
            if proc.is_alive():
                proc.kill()
                proc.join()
            receive.close()


def _report(scenario: Path, spec, finished: Finished) -> None:
    """Print one scenario's stage table and summary; raise ``GoalNotReached`` after them if it missed."""
    from knoxel.report import views
    from knoxel.cli import check_goal, print_stage_table, out

    print_stage_table(finished, f"{scenario}  (data: {spec.data_dir}, {finished.seconds:.0f} s)", outputs=False)
    views.summary(spec.store, finished, spec.scenario.reproduction.expect).print(out)
    check_goal(spec, finished)  # after the summary, so a scenario that missed its goal is shown, then fails


def _say(scenario: Path, line: str) -> None:
    from knoxel.cli import err

    named = line if line.startswith(str(scenario)) else f"{scenario}: {line}"  # input errors name their file
    err.print(f"knoxel: {named}", markup=False, highlight=False, soft_wrap=True)


def _checked_all(scenarios: list[Path], debug: bool) -> list[tuple]:
    """(path, checked path, loaded scenario) of every scenario; exit 2 after naming every bad one."""
    from knoxel.cli import checked_scenario, line_and_code

    checked, bad = [], 0
    for scenario in scenarios:
        try:
            checked.append((scenario, *checked_scenario(scenario)))
        except Exception as e:  # noqa: BLE001
            if debug:
                raise
            _say(scenario, line_and_code(e)[0])
            bad += 1
    if bad:
        raise typer.Exit(2)
    return checked


def _report_all(checked: list[tuple], specs: list, outcomes, debug: bool) -> int:
    """Report each scenario's outcome in the order given; the highest exit code of them."""
    from knoxel.cli import line_and_code

    code = 0
    for (scenario, *_), spec, result in zip(checked, specs, outcomes):
        try:
            if isinstance(result, Broke):
                _say(scenario, result.line)
                code = max(code, result.exit_code)
            else:
                _report(scenario, spec, result)
        except Exception as e:  # noqa: BLE001 - a goal not reached, an unreadable outcome
            if debug:
                raise
            line, c = line_and_code(e)
            _say(scenario, line)
            code = max(code, c)
    return code


def _demo(scenarios: list[Path], data: Path, set_: Optional[list[str]], jobs: Optional[int], debug: bool) -> None:
    from contextlib import ExitStack, closing

    from knoxel import progress
    from knoxel.cli import checked_overrides, out, reported
    from knoxel.errors import InputError

    with reported(debug):
        if jobs is not None and jobs < 1:
            raise InputError(f"--jobs {jobs}: expected a number of processes, 1 or more")
        overrides = checked_overrides(set_)
    checked = _checked_all(scenarios, debug)
    workers = 1 if debug else min(jobs or cores(), len(checked))
    code, starting, stack = 0, None, ExitStack()
    with reported(debug):
        try:
            if workers > 1:
                from knoxel.service.prefect_server import start_soon

                starting = start_soon()  # the server starts while the specs are made and the workers start up
                out.print(f"running {len(checked)} scenarios side by side, {workers} at a time; each is reported "
                          "once it and those before it are done", soft_wrap=True, highlight=False)
            from knoxel.tasks import RunSpec  # imports Prefect

            specs = [RunSpec(scenario_path=str(path), data_dir=str(Path(data) / loaded.name), overrides=overrides)
                     for _, path, loaded in checked]
            if workers > 1:
                show = stack.enter_context(progress.board())  # on a terminal, what each run is doing
                names = [str(scenario) for scenario, *_ in checked]
                outcomes = side_by_side(specs, workers, lambda i, stage: show(
                    names[i], None if stage is None else f"{names[i]}: running {stage}"))
            else:
                outcomes = (_run(s) if debug else _outcome(s) for s in specs)
            with closing(outcomes):
                code = _report_all(checked, specs, outcomes, debug)
        finally:
            stack.close()  # the live lines go before the command's last words
            if starting is not None:
                starting.join()
    if code:
        raise typer.Exit(code)


def register(app: typer.Typer) -> None:
    from knoxel.cli import DATA, DEBUG, SET

    @app.command()
    def demo(scenarios: list[Path] = typer.Argument(..., help="scenario files"), data: Path = DATA,
             set_: Optional[list[str]] = SET,
             jobs: Optional[int] = typer.Option(None, "--jobs", help="scenarios run at once (default: one per core)"),
             debug: bool = DEBUG) -> None:
        """Run each scenario end to end into DATA/<scenario name>, side by side, and print a summary per scenario in the order given."""
        _demo(scenarios, data, set_, jobs, debug)
