"""The `knoxel` command line: run flows, rerun one stage, list versions, show artifacts.

Every user-facing fault ends as one line on stderr and a non-zero exit code (2 for bad
input such as a broken scenario or an unknown version); ``--debug`` shows the traceback.
``reported`` is the one place that happens, for these commands and those of ``knoxel.cli.commands``.

What the commands of ``knoxel.cli.commands`` use (the CLI's public interface): ``reported``,
``line_and_code``, the consoles ``out`` and ``err``, the options ``DATA``, ``SET`` and ``DEBUG``,
``parse_overrides``, ``checked_overrides``, ``checked_scenario``, ``connect``,
``print_stage_table``, ``check_goal`` and ``goal_failure``.
"""

from __future__ import annotations

import json
import signal
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Optional

import knoxel.service.prefect_env  # noqa: F401  (Prefect's settings before Prefect is imported)

import click
import typer
from rich.console import Console
from rich.table import Table

from knoxel.cli.commands import flag
from knoxel.errors import InputError, KnoxelError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Learn concepts from demonstrations, plan them in PDDL, do them again.")
# Piped output (a file, another program) is not wrapped at 80 columns: long words stay whole.
out = Console(width=None if sys.stdout.isatty() else 200)
err = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        print(f"knoxel {version('knoxel')}")
        raise typer.Exit(0)


@app.callback()
def _main(show_version: bool = flag("--version", "print knoxel's version and exit", callback=_version,
                                     is_eager=True)) -> None:
    """Learn concepts from demonstrations, plan them in PDDL, do them again."""


DATA = typer.Option(Path("data"), "--data", help="the data dir artifacts are versioned in")
SET = typer.Option(None, "--set", help="override a parameter: SECTION.NAME=VALUE (see `knoxel params`)")
DEBUG = flag("--debug", "show tracebacks")


def line_and_code(e: BaseException) -> tuple[str, int]:
    """The one line a fault is reported as, and the exit code it ends a command with."""
    if isinstance(e, KnoxelError):
        return e.line(), e.exit_code
    return f"{type(e).__name__}: {e}", 1


def _fail(e: BaseException, debug: bool) -> None:
    if isinstance(e, BrokenPipeError):  # `knoxel show ... | head`: the reader has what it wanted
        sys.stderr.close()
        raise typer.Exit(0)
    if debug:
        raise e
    signalled = _termination_signal(e)
    if signalled is not None:
        raise typer.Exit(128 + signalled)  # the shell's code for it; Prefect's engine said what happened
    msg, code = line_and_code(e)
    err.print(f"knoxel: {msg}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code)


@contextmanager
def reported(debug: bool = False) -> Iterator[None]:
    """The CLI's one error handler: a fault in the block ends the command as one line on stderr
    and its exit code (``line_and_code``); with ``debug`` it is raised as is (the traceback).
    The command line's own endings (``typer.Exit``, a usage error) pass through untouched."""
    try:
        yield
    except (typer.Exit, typer.Abort, click.ClickException):
        raise
    except Exception as e:  # noqa: BLE001 - one line for the user
        _fail(e, debug)


def _termination_signal(e: BaseException | None) -> int | None:
    """The signal behind ``e``: a Ctrl-C (``KeyboardInterrupt``) or Prefect's ``TerminationSignal``
    (SIGTERM) that ``e`` arose while handling. A signal that lands while Prefect sets up a task run
    surfaces as the engine's crash handler's own error ("Task run is not set": it records the crash
    on a task run not yet made), which is the signal's ending, not a bug."""
    exceptions = sys.modules.get("prefect.exceptions")
    seen: set[int] = set()
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, KeyboardInterrupt):
            return int(signal.SIGINT)
        if exceptions is not None and isinstance(e, exceptions.TerminationSignal):
            return int(e.signal)
        e = e.__cause__ or e.__context__
    return None


def parse_overrides(sets: Optional[list[str]]) -> dict[str, Any]:
    from knoxel.config import parse_value

    result = {}
    for item in sets or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"--set {item}: expected SECTION.NAME=VALUE")
        result[key.strip()] = parse_value(value.strip())
    return result


def checked_overrides(sets: Optional[list[str]]) -> dict[str, Any]:
    """The ``--set`` overrides, once the config they make is known good (no Prefect yet)."""
    from knoxel.config import load_config

    overrides = parse_overrides(sets)
    load_config(overrides)
    return overrides


def checked_scenario(scenario: Path):
    """The scenario file's path and its scenario, once it is known good (no Prefect yet)."""
    from knoxel.store.resources import scenario_file
    from knoxel.scenario import load_scenario

    path = scenario_file(scenario)  # a shipped scenario by name, from any working folder
    return path, load_scenario(path)  # a broken file stops here, before anything is written


def _spec(scenario: Path, data: Path, sets: Optional[list[str]]):
    path, _ = checked_scenario(scenario)
    overrides = checked_overrides(sets)
    from knoxel.tasks import RunSpec

    return RunSpec(scenario_path=str(path), data_dir=str(data), overrides=overrides)


def connect() -> None:
    """The shared background Prefect server (or the user's PREFECT_API_URL), once the input is known good."""
    from knoxel.progress import busy

    from knoxel._gc import paused_for_imports

    with busy("connecting to the Prefect server"), paused_for_imports():  # its first start takes seconds, Prefect's import too
        from knoxel.service.prefect_server import connect

        connect()
        import knoxel.flows.run  # noqa: F401


def print_stage_table(trace, title: str, outputs: bool = True) -> None:
    # The heading is its own soft-wrapped line: a table title is wrapped to the table's width, which
    # cuts a long scenario path in two and leaves no line a script can grep for.
    out.print(title, soft_wrap=True, markup=False, highlight=False)
    out.print(_stage_table(trace, outputs))


def _stage_table(trace, outputs: bool = True) -> Table:
    t = Table()
    t.add_column("stage")
    t.add_column("state")
    t.add_column("seconds", justify="right")
    if outputs:
        t.add_column("outputs")
    styles = {"Completed": "green", "Cached": "cyan", "Stored": "cyan", "Failed": "red", "Skipped": "dim"}
    for r in trace.results:
        row = [r.stage, f"[{styles.get(r.state, '')}]{r.state}[/]", f"{r.seconds:.1f}"]
        if outputs:
            row.append(", ".join(str(ref) for ref in r.outputs.values()) or r.message)
        t.add_row(*row)
    return t


def goal_failure(rec: dict) -> str | None:
    """Why the outcome record ``rec`` fails its run, or None when the goal holds.

    In simulation the goal must hold both as the learning robot perceives the end and by the
    simulator's truth: perception saying "done" over a truth that says no is a perception error,
    and it fails the run as loudly as a goal the robot sees missing. A record with no truth
    (``goal_satisfied_truth`` absent: no simulator) is judged by perception alone."""
    seen, truth = rec.get("goal_satisfied"), rec.get("goal_satisfied_truth")
    replans = f"after {rec.get('replans', 0)} replans"
    if not seen:
        by_truth = ("holds" if truth else "does not hold either") if truth is not None else "is not known"
        return (f"goal not reached: the learning robot does not see it holding at the end, {replans} "
                f"(by the simulator's truth it {by_truth})")
    if truth is not None and not truth:
        return (f"goal not reached: it holds as perceived but not by the simulator's truth: a perception error "
                f"({replans})")
    return None


def check_goal(spec, trace) -> None:
    """Raise ``GoalNotReached`` when the run judged its outcome and the goal does not hold, as
    perceived or by the simulator's truth (``goal_failure``).

    Only the command fails: sweeps call the flow and judge the same outcome artifact themselves."""
    from knoxel.errors import GoalNotReached

    ref = trace.refs.get("outcome")
    if ref is None:
        return
    why = goal_failure(spec.store.peek(ref))
    if why is not None:
        raise GoalNotReached(f"{why}; artifacts kept in {spec.data_dir}")


def _stored_inputs(spec, start: str) -> None:
    """Fail before any flow runs when a stage before ``start`` has no stored output to start from."""
    from knoxel.tasks import ORDER, STAGES

    for name in ORDER[:ORDER.index(start)]:
        for art in STAGES[name].outputs:
            spec.store.current(art)


def _print_verdict(spec, trace) -> None:
    """The summary `knoxel demo` prints per scenario: concepts, plan, goal, and the verdict by
    docs/scenarios.md's judging rule when the scenario has an ``expect`` block."""
    from knoxel.report import views

    if "outcome" not in trace.refs:
        return
    expect = spec.scenario.reproduction.expect
    facts = views.recorded_facts(spec.store, trace.refs)
    if facts:  # the facts the flow kept in its run record: a warm run reads no table
        views.summary_of_facts(facts, expect).print(out)
    else:
        views.summary(spec.store, trace, expect).print(out)


@app.command()
def run(scenario: Path = typer.Argument(..., help="scenario YAML file"), data: Path = DATA,
        set_: Optional[list[str]] = SET,
        until: Optional[str] = typer.Option(None, "--until", help="stop after this stage"),
        start: Optional[str] = typer.Option(None, "--from", help="run from this stage on; the stages before it "
                                            "are not run, their outputs are those of the data dir's latest run"),
        debug: bool = DEBUG) -> None:
    """Run the whole chain for SCENARIO: simulate, learn, plan, execute, check; print the verdict."""
    from knoxel.service.orchestrator import ending_command

    with ending_command():  # a lost Prefect server: one line, the work's exit code, no wait
        with reported(debug):
            from knoxel.tasks import ORDER

            for opt, name in (("--until", until), ("--from", start)):
                if name is not None and name not in ORDER:
                    raise InputError(f"{opt} {name}: unknown stage; stages: {', '.join(ORDER)}")
            if start is not None and until is not None and ORDER.index(until) < ORDER.index(start):
                raise InputError(f"--until {until} comes before --from {start}: nothing would run")
            spec = _spec(scenario, data, set_)
            if start is not None:
                _stored_inputs(spec, start)
            connect()
            from knoxel.flows.run import run_on_store

            trace = run_on_store(spec, until, start)
            print_stage_table(trace, f"knoxel run {scenario}  (data: {data})")
            _print_verdict(spec, trace)
            check_goal(spec, trace)


@app.command()
def stage(name: str = typer.Argument(..., help="the stage to run"),
          scenario: Path = typer.Argument(..., help="scenario YAML file"), data: Path = DATA,
          version: Optional[list[str]] = typer.Option(None, "--version", help="pin an input: ARTIFACT=VERSION"),
          set_: Optional[list[str]] = SET, debug: bool = DEBUG) -> None:
    """Run one stage alone on stored inputs (those of the latest run, or pinned ones)."""
    from knoxel.service.orchestrator import ending_command

    with ending_command():  # a lost Prefect server: one line, the work's exit code, no wait
        with reported(debug):
            from knoxel.tasks import STAGES

            if name not in STAGES:
                raise InputError(f"unknown stage {name!r}; stages: {', '.join(STAGES)}")
            spec = _spec(scenario, data, set_)
            pins: dict[str, str | None] = {}
            for item in version or []:
                art, sep, v = item.partition("=")
                if not sep or art not in STAGES[name].inputs:
                    raise InputError(f"--version {item}: expected INPUT=VERSION with INPUT one of "
                                     f"{', '.join(STAGES[name].inputs) or '(none)'}")
                pins[art] = v
            for art in STAGES[name].inputs:  # a missing or unknown version fails here, before any flow run
                spec.store.current(art, pins.get(art))
            connect()
            from knoxel.flows.run import stage_on_store

            trace = stage_on_store(spec, name, pins)
            print_stage_table(trace, f"knoxel stage {name}  (data: {data})")


@app.command()
def versions(artifact: str = typer.Argument(..., help="artifact name (see `knoxel artifacts`)"),
             data: Path = DATA, debug: bool = DEBUG) -> None:
    """One line per version of ARTIFACT, oldest first: version, stage, rows, parameters; `\\[current]` marks one.

    The current version is the one the most recent run or single stage used or made (what
    `show`, `stage` and the Python API read by default), which after a rerun that found an
    earlier result need not be the newest on disk."""
    with reported(debug):
        from knoxel.store import ArtifactRef, Store

        store = Store(data)
        store.catalog[artifact]
        vs = store.versions(artifact)
        if not vs:
            raise InputError(f"no version of {artifact!r} in {Path(data).resolve()}")
        current = store.current(artifact).version
        for v in vs:
            m = store.manifest(ArtifactRef(name=artifact, version=v))
            rows = "" if m.get("rows") is None else f"{m['rows']} rows"
            mark = "  [current]" if v == current else ""
            print(f"{v}  {m.get('stage', '')}  {rows}  params={_short(m.get('params'))}{mark}")


def _short(params: Any) -> str:
    return json.dumps(params, sort_keys=True)[:60] + ("…" if len(json.dumps(params)) > 60 else "")


@app.command()
def show(artifact: str = typer.Argument(..., help="artifact name, or `concepts` / `outcome`"),
         data: Path = DATA, version: Optional[str] = typer.Option(None, "--version", help="a version (default: the latest run's)"),
         as_json: bool = flag("--json", "JSON records instead of a table"),
         limit: int = typer.Option(40, "--limit", help="table rows to print (JSON prints all)"),
         debug: bool = DEBUG) -> None:
    """Print an artifact: a readable table, or JSON records with --json."""
    with reported(debug):
        from knoxel.store import Store
        from knoxel.report import views

        store = Store(data)
        ref = store.current(artifact, version)
        if artifact == "concepts":
            payload = views.concepts(store, ref)
        elif artifact == "outcome":
            payload = views.outcome(store, ref)
        elif artifact == "sweep":
            payload = views.sweep(store, ref)
        else:
            payload = views.generic(store, ref)
        if as_json:
            print(json.dumps(payload.records if payload.json is None else payload.json, indent=2, default=str))
        else:
            payload.print(out, limit=limit)


@app.command()
def artifacts() -> None:
    """The artifacts of the catalog: name, stage, format, what it is."""
    from knoxel.store import Catalog

    t = Table()
    for c in ("artifact", "stage", "format", "description"):
        t.add_column(c)
    for e in Catalog():
        t.add_row(e.name + (" (evaluation only)" if e.evaluation_only else ""), e.stage, e.kedro["type"], e.description)
    out.print(t)


@app.command()
def params() -> None:
    """Every parameter with its default and meaning (override with --set SECTION.NAME=VALUE)."""
    from knoxel.config import describe

    t = Table()
    for c in ("parameter", "default", "meaning"):
        t.add_column(c)
    for section, name, default, desc in describe():
        t.add_row(f"{section}.{name}", repr(default), desc)
    out.print(t)


from knoxel.cli.commands import help_without_a_value, register_all  # noqa: E402

register_all(app)
help_without_a_value()


def main() -> None:  # pragma: no cover - console entry
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
