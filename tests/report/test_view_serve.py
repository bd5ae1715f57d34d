"""`knoxel view --serve`: Rerun's web viewer, headless: it serves, prints the address a browser
opens, and Ctrl-C (SIGINT) or SIGTERM stops it and everything it started, with exit 0; a port already
taken is one line and a non-zero exit.

Real processes throughout: the `knoxel` command, Rerun's viewer, HTTP from this test.
"""

from __future__ import annotations

import os
import re
import selectors
import signal
import socket
import subprocess
import time
import urllib.request

import pytest

from tests.support import BIN

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("run-experiment1")]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(1)
        return s.connect_ex(("127.0.0.1", port)) == 0


def _view(data, out, port: int) -> subprocess.Popen:
    # SIGINT as a terminal's Ctrl-C finds it, even if this test runs where it is ignored
    return subprocess.Popen([str(BIN / "knoxel"), "view", "--data", str(data), "--out", str(out), "--fps", "2",
                             "--image-fps", "0", "--serve", "--port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _line(proc: subprocess.Popen, pattern: str, timeout: float = 600) -> re.Match:
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    deadline = time.time() + timeout
    seen = []
    while time.time() < deadline:
        if not sel.select(timeout=5):
            if proc.poll() is not None:
                break
            continue
        line = proc.stdout.readline()
        if not line:
            break
        seen.append(line)
        m = re.search(pattern, line)
        if m:
            return m
    proc.kill()
    raise AssertionError(f"no line matching {pattern!r}; stdout: {''.join(seen)!r}; stderr: {proc.stderr.read()!r}")


@pytest.fixture(scope="module")
def data(scenario_runs):
    data, r = scenario_runs["experiment1"]
    assert r.returncode == 0, r.stderr
    return data


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    out = []
    for d in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{d}/stat") as f:
                stat = f.read()
        except (FileNotFoundError, NotADirectoryError, PermissionError, ProcessLookupError):
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            out.append(int(d))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_serve_answers_http_and_stops_cleanly(data, tmp_path, sig):
    port = _free_port()
    proc = _view(data, tmp_path / "rrd", port)
    try:
        url = _line(proc, r"Rerun's web viewer: (http://127\.0\.0\.1:(\d+)\S*)")
        assert int(url.group(2)) == port
        data_port = int(re.search(r"%3A(\d+)%2F", url.group(1)).group(1))  # where the page finds the recordings
        with urllib.request.urlopen(url.group(1), timeout=30) as r:
            assert r.status == 200 and b"<html" in r.read().lower()
        assert _listening(data_port)
        started = _children(proc.pid)  # Rerun's script (its viewer is that script's child)
        started += [c for p in started for c in _children(p)]
        assert started, "knoxel view --serve started no process"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "stopped" in out and "Traceback" not in err, (out, err)
    assert not _listening(port) and not _listening(data_port)  # nothing it started is left serving
    assert [p for p in started if _alive(p)] == []  # nor running at all


def test_a_port_in_use_is_one_line_and_a_failure(data, tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = subprocess.run([str(BIN / "knoxel"), "view", "--data", str(data), "--out", str(tmp_path / "rrd"),
                            "--fps", "2", "--image-fps", "0", "--serve", "--port", str(port)],
                           capture_output=True, text=True, timeout=600)
    assert r.returncode == 1, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f"port {port}" in lines[0], r.stderr
