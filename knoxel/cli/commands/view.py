"""`knoxel view`: Rerun recordings of every demonstration and the reproduction in a data dir (``knoxel.report.viewer``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Optional

import typer

from knoxel.cli.commands import flag


def register(app: typer.Typer) -> None:
    @app.command()
    def view(data: Path = typer.Option(Path("data"), "--data", help="the data dir artifacts are versioned in"),
             out: Optional[Path] = typer.Option(None, "--out", help="folder for the .rrd files (default DATA/view)"),
             fps: float = typer.Option(10.0, "--fps", help="poses recorded per simulated second"),
             image_fps: float = typer.Option(2.0, "--image-fps", help="camera images per simulated second (0: none)"),
             serve: bool = flag("--serve", help="then serve Rerun's web viewer on them (Ctrl-C stops)"),
             port: int = typer.Option(9090, "--port", help="the web viewer's port, with --serve"),
             debug: bool = flag("--debug", help="show tracebacks")) -> None:
        """Write a Rerun recording (.rrd) of each demonstration and of the reproduction, and print their paths."""
        from knoxel.cli import reported

        with reported(debug):
            from knoxel.errors import InputError
            from knoxel.report.viewer import write_recordings

            if not Path(data).is_dir():
                raise InputError(f"--data {data}: no such data dir")
            paths = write_recordings(data, out, fps=fps, image_fps=image_fps)
            if not paths:
                raise InputError(f"--data {data}: no recorded body states (run the simulate stage first)")
            for path in paths:
                print(path)
        if serve:
            rerun = Path(sys.executable).parent / "rerun"
            print(f"Rerun's web viewer: http://127.0.0.1:{port}  (Ctrl-C stops it)", flush=True)
            try:
                subprocess.run([str(rerun), "--serve-web", "--web-viewer-port", str(port), *map(str, paths)], check=False)
            except KeyboardInterrupt:
                raise typer.Exit(130)
