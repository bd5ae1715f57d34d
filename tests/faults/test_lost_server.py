"""knoxel's background Prefect server SIGKILLed during a real `knoxel run`.

The run has a Prefect home of its own (no PREFECT_API_URL: knoxel starts its background server
there). The test waits until the run has stored its first artifact version (so the flow run is
under way on that server), SIGKILLs the server's process, and lets the run go on. Then:

- the run ends within 30 s of its last stage (the newest manifest it wrote, read from disk);
- its exit code is that of its work: 0 when its stored outcome says the goal holds, else 1;
- stderr has at most one line about the server, and no traceback;
- the rerun uses a new server the supervisor starts, and every stage of it is Cached.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from knoxel.service import prefect_server
from tests.support import BIN, ROOT, SCENARIOS, stage_states
from tests.faults.helpers import check_data_dir

pytestmark = pytest.mark.slow

SCENARIO = SCENARIOS / "experiment1.yaml"
AFTER_LAST_STAGE = 30.0  # s the issue allows between the last stage's end and the command's end
SERVER_WORDS = ("prefect", "server", "eventsworker", "connecterror", "connection refused", "api")


def _env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"}
    env.update(PREFECT_HOME=str(home), KNOXEL_SERVER_IDLE_TIMEOUT="120")
    return env


def _knoxel(home: Path, *args, **kw) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / "knoxel"), *map(str, args)], cwd=ROOT, env=_env(home),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _manifests(data: Path) -> list[Path]:
    return [p for p in data.glob("*/*/manifest.json") if not p.parts[-3].startswith(".")]


def _record_pid(home: Path) -> int | None:
    try:
        return json.loads((home / "server.json").read_text())["pid"]
    except (OSError, ValueError, KeyError):
        return None


def _outcome(data: Path) -> dict:
    """The run's stored outcome, read from its JSON file (not through the store)."""
    runs = sorted((data / "runs").glob("*.json"))
    version = json.loads(runs[-1].read_text())["artifacts"]["outcome"]
    return json.loads((data / "outcome.json" / version / "outcome.json").read_text())


@pytest.fixture(scope="module")
def killed_server_run(tmp_path_factory, prefect_home):
    root = tmp_path_factory.mktemp("lost-server")
    home, data = prefect_home(root / "prefect"), root / "data"
    try:
        run = _knoxel(home, "run", SCENARIO, "--data", data)
        killed_pid, deadline = None, time.time() + 600
        while run.poll() is None and time.time() < deadline:
            if _manifests(data) and _record_pid(home):
                killed_pid = _record_pid(home)
                os.kill(killed_pid, signal.SIGKILL)
                break
            time.sleep(0.05)
        out, err = run.communicate(timeout=900)
        ended = time.time()
        last_stage = max(p.stat().st_mtime for p in _manifests(data))
        rerun = _knoxel(home, "run", SCENARIO, "--data", data)
        rout, rerr = rerun.communicate(timeout=900)
        return {"home": home, "data": data, "killed_pid": killed_pid, "run": (run.returncode, out, err),
                "after_last_stage": ended - last_stage, "rerun": (rerun.returncode, rout, rerr),
                "rerun_pid": _record_pid(home)}
    finally:
        prefect_server.stop(home)


def test_the_server_was_killed_during_the_run(killed_server_run):
    r = killed_server_run
    assert r["killed_pid"] is not None, "the run ended before the test could kill its server"
    rc, out, _ = r["run"]
    # stages ran after the kill: more than the first stage's outputs were stored
    assert len(stage_states(out)) > 1, out


def test_the_run_ends_soon_after_its_last_stage(killed_server_run):
    r = killed_server_run
    assert r["after_last_stage"] < AFTER_LAST_STAGE, (
        f"the run ended {r['after_last_stage']:.1f} s after its last stage wrote: {r['run'][2][-2000:]}")


def test_the_exit_code_is_that_of_the_work(killed_server_run):
    r = killed_server_run
    rc, out, err = r["run"]
    states = stage_states(out)
    assert states and all(s in ("Completed", "Cached") for s in states.values()), out
    goal = bool(_outcome(r["data"])["goal_satisfied"])
    assert rc == (0 if goal else 1), f"exit {rc}, goal {'holds' if goal else 'does not hold'}: {err}"
    assert check_data_dir(r["data"], load=False).problems == []


def test_at_most_one_line_about_the_server(killed_server_run):
    _, _, err = killed_server_run["run"]
    lines = [line for line in err.splitlines() if line.strip()]
    about = [line for line in lines if any(w in line.lower() for w in SERVER_WORDS)]
    assert len(about) <= 1 and "Traceback" not in err, err[-3000:]
    assert len(lines) == len(about), f"other lines on stderr: {lines}"


def test_the_rerun_uses_a_new_server_and_is_all_cached(killed_server_run):
    r = killed_server_run
    rc, out, err = r["rerun"]
    assert rc == 0, err
    states = stage_states(out)
    assert states and set(states.values()) == {"Cached"}, out
    assert r["rerun_pid"] not in (None, r["killed_pid"])
    assert err.strip() == "", err
