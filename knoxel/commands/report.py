"""`knoxel report`: one self-contained HTML page about the latest run in a data dir."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer


def register(app: typer.Typer) -> None:
    @app.command()
    def report(data: Path = typer.Option(Path("data"), "--data", help="the data dir artifacts are versioned in"),
               out: Optional[Path] = typer.Option(None, "--out", help="the HTML file to write (default DATA/report.html)"),
               no_movies: bool = typer.Option(False, "--no-movies", help="leave out the animated GIFs (faster)"),
               debug: bool = typer.Option(False, "--debug", help="show tracebacks")) -> None:
        """Write an HTML report of the latest run in DATA (figures and GIFs embedded) and print its path."""
        from knoxel.cli import _fail

        try:
            from knoxel.errors import InputError
            from knoxel.report import write_report
            from knoxel.store import Store

            if not Path(data).is_dir():
                raise InputError(f"--data {data}: no such data dir")
            print(write_report(Store(data), out, movies=not no_movies))
        except (Exception,) as e:  # noqa: BLE001 - one line for the user
            _fail(e, debug)
