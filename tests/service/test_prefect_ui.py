"""Prefect's UI on knoxel's own background server: it talks to that server, and runs carry readable names.

A real server in a private Prefect home, started and stopped by the real commands; the UI's
settings are read back from the running server, and the run names from its API.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
KNOXEL = Path(sys.executable).parent / "knoxel"


def _get(url: str, body: dict | None = None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, headers={"content-type": "application/json"},
                                 method="GET" if body is None else "POST")
    with urllib.request.urlopen(req, timeout=30) as r:
        return r.read().decode()


@pytest.fixture
def own_server(tmp_path, prefect_home):
    env = {k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"}
    env["PREFECT_HOME"] = str(prefect_home(tmp_path / "home"))
    env["KNOXEL_SERVER_IDLE_TIMEOUT"] = "600"  # s: a loaded machine's slow start does not count as idle

    def cli(*args):
        return subprocess.run([str(KNOXEL), *map(str, args)], capture_output=True, text=True, cwd=ROOT, env=env,
                              timeout=900)

    try:
        yield cli
    finally:
        cli("server", "stop")


def test_ui_talks_to_knoxels_server_and_runs_are_named(own_server, tmp_path):
    started = own_server("server", "start")
    assert started.returncode == 0, started.stderr
    status = own_server("server", "status").stdout
    api = re.search(r"API (http://\S+/api)", status).group(1)
    ui = re.search(r"UI (http://\S+?)[,\s]", status).group(1)
    settings = json.loads(_get(f"{ui}/ui-settings"))
    assert settings["api_url"] == api  # not Prefect's default port 4200
    assert "<!DOCTYPE html>" in _get(f"{ui}/")

    r = own_server("run", ROOT / "scenarios" / "experiment1.yaml", "--data", tmp_path / "d", "--until", "camera")
    assert r.returncode == 0, r.stderr
    # the run's own server (the same one, unless it was found unhealthy and replaced: same home, same records)
    api = re.search(r"API (http://\S+/api)", own_server("server", "status").stdout).group(1)
    flow_runs = json.loads(_get(f"{api}/flow_runs/filter", {}))
    assert [f["name"] for f in flow_runs] == ["experiment1-seed1"]
    task_runs = json.loads(_get(f"{api}/task_runs/filter", {}))
    assert sorted(t["name"] for t in task_runs) == ["camera", "simulate"]
