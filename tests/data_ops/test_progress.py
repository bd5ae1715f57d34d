"""The progress hook: silent unless stdout is a terminal (and KNOXEL_PROGRESS is not 0)."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys

from knoxel.progress import enabled, progress

SCRIPT = """
import time
from knoxel.progress import progress
with progress(3, "simulating demonstrations") as advance:
    for _ in range(3):
        time.sleep(0.15)
        advance()
print("done")
"""


def test_silent_without_a_tty(capsys):
    assert not enabled()
    with progress(5, "simulating demonstrations") as advance:
        for _ in range(5):
            advance()
        advance(0, total=7)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


def _run_in_pty(env_extra: dict[str, str]) -> str:
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="80", TERM="xterm", **env_extra)
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT], stdout=slave, stderr=slave, stdin=slave, env=env)
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 30)
        if not ready:
            break
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    proc.wait(timeout=30)
    os.close(master)
    return b"".join(chunks).decode(errors="replace")


def test_bar_on_a_terminal_and_none_with_knoxel_progress_0():
    shown = _run_in_pty({})
    assert "simulating demonstrations" in shown and "done" in shown, shown
    quiet = _run_in_pty({"KNOXEL_PROGRESS": "0"})
    assert "simulating demonstrations" not in quiet and "done" in quiet, quiet
