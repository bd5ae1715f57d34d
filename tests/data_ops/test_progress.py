"""The progress hook: silent unless stdout is a terminal (and KNOXEL_PROGRESS is not 0); nested lines share one display."""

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


def _run_in_pty(env_extra: dict[str, str], script: str = SCRIPT) -> str:
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="80", TERM="xterm", **env_extra)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=slave, stderr=slave, stdin=slave, env=env)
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


NESTED = """
import time
from knoxel.progress import board, busy, progress, status
with board() as show:
    show("a", "a: running keyframes")
    show("b", "b: running plan")
    with status("execute"):
        with progress(3, "executing the plan") as advance:
            for _ in range(3):
                time.sleep(0.15)
                advance()
    print("printed above the lines")
    show("a", None)
with busy("connecting to the Prefect server"):
    time.sleep(0.15)
print("done")
"""


def test_lines_and_bars_nest_in_one_display_on_a_terminal():
    """A status inside a board and a bar inside a status share one live display (rich allows
    one: a second would raise LiveError); every line is drawn, and the script ends cleanly."""
    import re

    shown = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", _run_in_pty({}, NESTED))
    for text in ("a: running keyframes", "b: running plan", "running execute", "executing the plan",
                 "printed above the lines", "connecting to the Prefect server", "done"):
        assert text in shown, (text, shown)
    assert "Error" not in shown and "Traceback" not in shown, shown
