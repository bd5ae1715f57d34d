"""`knoxel view`: Rerun recordings of every demonstration and the reproduction in a data dir (``knoxel.report.viewer``).

With ``--serve`` it then runs Rerun's own web viewer on them (the ``rerun`` program of the
rerun-sdk package: no display needed) and prints the one address a browser opens them at;
Ctrl-C or SIGTERM stops it (exit 0). Rerun picks its data port itself, so two viewers do not collide.
"""

from __future__ import annotations

import contextlib
import re
import subprocess
import sys
import threading
import time
from collections import deque
from pathlib import Path
from typing import Optional

import typer

from knoxel.cli.commands import flag

# Rerun's own line naming the address that opens the viewer connected to its data, e.g.
# "Hosting a web-viewer at http://127.0.0.1:9090 - connect at http://127.0.0.1:9090?url=rerun%2B..."
_CONNECT = re.compile(r"connect at (http\S+)")
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def serve(paths: list[Path], port: int) -> int:
    """Serve ``paths`` in Rerun's web viewer on ``port`` until Ctrl-C (then 0) or until it ends by
    itself (then a ``KnoxelError`` with its last words: a port in use, say)."""
    from knoxel.errors import KnoxelError

    rerun = Path(sys.executable).parent / "rerun"
    cmd = [str(rerun), "--serve-web", "--web-viewer-port", str(port), "--port", "0", *map(str, paths)]
    # a process group of its own (the ``rerun`` script and the viewer it starts): Ctrl-C reaches
    # knoxel, which stops the whole group and waits for it, so no viewer outlives the command
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, errors="replace", process_group=0)
    said: deque[str] = deque(maxlen=5)
    reader = threading.Thread(target=_announce, args=(proc.stderr, port, said), daemon=True)
    reader.start()
    try:
        with _term_as_ctrl_c():
            code = proc.wait()
    except KeyboardInterrupt:
        _stop(proc)
        print("Rerun's web viewer stopped", flush=True)
        return 0
    reader.join(2)
    raise KnoxelError(f"rerun --serve-web on port {port} ended with code {code}: "
                      f"{' / '.join(said) or 'it said nothing'}")


@contextlib.contextmanager
def _term_as_ctrl_c():
    """SIGTERM (``kill``, a service manager) stops the viewer as Ctrl-C does: Python's default for
    it ends this process at once and leaves Rerun's group, in a process group of its own, serving."""
    import signal

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _announce(stream, port: int, said: deque) -> None:
    """Print the viewer's address once Rerun serves it; keep Rerun's last lines for an error."""
    announced = False
    for line in stream:
        line = _ANSI.sub("", line).strip()
        if not line:
            continue
        said.append(line)
        m = _CONNECT.search(line)
        if m and not announced:
            announced = True
            print(f"Rerun's web viewer: {m.group(1)}  (Ctrl-C stops it)", flush=True)


def _stop(proc: subprocess.Popen, grace: float = 10.0) -> None:
    """Ctrl-C to Rerun's process group, then, after ``grace`` seconds, SIGKILL to what is left of it."""
    import signal

    _signal_group(proc.pid, signal.SIGINT)
    deadline = time.monotonic() + grace
    while _running(proc) and time.monotonic() < deadline:
        time.sleep(0.1)
    if _running(proc):
        _signal_group(proc.pid, signal.SIGKILL)
    proc.wait()


def _signal_group(pgid: int, sig: int) -> bool:
    """Send ``sig`` to the group; False when nothing of it is left."""
    import os

    try:
        os.killpg(pgid, sig)
    except ProcessLookupError:
        return False
    return True


def _running(proc: subprocess.Popen) -> bool:
    """The script or anything it started is still there (signal 0 checks, sends nothing)."""
    return proc.poll() is None or _signal_group(proc.pid, 0)


def register(app: typer.Typer) -> None:
    @app.command()
    def view(data: Path = typer.Option(Path("data"), "--data", help="the data dir artifacts are versioned in"),
             out: Optional[Path] = typer.Option(None, "--out", help="folder for the .rrd files (default DATA/view)"),
             fps: float = typer.Option(10.0, "--fps", help="poses recorded per simulated second"),
             image_fps: float = typer.Option(2.0, "--image-fps", help="camera images per simulated second (0: none)"),
             serve_: bool = flag("--serve", help="then serve Rerun's web viewer on them (Ctrl-C stops)"),
             port: int = typer.Option(9090, "--port", help="the web viewer's HTTP port, with --serve"),
             debug: bool = flag("--debug", help="show tracebacks")) -> None:
        """Write a Rerun recording (.rrd) of each demonstration and of the reproduction, and print their paths."""
        from knoxel.cli import reported

        with reported(debug):
            from knoxel.errors import InputError
            from knoxel.report.viewer import write_recordings

            if not Path(data).is_dir():
                raise InputError(f"--data {data}: no such data dir")
            if not 0 < port < 65536:
                raise InputError(f"--port {port}: expected a TCP port, 1 to 65535")
            from knoxel.progress import busy

            with busy("writing Rerun recordings"):  # on a terminal, with a bar per recording
                paths = write_recordings(data, out, fps=fps, image_fps=image_fps)
            if not paths:
                raise InputError(f"--data {data}: no recorded body states (run the simulate stage first)")
            for path in paths:
                print(path, flush=True)
            if serve_:
                serve(paths, port)
