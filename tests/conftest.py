"""Shared fixtures: the project's scenarios, and one real Prefect server for the test session.

Starting Prefect's temporary server costs seconds per process, and the CLI tests start many
processes, so the session starts one real ``prefect server start`` on loopback and points
every flow (in this process and in the CLI's subprocesses) at it with PREFECT_API_URL.

A knoxel command run without PREFECT_API_URL starts knoxel's background server
(``knoxel.prefect_server``); the session stops any that started while it ran, and a short idle
time stops them even if the session itself is killed.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

import knoxel.prefect_env  # noqa: F401  (before anything imports Prefect)
from knoxel import prefect_server as background_server

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
BIN = Path(sys.executable).parent


os.environ.setdefault(background_server.IDLE_ENV, "120")  # s: servers of killed test sessions do not linger


@pytest.fixture(scope="session", autouse=True)
def no_background_server_left():
    """Stop the background server of the default home if this session started it."""
    from knoxel.prefect_env import prefect_home

    home, began = prefect_home(), time.time()
    yield
    record = background_server.read_record(background_server.Files(home))
    if record is not None and record.started >= began:
        background_server.stop(home)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    return SCENARIOS


@pytest.fixture(scope="session")
def prefect_server(tmp_path_factory):
    """A real Prefect server on 127.0.0.1 for the whole session; yields its API URL."""
    home = tmp_path_factory.mktemp("prefect-home")
    port = _free_port()
    env = dict(os.environ, PREFECT_HOME=str(home), PREFECT_SERVER_ANALYTICS_ENABLED="false",
               PREFECT_SERVER_UI_ENABLED="false", PREFECT_API_URL="")
    env.pop("PREFECT_API_URL")
    log = open(home / "server.log", "w")
    proc = subprocess.Popen([str(BIN / "prefect"), "server", "start", "--host", "127.0.0.1", "--port", str(port)],
                            env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}/api"
    deadline = time.time() + 180
    while True:
        try:
            with urllib.request.urlopen(f"{url}/health", timeout=2) as r:
                if r.status == 200:
                    break
        except OSError:
            pass
        if proc.poll() is not None or time.time() > deadline:
            proc.kill()
            raise RuntimeError(f"prefect server did not start: see {home / 'server.log'}")
        time.sleep(0.5)
    old = {k: os.environ.get(k) for k in ("PREFECT_API_URL", "PREFECT_HOME")}
    os.environ["PREFECT_API_URL"] = url
    os.environ["PREFECT_HOME"] = str(home)
    try:
        from prefect.settings import PREFECT_API_URL, temporary_settings

        with temporary_settings({PREFECT_API_URL: url}):
            yield url
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


def knoxel_cli(*args: str, cwd: Path | None = None, timeout: float = 900) -> subprocess.CompletedProcess:
    """Run the real `knoxel` console script."""
    return subprocess.run([str(BIN / "knoxel"), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=timeout)
