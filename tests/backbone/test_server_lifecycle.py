"""The background Prefect server's life cycle, with real processes: found, reused, replaced when
dead or hung (but kept while it is in use and answers within the grace), stopped when idle (also after its client was SIGKILLed), one server for two
commands started at once, and a user's PREFECT_API_URL winning over all of it.

Each test has its own Prefect home; the fixture stops whatever server is left in it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from knoxel.service import prefect_server
from knoxel.service.prefect_server import Files, ensure, read_record

pytestmark = pytest.mark.slow  # real servers started, hung, killed and replaced: 20-40 s each

ROOT = Path(__file__).resolve().parents[2]

# A knoxel command's use of the server: connect, say where, then wait as long as told.
CLIENT = """
import json, sys, time
from knoxel.service.prefect_server import connect, read_record, Files
from knoxel.service.prefect_env import prefect_home
url = connect()
print(json.dumps({"url": url, "pid": read_record(Files(prefect_home())).pid}), flush=True)
time.sleep(float(sys.argv[1]))
"""


def _answers(url: str) -> bool:
    """The Prefect API answers: an independent request, not the product's own health helper."""
    try:
        with urllib.request.urlopen(f"{url}/health", timeout=5) as r:
            return r.status == 200 and json.loads(r.read()) is True
    except OSError:
        return False


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(") ", 1)[1][0]
    except (OSError, IndexError):
        return False
    if state == "Z":  # ended; reap it if it is ours
        try:
            os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            pass
        return False
    return True


def _wait_gone(pid: int, within: float) -> bool:
    deadline = time.monotonic() + within
    while _alive(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.2)
    return True


@pytest.fixture
def home(tmp_path, monkeypatch, prefect_home):
    h = prefect_home(tmp_path / "prefect-home")
    env = {k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"}
    env["PREFECT_HOME"] = str(h)
    monkeypatch.delenv("PREFECT_API_URL", raising=False)
    monkeypatch.setenv("PREFECT_HOME", str(h))
    yield h, env
    record = read_record(Files(h))
    prefect_server.stop(h)
    if record is not None:
        assert _wait_gone(record.pid, 30), f"server {record.pid} outlived its test"


def _client(env: dict, hold: float, idle: float | None = None) -> subprocess.Popen:
    env = dict(env, **({prefect_server.IDLE_ENV: str(idle)} if idle else {}))
    return subprocess.Popen([sys.executable, "-c", CLIENT, str(hold)], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _said(proc: subprocess.Popen) -> dict:
    line = proc.stdout.readline()
    assert line, proc.stderr.read() if proc.poll() is not None else "no output"
    return json.loads(line)


def test_found_reused_and_replaced_when_dead(home):
    h, _ = home
    first = ensure(h, idle=300)
    assert _answers(first.url)
    again = ensure(h)
    assert (again.pid, again.url) == (first.pid, first.url)  # found and reused, not restarted
    os.kill(first.pid, signal.SIGKILL)
    assert _wait_gone(first.pid, 10)
    replaced = ensure(h)
    assert replaced.pid != first.pid and _answers(replaced.url)
    assert read_record(Files(h)) == replaced


def test_a_hung_server_is_replaced(home):
    h, _ = home
    hung = ensure(h, idle=300)
    os.kill(hung.pid, signal.SIGSTOP)  # alive, port open, but it answers nothing
    try:
        assert not _answers(hung.url)
        fresh = ensure(h)
        assert fresh.pid != hung.pid and _answers(fresh.url)
        assert _wait_gone(hung.pid, 30)  # the hung one was ended, not left behind
    finally:
        if _alive(hung.pid):
            os.kill(hung.pid, signal.SIGKILL)


def test_a_server_in_use_that_answers_late_is_kept(home):
    """A command using the server must not lose it because the machine was too busy for one
    health check: a stopped server (no answer at all) that resumes within the grace is kept."""
    import threading

    h, env = home
    client = _client(env, 3600, idle=300)
    server = _said(client)
    os.kill(server["pid"], signal.SIGSTOP)
    resume = threading.Timer(6.0, os.kill, (server["pid"], signal.SIGCONT))  # longer than one 3 s check
    started = time.monotonic()
    resume.start()
    try:
        found = ensure(h)
        assert time.monotonic() - started >= 5.5  # it waited for the answer
        assert found.pid == server["pid"] and _answers(server["url"]) and _alive(server["pid"])
    finally:
        resume.cancel()
        os.kill(server["pid"], signal.SIGCONT)
        client.send_signal(signal.SIGKILL)
        client.wait()


def _ending_times(monkeypatch) -> list[float]:
    """When ``prefect_server._end`` is called (it still ends the server): a record, not a stand-in."""
    times, end = [], prefect_server._end

    def recorded(pid, *args, **kwargs):
        times.append(time.monotonic())
        return end(pid, *args, **kwargs)

    monkeypatch.setattr(prefect_server, "_end", recorded)
    return times


def test_a_server_in_use_that_never_answers_is_replaced_after_the_grace(home, monkeypatch):
    h, env = home
    monkeypatch.setattr(prefect_server, "BUSY_GRACE", 4.0)
    ended = _ending_times(monkeypatch)
    client = _client(env, 3600, idle=300)
    hung = _said(client)
    os.kill(hung["pid"], signal.SIGSTOP)
    try:
        started = time.monotonic()
        fresh = ensure(h)
        assert ended and ended[0] - started >= 3.0 + 4.0  # a failed 3 s check, then the whole grace
        assert fresh.pid != hung["pid"] and _answers(fresh.url)
        assert _wait_gone(hung["pid"], 30)
    finally:
        if _alive(hung["pid"]):
            os.kill(hung["pid"], signal.SIGKILL)
        client.send_signal(signal.SIGKILL)
        client.wait()


def test_this_process_s_own_hold_does_not_delay_replacing_a_hung_server(home, monkeypatch):
    """A process that connected before (a notebook's second run, `knoxel demo --jobs 1`) holds the
    server itself: that hold is not another command's, and a hung server is replaced at once."""
    import fcntl

    h, _ = home
    hung = ensure(h, idle=300)
    fd = os.open(Files(h).clients, os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(fd, fcntl.LOCK_SH)  # what connect() keeps
    monkeypatch.setattr(prefect_server, "_held", [fd])
    monkeypatch.setattr(prefect_server, "BUSY_GRACE", 30.0)
    ended = _ending_times(monkeypatch)
    os.kill(hung.pid, signal.SIGSTOP)
    try:
        started = time.monotonic()
        fresh = ensure(h)
        assert ended and ended[0] - started < 3.0 + 15.0  # not the 30 s grace
        assert fresh.pid != hung.pid and _answers(fresh.url)
        assert prefect_server.try_exclusive(Files(h).clients) is None  # its hold was taken again
    finally:
        os.close(fd)
        if _alive(hung.pid):
            os.kill(hung.pid, signal.SIGKILL)


def test_two_commands_started_at_once_share_one_server(home):
    _, env = home
    a, b = _client(env, 0, idle=300), _client(env, 0, idle=300)
    said = [_said(a), _said(b)]
    assert a.wait(60) == 0 and b.wait(60) == 0
    assert said[0] == said[1] and _answers(said[0]["url"])
    supervisors = subprocess.run(["pgrep", "-f", f"knoxel.service.prefect_supervisor --home {env['PREFECT_HOME']} "],
                                 capture_output=True, text=True).stdout.split()
    assert supervisors == [str(said[0]["pid"])]


def test_stops_when_idle_but_not_while_a_command_holds_it_even_after_sigkill(home):
    _, env = home
    client = _client(env, 3600, idle=1.5)
    server = _said(client)
    time.sleep(5)  # more than three idle times, with the command still running
    assert _alive(server["pid"]) and _answers(server["url"])
    client.send_signal(signal.SIGKILL)  # no atexit, no clean-up: the kernel drops its lock
    client.wait()
    assert _wait_gone(server["pid"], 60)
    assert read_record(Files(Path(env["PREFECT_HOME"]))) is None


def test_a_clean_up_stop_leaves_a_server_a_command_holds(home):
    """What the test session's end does to the server it started: a knoxel command run beside
    the suite in the same checkout found it and is using it, so it stays; once that ends, it goes."""
    h, env = home
    client = _client(env, 3600, idle=300)
    server = _said(client)
    try:
        assert prefect_server.stop(h, unused_only=True) is None
        assert _alive(server["pid"]) and _answers(server["url"]) and read_record(Files(h)).pid == server["pid"]
    finally:
        client.send_signal(signal.SIGKILL)
        client.wait()
    assert prefect_server.stop(h, unused_only=True).pid == server["pid"]
    assert _wait_gone(server["pid"], 30) and read_record(Files(h)) is None


def test_user_prefect_api_url_wins(home, monkeypatch):
    h, _ = home
    monkeypatch.setenv("PREFECT_API_URL", "http://127.0.0.1:9/api")
    assert prefect_server.connect(h) == "http://127.0.0.1:9/api"
    assert not Files(h).record.exists()


def test_cli_status_and_stop(home):
    _, env = home
    cli = [str(Path(sys.executable).parent / "knoxel"), "server"]
    r = subprocess.run([*cli, "status"], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "no knoxel Prefect server running" in r.stdout
    record = ensure(Path(env["PREFECT_HOME"]), idle=300)
    r = subprocess.run([*cli, "status"], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and f"pid {record.pid}" in r.stdout and record.url in r.stdout
    r = subprocess.run([*cli, "stop"], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and f"stopped: pid {record.pid}" in r.stdout
    assert _wait_gone(record.pid, 10) and not _answers(record.url)
