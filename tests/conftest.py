"""Shared fixtures: one real Prefect server per test process, the session's scenario runs, xdist groups.

Starting Prefect's temporary server costs seconds per process, and the CLI tests start many
processes, so the session starts one real ``prefect server start`` on loopback and points
every flow (in this process and in the CLI's subprocesses) at it with PREFECT_API_URL. Under
pytest-xdist each worker starts its own, when a test first needs it; the tests that read a
shared run from the server are in that run's xdist group, so they run beside it.

A knoxel command run without PREFECT_API_URL starts knoxel's background server
(``knoxel.service.prefect_server``); the session stops any that started while it ran, and a short idle
time stops them even if the session itself is killed.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

import knoxel.service.prefect_env  # noqa: F401  (before anything imports Prefect)
from knoxel.service import prefect_server as background_server
from tests.support import BIN, SCENARIOS, Runs


os.environ.setdefault(background_server.IDLE_ENV, "120")  # s: servers of killed test sessions do not linger


_BEGAN = time.time()


def pytest_sessionfinish(session):
    """Stop the background server of the default home if this session started it and no command
    uses it (a knoxel command run beside the suite in the same checkout may have found it: it is
    left to the idle time set above); with pytest-xdist, in the controlling process only, once
    every worker is done."""
    if hasattr(session.config, "workerinput"):
        return
    from knoxel.service.prefect_env import prefect_home

    home = prefect_home()
    record = background_server.read_record(background_server.Files(home))
    if record is not None and record.started >= _BEGAN:
        background_server.stop(home, unused_only=True)


def pytest_collection_modifyitems(config, items):
    """How pytest-xdist (``-n 2 --dist loadgroup``, see the Makefile) shares the work out.

    A group runs whole on one worker: a test module whose tests use a module (or class)
    fixture is a group of its own, so that the fixture (its end-to-end runs) is made once; tests
    marked ``xdist_group("...")`` join that group, for a session fixture they share (a sweep, a
    scenario's run in ``scenario_runs``). Every other test goes wherever a worker is free: one
    module of many quick tests does not hold a worker alone at the end. Groups are handed out in
    order: first those with a shared run (the largest), then the other slow ones, so that the
    quick ones fill in beside them at the end.
    """
    shared = {_group(i) for i in items if _group(i)}
    groups = _fixture_groups(items)
    for item in items:
        if item.nodeid in groups:
            item.add_marker(pytest.mark.xdist_group(groups[item.nodeid]))
    if hasattr(config, "workerinput"):  # both workers sort alike: their collections must agree
        slow = {_group(i) for i in items if i.get_closest_marker("slow")}

        def late(i) -> tuple[bool, bool]:
            g = _group(i)
            return (g not in slow if g else not i.get_closest_marker("slow"), g not in shared)

        items.sort(key=late)  # stable within a group


def _module(item) -> str:
    return item.nodeid.split("::")[0]


def _shared_fixtures(item) -> set[str] | None:
    """The fixtures ``item`` shares with other tests and must run beside: None for a module (or
    class) fixture (its module is its group); else the session fixtures of test folders (a
    recorded demonstration, a planning task), not those of this file (the worker's Prefect
    server; ``scenario_runs`` is grouped by the markers of its users)."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return None  # not a plain test function: keep its module together
    shared = set()
    for defs in info.name2fixturedefs.values():
        if not defs:
            continue
        d = defs[-1]
        if d.scope in ("module", "class", "package"):
            return None
        where = getattr(d.func, "__module__", "") or ""
        if d.scope == "session" and where.startswith("tests.") and where != __name__:
            shared.add(f"{where}.{d.argname}")
    return shared


def _fixture_groups(items) -> dict[str, str]:
    """Per test without a group marker, its group (absent: none, it goes wherever a worker is
    free): its module's, or one per set of tests linked by the session fixtures they share."""
    parent: dict[str, str] = {}

    def root(x: str) -> str:
        while parent.setdefault(x, x) != x:
            x = parent[x]
        return x

    groups, linked = {}, {}
    for item in items:
        if _group(item):
            continue
        shared = _shared_fixtures(item)
        if shared is None:
            groups[item.nodeid] = _module(item)
        elif shared:
            first, *rest = sorted(shared)
            for other in rest:
                parent[root(other)] = root(first)
            linked[item.nodeid] = first
    for nodeid, fixture in linked.items():
        groups[nodeid] = "fixtures:" + root(fixture)
    return groups


def _group(item) -> str:
    return "_".join(sorted(str(m.args[0] if m.args else m.kwargs.get("name")) for m in item.iter_markers("xdist_group")))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def scenario_runs(tmp_path_factory, prefect_server) -> Runs:
    """One real `knoxel run` per scenario for the whole session; read-only (copy to change)."""
    return Runs(tmp_path_factory.mktemp("runs"))


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    return SCENARIOS


def _template(tmp_path_factory) -> Path:
    """Where this worker keeps the copy of its session server's fresh database (``prefect_home``)."""
    return tmp_path_factory.getbasetemp() / "prefect-template"


def _keep_as_template(home: Path, template: Path) -> None:
    """A copy of a fresh server's database (migrated, blocks registered), taken before any run,
    for the Prefect homes tests make: a server started in an empty home spends 8-10 s of CPU on
    the migrations alone, and some 15 tests start one (what they test starts the server, not
    the migrations). SQLite's backup API, since the server has the file open."""
    import sqlite3

    template.mkdir()
    src, dst = sqlite3.connect(home / "prefect.db"), sqlite3.connect(template / "prefect.db")
    try:
        src.backup(dst)
    finally:
        dst.close()
        src.close()
    if (home / "memo_store.toml").is_file():  # the blocks' registration, memoised by Prefect
        shutil.copy2(home / "memo_store.toml", template / "memo_store.toml")


@pytest.fixture(scope="session")
def prefect_home(prefect_server, tmp_path_factory):
    """Make a Prefect home for a test's own server: ``prefect_home(path)`` returns ``path``,
    holding a copy of a freshly started server's database (as after a first start)."""
    template = _template(tmp_path_factory)

    def make(path: Path) -> Path:
        shutil.copytree(template, path, dirs_exist_ok=True)
        return path

    return make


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
    _keep_as_template(home, _template(tmp_path_factory))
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
