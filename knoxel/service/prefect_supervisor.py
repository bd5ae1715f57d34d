"""The background Prefect server's own process: the API and UI in-process, and its idle watchdog.

    python -m knoxel.service.prefect_supervisor --home DIR --port PORT --idle SECONDS

Started (detached) by ``knoxel.service.prefect_server``; never by hand. The Prefect server runs in this
very process (uvicorn, Prefect's ``create_app``), so there is no child to orphan: whatever ends
this process ends the server. The watchdog ends it after ``--idle`` seconds in which no knoxel
command used it, so a command killed with SIGKILL cannot leave it running forever: the kernel
drops a dead command's lock, and the idle time then runs out.
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import threading
import time
from pathlib import Path

from knoxel.service.prefect_server import Files, read_record, try_exclusive


def is_idle(files: Files, idle: float, now: float) -> bool:
    """No command holds the server and the last one let go more than ``idle`` seconds ago."""
    try:
        last = files.last_use.stat().st_mtime
    except FileNotFoundError:
        last = 0.0
    return now - last >= idle


def _withdraw(files: Files, idle: float) -> bool:
    """Stop taking clients if idle: drop the record (ours only) under both locks. True if done."""
    if not is_idle(files, idle, time.time()):
        return False
    start_fd = try_exclusive(files.lock)  # a command is finding or starting the server: not now
    if start_fd is None:
        return False
    try:
        clients_fd = try_exclusive(files.clients)  # a command is using the server: not now
        if clients_fd is None:
            return False
        os.close(clients_fd)
        if not is_idle(files, idle, time.time()):
            return False
        record = read_record(files)
        if record is not None and record.pid == os.getpid():
            files.record.unlink(missing_ok=True)
        return True
    finally:
        os.close(start_fd)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--idle", type=float, required=True, help="seconds without a client before the server stops")
    args = ap.parse_args(argv)
    os.environ["PREFECT_HOME"] = str(args.home)
    os.environ.pop("PREFECT_API_URL", None)  # this process is the server, not a client of one
    os.environ["PREFECT_SERVER_UI_ENABLED"] = "true"  # every run stays visible in Prefect's UI
    os.environ["PREFECT_UI_ENABLED"] = "true"
    # The UI is a page that calls the API from the browser: without this it calls Prefect's default
    # port (4200), not this server's, and shows "Can't connect to Server API".
    os.environ["PREFECT_UI_API_URL"] = f"http://127.0.0.1:{args.port}/api"
    files = Files(args.home)
    # knoxel._gc: no collection while Prefect's server is imported and started (a quarter of its CPU
    # went to full passes over objects that live as long as it does); once it serves they are frozen.
    # Not collected first: what was garbage then (~6,500 objects) stays, rather than a 0.4 s full pass
    # holding the interpreter while the first commands connect.
    gc.disable()

    import uvicorn

    config = uvicorn.Config("prefect.server.api.server:create_app", factory=True, host="127.0.0.1",
                            port=args.port, log_level="error", lifespan="on")
    server = uvicorn.Server(config)
    period = max(0.2, min(5.0, args.idle / 4))

    def watchdog() -> None:
        while not (server.started or server.should_exit):
            time.sleep(0.05)
        gc.freeze()
        gc.enable()
        while not server.should_exit:
            time.sleep(period)
            if _withdraw(files, args.idle):
                print(f"idle for {args.idle:g} s: stopping", flush=True)
                server.should_exit = True

    threading.Thread(target=watchdog, name="idle-watchdog", daemon=True).start()
    try:
        server.run()
    finally:
        record = read_record(files)
        if record is not None and record.pid == os.getpid():
            files.record.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
