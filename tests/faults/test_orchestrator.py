"""knoxel.service.orchestrator in real processes, fast: a command whose server process is gone ends
with its own exit code and one line; one whose server is alive ends as it always did.

The "server" is a real process whose command line names knoxel's supervisor module (which is
what ``prefect_server.is_supervisor`` recognises); the end-to-end case, the real Prefect server
SIGKILLed during a real run, is ``test_lost_server.py``.
"""

from __future__ import annotations

import subprocess
import sys

from tests.support import ROOT

COMMAND = """
import sys
from knoxel.service import orchestrator
orchestrator.watch("http://127.0.0.1:9/api", int(sys.argv[1]))
with orchestrator.ending_command():
    print("the work is done", flush=True)
    raise SystemExit(int(sys.argv[2]))
"""


def _command(server_pid: int, code: int) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", COMMAND, str(server_pid), str(code)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def _server_stand_in() -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)", "knoxel.service.prefect_supervisor"])


def test_a_gone_server_is_one_line_and_the_works_exit_code():
    gone = _server_stand_in()
    gone.kill()
    gone.wait()
    for code in (0, 1, 3):
        r = _command(gone.pid, code)
        assert r.returncode == code, r.stderr
        assert r.stdout == "the work is done\n"
        lines = r.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("knoxel: the Prefect server (http://127.0.0.1:9/api) went away")
        assert "records" in lines[0] and "incomplete" in lines[0]


def test_a_live_server_changes_nothing():
    alive = _server_stand_in()
    try:
        for code in (0, 2):
            r = _command(alive.pid, code)
            assert (r.returncode, r.stdout, r.stderr) == (code, "the work is done\n", "")
    finally:
        alive.kill()
        alive.wait()
