"""`knoxel sweep` (a regression sweep over scenarios and seeds) and `knoxel serve` (the same, on a schedule).

    knoxel sweep scenarios/experiment1.yaml --seeds 1..5 --data data/sweep [--runner dask [--address HOST:PORT]]
    knoxel serve --cron "0 3 * * *" scenarios/experiment1.yaml --seeds 1..5 --data data/sweep --name nightly

A sweep exits 0 when at least ``--min-pass`` of its runs passed (default 1: every run), and 1
when fewer did, after printing the table and writing the ``sweep`` artifact (the Prefect flow
run then ends Failed); bad input (the seeds, the runner, ``--min-pass``, a broken scenario, an
unknown parameter) is one line on stderr and exit code 2, before anything runs or is written.
"""

from __future__ import annotations

import importlib.util

import os
from pathlib import Path
from typing import Any, Optional

import typer

SEEDS = typer.Option(..., "--seeds", help="seeds to run: A..B (inclusive), N, or a comma list of those")
RUNNER = typer.Option("sequential", "--runner", help="sequential | dask (Prefect's DaskTaskRunner)")
MIN_PASS = typer.Option(1.0, "--min-pass", help="the least fraction of runs that must pass (0..1; default 1: "
                                                 "every run); below it the command exits 1 and the flow run fails")
ADDRESS = typer.Option(None, "--address", help="with --runner dask: the scheduler of an existing Dask cluster "
                                               "(tcp://HOST:PORT); default: a local cluster of two workers")


def expand_scenarios(scenarios: list[Path]) -> list[Path]:
    """The scenario files: a folder argument (a generated suite) stands for its *.yaml files."""
    from knoxel.errors import InputError

    out: list[Path] = []
    for s in scenarios:
        s = Path(s)
        if s.is_dir():
            files = sorted(s.glob("*.yaml"))
            if not files:
                raise InputError(f"{s}: a folder of scenarios, but it holds no *.yaml file")
            out.extend(files)
        else:
            out.append(s)
    return out


def _inputs(scenarios: list[Path], seeds: str, data: Path, runner: str, address: Optional[str],
            sets: Optional[list[str]], min_pass: float = 1.0) -> dict[str, Any]:
    """The sweep flow's parameters, checked (InputError / ScenarioError, exit 2) before anything runs."""
    from knoxel.evaluation import sweep as helpers
    from knoxel.cli import parse_overrides
    from knoxel.errors import InputError

    helpers.check_runner(runner, address)
    min_pass = helpers.check_min_pass(min_pass)
    # looked up, not imported: importing it imports distributed, whose logging is set up on import
    # (knoxel.flows.sweep quiets it first)
    if runner == "dask" and importlib.util.find_spec("prefect_dask") is None:
        raise InputError("--runner dask needs prefect-dask: pip install prefect-dask")
    seed_list = helpers.parse_seeds(seeds)
    overrides = parse_overrides(sets)
    paths = [str(p.resolve()) for p in expand_scenarios(scenarios)]
    data_dir = str(Path(data).resolve())
    helpers.plan_runs(paths, seed_list, data_dir, overrides)
    return {"scenarios": paths, "seeds": seed_list, "data_dir": data_dir, "runner": runner, "address": address,
            "overrides": overrides, "min_pass": min_pass}


def sweep_table(df, title: str):
    from rich.table import Table

    from knoxel.evaluation.sweep import VERDICT

    t = Table(title=title, title_justify="left")
    for c, j in (("scenario", "left"), ("seed", "right"), ("verdict", "left"), ("formulas", "left"),
                 ("plan", "right"), ("seconds", "right"), ("data dir / what failed", "left")):
        t.add_column(c, justify=j)
    for r in df.itertuples():
        if r.error:
            verdict, note = "[red]ERROR[/]", r.error
        elif r.passed:
            verdict, note = "[green]PASS[/]", r.data_dir
        else:
            failed = [k for k in VERDICT if k != "passed" and not getattr(r, k)]
            verdict, note = "[red]FAIL[/]", f"not: {', '.join(failed)}  ({r.data_dir})"
        plan = "-" if r.plan_length != r.plan_length else f"{int(r.plan_length)} / {r.plan_cost:g}"
        t.add_row(r.scenario, str(r.seed), verdict, r.formulas or "-", plan, f"{r.seconds:.1f}", note)
    return t


def _print_sweep(data: Path, runner: str, address: Optional[str], version: Optional[str],
                 seconds: Optional[float] = None) -> None:
    from knoxel.cli import out
    from knoxel.evaluation.sweep import pass_rate_lines
    from knoxel.evaluation.sweep_history import change_lines
    from knoxel.report import views
    from knoxel.store import Store

    store = Store(data)
    ref = store.resolve("sweep", version)
    df = store.load(ref)
    secs = seconds if seconds is not None else store.manifest(ref).get("seconds", 0)
    where = f"{runner}" + (f" at {address}" if address else "")
    out.print(sweep_table(df, f"knoxel sweep  (data: {data}, runner: {where}, {secs or 0:.0f} s)"))
    for line in pass_rate_lines(df):
        out.print(line, highlight=False, soft_wrap=True)
    changed = views.sweep(store, ref).json["changes"]
    for line in change_lines(changed):
        out.print(f"since the sweep before: {line}" if changed else line, highlight=False, soft_wrap=True)
    out.print(f"sweep@{ref.version} in {data}  (knoxel show sweep --data {data}; knoxel report --data {data})",
              highlight=False, soft_wrap=True)


def register(app: typer.Typer) -> None:
    from knoxel.cli import DATA, DEBUG, SET, err, reported
    from knoxel.errors import InputError

    @app.command()
    def sweep(scenarios: list[Path] = typer.Argument(..., help="scenario files, or folders of them (their *.yaml)"), seeds: str = SEEDS,
              data: Path = DATA, runner: str = RUNNER, address: Optional[str] = ADDRESS,
              min_pass: float = MIN_PASS, set_: Optional[list[str]] = SET, debug: bool = DEBUG) -> None:
        """Run each SCENARIO for each seed (DATA/<scenario>/seed-<n>), judge each run, print the pass rates."""
        with reported(debug):
            params = _inputs(scenarios, seeds, data, runner, address, set_, min_pass)
            from knoxel.cli import connect

            connect()
            from knoxel.flows.sweep import sweep as sweep_flow
            from knoxel.evaluation.sweep import BelowMinPass

            try:
                df = sweep_flow(**params)
            except BelowMinPass as below:
                # The sweep ran through and is stored: show it, then fail with the one line.
                _print_sweep(data, runner, address, version=below.version)
                raise
            _print_sweep(data, runner, address, version=df.attrs.get("version"), seconds=df.attrs.get("seconds"))

    @app.command()
    def serve(scenarios: list[Path] = typer.Argument(..., help="scenario files"),
              cron: str = typer.Option(..., "--cron", help='when to sweep, a cron expression ("0 3 * * *": 03:00 daily)'),
              seeds: str = SEEDS, data: Path = DATA,
              name: str = typer.Option("regression", "--name", help="the deployment's name (knoxel-sweep/NAME)"),
              runner: str = RUNNER, address: Optional[str] = ADDRESS, min_pass: float = MIN_PASS,
              set_: Optional[list[str]] = SET, debug: bool = DEBUG) -> None:
        """Serve the sweep as a scheduled deployment on the Prefect server at PREFECT_API_URL (until Ctrl-C)."""
        with reported(debug):
            try:
                from prefect.settings import PREFECT_API_URL

                if not (os.environ.get("PREFECT_API_URL") or PREFECT_API_URL.value()):
                    raise InputError("serve needs a real Prefect server: set PREFECT_API_URL "
                                     "(e.g. http://127.0.0.1:4200/api after `prefect server start`)")
                if not name.strip():
                    raise InputError("--name: empty")
                _check_cron(cron)
                params = _inputs(scenarios, seeds, data, runner, address, set_, min_pass)
                from prefect.types.entrypoint import EntrypointType

                from knoxel.flows.sweep import sweep as sweep_flow

                # The module path (flows.sweep.sweep) imports from anywhere: the project is installed.
                sweep_flow.serve(name=name, cron=cron, parameters=params, entrypoint_type=EntrypointType.MODULE_PATH,
                                 description=f"knoxel regression sweep: {len(params['scenarios'])} scenario(s) x "
                                             f"seeds {seeds} into {params['data_dir']}",
                                 tags=["knoxel", "sweep"])
            except KeyboardInterrupt:  # pragma: no cover - Ctrl-C ends serving
                err.print("knoxel: stopped serving", highlight=False)


def _check_cron(cron: str) -> None:
    from knoxel.errors import InputError
    from prefect.client.schemas.schedules import CronSchedule

    try:
        CronSchedule(cron=cron)
    except Exception as e:  # noqa: BLE001 - pydantic's message
        errors = getattr(e, "errors", None)
        msg = errors()[0]["msg"] if callable(errors) and errors() else str(e).strip().splitlines()[0]
        raise InputError(f"--cron {cron!r}: not a cron expression: {msg}") from None
