"""`knoxel report`: one self-contained HTML page about the latest run in a data dir, or about
the latest sweep when the data dir holds sweeps (``knoxel sweep --data DIR``) and no run."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from knoxel.cli.commands import flag


def register(app: typer.Typer) -> None:
    @app.command()
    def report(data: Path = typer.Option(Path("data"), "--data", help="the data dir artifacts are versioned in"),
               out: Optional[Path] = typer.Option(None, "--out", help="the HTML file to write (default DATA/report.html)"),
               no_movies: bool = flag("--no-movies", "leave out the animated GIFs (faster)"),
               debug: bool = flag("--debug", "show tracebacks")) -> None:
        """Write an HTML report of the latest run in DATA, or of its latest sweep with a report per run, and print its path."""
        from knoxel.cli import reported

        with reported(debug):
            from knoxel.errors import InputError
            from knoxel.report import write_report
            from knoxel.store import Store

            if not Path(data).is_dir():
                raise InputError(f"--data {data}: no such data dir")
            from knoxel.progress import busy

            store = Store(data)
            with busy("writing the report"):  # on a terminal: its animations take a while
                if store.versions("sweep") and not store.runs():
                    from knoxel.report.sweep import write_sweep_report

                    path = write_sweep_report(store, out, movies=not no_movies)
                else:
                    path = write_report(store, out, movies=not no_movies)
            print(path)
