"""The local Prefect server that knoxel commands share: found, health-checked, started, stopped.

The first command that runs a flow starts ``knoxel.service.prefect_supervisor`` in the background; later
commands find it through its record, check its health and use it, so no command pays for a
server start of its own. A user's ``PREFECT_API_URL`` wins over all of this.

Files in Prefect's home (``prefect_env.prefect_home()``):

- ``server.json``: pid, port, API URL and idle time of the running server;
- ``server.lock``: held exclusively while a command finds, starts or stops the server, so two
  commands started at once start one server, and the server cannot withdraw meanwhile (also
  while a server that another command is using is given ``BUSY_GRACE`` to answer);
- ``server.clients``: held shared by every command that uses the server; the server stops
  itself only when it can take it exclusively (the kernel drops a killed command's hold);
- ``server.last_use``: touched when a command starts and ends using the server;
- ``server.log``: the server's output.

No Prefect import here: the URL must be in the environment before Prefect reads its settings.
"""

from __future__ import annotations

import atexit
import fcntl
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

from knoxel.errors import InputError, KnoxelError
from knoxel.service.prefect_env import prefect_home

IDLE_ENV = "KNOXEL_SERVER_IDLE_TIMEOUT"
DEFAULT_IDLE_TIMEOUT = 1800.0  # s without a command before the background server stops itself
START_TIMEOUT = 180.0  # s a loaded 2-core machine may need for the server's first start (migrations)
# s a server that some command is using may take to answer before it counts as hung. Ending it
# ends that command's run ("Failed to reach API"): a sweep's two Dask workers can keep a 2-core
# machine so busy that one health check of 3 s fails, so a server in use gets this long to answer.
BUSY_GRACE = 60.0
SUPERVISOR = "knoxel.service.prefect_supervisor"


class ServerError(KnoxelError):
    """The background Prefect server could not be started."""

    exit_code = 1


@dataclass(frozen=True)
class Files:
    """The server's files in one Prefect home."""

    home: Path

    @property
    def record(self) -> Path:
        return self.home / "server.json"

    @property
    def lock(self) -> Path:
        return self.home / "server.lock"

    @property
    def clients(self) -> Path:
        return self.home / "server.clients"

    @property
    def last_use(self) -> Path:
        return self.home / "server.last_use"

    @property
    def log(self) -> Path:
        return self.home / "server.log"


@dataclass(frozen=True)
class Record:
    pid: int
    port: int
    url: str
    idle_timeout: float
    started: float


def idle_timeout() -> float:
    """The idle time (s) from KNOXEL_SERVER_IDLE_TIMEOUT, else the default."""
    raw = os.environ.get(IDLE_ENV)
    if not raw:
        return DEFAULT_IDLE_TIMEOUT
    try:
        value = float(raw)
    except ValueError:
        value = -1.0
    if not value > 0:
        raise InputError(f"{IDLE_ENV}={raw!r}: expected a positive number of seconds")
    return value


def read_record(files: Files) -> Record | None:
    try:
        return Record(**json.loads(files.record.read_text()))
    except (FileNotFoundError, ValueError, TypeError):
        return None


def _write_record(files: Files, record: Record) -> None:
    tmp = files.record.with_suffix(".tmp")
    tmp.write_text(json.dumps(asdict(record)))
    tmp.replace(files.record)


@contextmanager
def _locked(path: Path, how: int = fcntl.LOCK_EX):
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, how)
        yield fd
    finally:
        os.close(fd)


def is_supervisor(pid: int) -> bool:
    """``pid`` is alive and is a knoxel server (not a reused pid of something else)."""
    if not Path("/proc/self").exists():  # no procfs (macOS): alive is the best we can know
        try:
            os.kill(pid, 0)
        except OSError:
            return False
        return True
    try:
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return False
    return SUPERVISOR.encode() in cmdline


def healthy(url: str, timeout: float = 3.0) -> bool:
    return _health(url, timeout) == "ok"


def _health(url: str, timeout: float) -> str:
    """"ok"; "refused" (nothing listens on its port: the API is gone); or "no answer"."""
    try:
        with urllib.request.urlopen(f"{url}/health", timeout=timeout) as r:
            return "ok" if r.status == 200 else "no answer"
    except urllib.error.URLError as e:  # urlopen wraps a refused connection in one
        return "refused" if isinstance(e.reason, ConnectionRefusedError) else "no answer"
    except (OSError, ValueError):
        return "no answer"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _end(pid: int, grace: float = 20.0) -> None:
    """SIGTERM, then SIGKILL after ``grace`` seconds; waits until the process is gone."""
    if not is_supervisor(pid):
        return
    os.kill(pid, signal.SIGTERM)
    os.kill(pid, signal.SIGCONT)  # a hung (stopped) server must run to act on SIGTERM
    deadline = time.monotonic() + grace
    while is_supervisor(pid) and time.monotonic() < deadline:
        _reap(pid)
        time.sleep(0.1)
    if is_supervisor(pid):
        os.kill(pid, signal.SIGKILL)
        while is_supervisor(pid):
            _reap(pid)
            time.sleep(0.05)


def _reap(pid: int) -> None:
    """Collect ``pid`` if it is our own child (a server this process started), so it is not a zombie."""
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        pass


def _start(files: Files, idle: float) -> Record:
    port = _free_port()
    with open(files.log, "ab") as log:
        proc = subprocess.Popen([sys.executable, "-m", SUPERVISOR, "--home", str(files.home), "--port", str(port),
                                 "--idle", f"{idle:g}"], stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True, env={k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"})
    record = Record(pid=proc.pid, port=port, url=f"http://127.0.0.1:{port}/api", idle_timeout=idle, started=time.time())
    _write_record(files, record)
    files.last_use.touch()  # the idle time counts from the start
    deadline = time.monotonic() + START_TIMEOUT
    while not healthy(record.url, timeout=2.0):
        if proc.poll() is not None or time.monotonic() > deadline:
            _end(proc.pid, grace=5.0)
            proc.poll()
            files.record.unlink(missing_ok=True)
            tail = files.log.read_text(errors="replace").strip().splitlines()[-1:] or ["(no output)"]
            raise ServerError(f"the background Prefect server did not start (see {files.log}): {tail[0]}")
        time.sleep(0.2)
    return record


def ensure(home: Path | None = None, idle: float | None = None) -> Record:
    """The running, healthy server of ``home``; started (or replaced, if dead or unhealthy) if need be.
    One that another command is using and that does not answer gets ``BUSY_GRACE`` first."""
    files = Files(home or prefect_home())
    files.home.mkdir(parents=True, exist_ok=True)
    with _locked(files.lock):
        return _ensure_locked(files, idle)


def _answers_within(record: Record, seconds: float) -> bool:
    """Whether the server answers a health check before ``seconds`` have passed; False at once when
    its port refuses the connection (its API is gone, not slow)."""
    deadline = time.monotonic() + seconds
    while is_supervisor(record.pid) and time.monotonic() < deadline:
        health = _health(record.url, timeout=min(5.0, max(0.5, deadline - time.monotonic())))
        if health != "no answer":
            return health == "ok"
        time.sleep(0.5)
    return False


def _others_hold(files: Files) -> bool:
    """Whether a command other than this process holds the server (``server.clients``). This
    process's own holds (earlier ``connect`` calls) are not: they are let go for the test and
    taken again, which is safe under ``server.lock`` (the server withdraws only with both)."""
    own = [fd for fd in _held if isinstance(fd, int)]
    for fd in own:
        fcntl.flock(fd, fcntl.LOCK_UN)
    try:
        return in_use(files.home)
    finally:
        for fd in own:
            fcntl.flock(fd, fcntl.LOCK_SH)


def _ensure_locked(files: Files, idle: float | None) -> Record:
    record = read_record(files)
    if record is not None and is_supervisor(record.pid):
        if healthy(record.url):
            return record
        if _others_hold(files) and _answers_within(record, BUSY_GRACE):  # busy, not hung: its clients need it
            return record
    if record is not None:
        _end(record.pid)
        files.record.unlink(missing_ok=True)
    return _start(files, idle or idle_timeout())


def start_soon(home: Path | None = None):
    """Begin finding or starting the server in a background thread; the thread (None with the
    user's ``PREFECT_API_URL``: nothing to start).

    For a command whose runs ``connect()`` from processes of their own (``knoxel demo``): the
    server's start overlaps their start-up, and their ``connect`` waits on the lock until it is
    up. The command joins the thread before it exits, so it never leaves a server half started
    (the next command would take it for a hung one). A failure is left for ``connect`` to report.
    """
    if os.environ.get("PREFECT_API_URL"):
        return None
    import threading

    def start() -> None:
        try:
            ensure(home)
        except Exception:  # noqa: BLE001 - connect() starts it again and reports why it cannot
            pass

    thread = threading.Thread(target=start, name="knoxel-server-start", daemon=True)
    thread.start()
    return thread


def try_exclusive(path: Path) -> int | None:
    """An exclusive lock on ``path`` if nobody holds it (its fd: closing it lets go), else None."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def in_use(home: Path | None = None) -> bool:
    """Whether a knoxel command holds the server of ``home`` now (``server.clients``)."""
    files = Files(home or prefect_home())
    if not files.home.exists():
        return False
    fd = try_exclusive(files.clients)
    if fd is None:
        return True
    os.close(fd)
    return False


_last_use: list[Path] = []  # the server.last_use files this process touches when it ends
_held: list = []  # this process's hold on server.clients (and Prefect settings context), kept until exit


def connect(home: Path | None = None) -> str:
    """Point this process (and its children) at the shared server; the API URL.

    With ``PREFECT_API_URL`` set, that server is used and nothing is started. Otherwise the
    background server is found or started, and this process holds it until it exits.
    """
    from knoxel.service import orchestrator

    user = os.environ.get("PREFECT_API_URL")
    if user:
        orchestrator.watch(user)
        return user
    files = Files(home or prefect_home())
    files.home.mkdir(parents=True, exist_ok=True)
    with _locked(files.lock):
        record = _ensure_locked(files, None)
        # Take the hold before letting go of the start lock: the server cannot withdraw between.
        fd = os.open(files.clients, os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(fd, fcntl.LOCK_SH)
        _held.append(fd)
        files.last_use.touch()
    atexit.register(files.last_use.touch)  # the idle time counts from the end of the last command
    _last_use.append(files.last_use)
    os.environ["PREFECT_API_URL"] = record.url
    orchestrator.watch(record.url, record.pid)
    if "prefect.settings" in sys.modules:  # Prefect read its settings at import: tell it too
        from prefect.settings import PREFECT_API_URL, temporary_settings

        context = temporary_settings({PREFECT_API_URL: record.url})
        orchestrator.remember_settings(context.__enter__())  # for the rest of this process
        _held.append(context)
    return record.url


def touch_last_use() -> None:
    """What exit does for a connected command (for one that ends with ``os._exit``)."""
    for path in _last_use:
        try:
            path.touch()
        except OSError:
            pass


def status(home: Path | None = None) -> tuple[Record | None, bool]:
    """The server's record (None if none is running) and whether it answers its health check."""
    files = Files(home or prefect_home())
    record = read_record(files)
    if record is None or not is_supervisor(record.pid):
        return None, False
    return record, healthy(record.url)


def stop(home: Path | None = None, unused_only: bool = False) -> Record | None:
    """Stop the server of ``home``; the record of the one stopped, None if none was running.

    ``unused_only``: only if no command holds it (decided under the start lock, so none can take
    it meanwhile); one in use is left to its idle time. For clean-up that must not end a run it
    did not start (a test session whose server a user's command in the same checkout found)."""
    files = Files(home or prefect_home())
    if not files.home.exists():
        return None
    with _locked(files.lock):
        record = read_record(files)
        if record is None or (unused_only and in_use(files.home)):
            return None
        _end(record.pid)
        files.record.unlink(missing_ok=True)
        return record
