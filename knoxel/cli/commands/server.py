"""`knoxel server status|start|stop`: the background Prefect server the other commands share.

The commands that run flows start it themselves when none is running (``knoxel.service.prefect_server``);
it stops by itself after KNOXEL_SERVER_IDLE_TIMEOUT seconds without a command. With
PREFECT_API_URL set, knoxel uses that server and these commands only say so.
"""

from __future__ import annotations

import os
import time
from typing import Optional

import typer

from knoxel.cli.commands import flag


server_app = typer.Typer(add_completion=False, no_args_is_help=True,
                         help="The background Prefect server shared by knoxel commands: status, start, stop.")


def _user_url() -> Optional[str]:
    url = os.environ.get("PREFECT_API_URL")
    if url:
        typer.echo(f"PREFECT_API_URL is set: knoxel uses {url} and starts no server of its own")
    return url


def _describe(record) -> str:
    ui = record.url.removesuffix("/api")
    return (f"pid {record.pid}, API {record.url}, UI {ui}, up {time.time() - record.started:.0f} s, "
            f"stops after {record.idle_timeout:g} s idle")


@server_app.command()
def status(debug: bool = flag("--debug", "show tracebacks")) -> None:
    """Whether the background server runs, where, and whether it answers (exit 1 if not running)."""
    from knoxel.service.prefect_env import prefect_home
    from knoxel.service.prefect_server import status as server_status

    if _user_url():
        return
    record, ok = server_status()
    if record is None:
        typer.echo(f"no knoxel Prefect server running (home {prefect_home()})")
        raise typer.Exit(1)
    typer.echo(("running: " if ok else "NOT ANSWERING: ") + _describe(record))
    if not ok:
        raise typer.Exit(1)


@server_app.command()
def start(idle: Optional[float] = typer.Option(None, "--idle", help="seconds without a command before it stops"),
          debug: bool = flag("--debug", "show tracebacks")) -> None:
    """Start the background server now (or find the running one)."""
    from knoxel.service.prefect_server import ensure

    if _user_url():
        return
    from knoxel.cli import reported

    with reported(debug):
        typer.echo("running: " + _describe(ensure(idle=idle)))


@server_app.command()
def stop() -> None:
    """Stop the background server."""
    from knoxel.service.prefect_server import stop as server_stop

    record = server_stop()
    typer.echo("no knoxel Prefect server was running" if record is None else f"stopped: pid {record.pid}, {record.url}")


def register(app) -> None:
    app.add_typer(server_app, name="server")
