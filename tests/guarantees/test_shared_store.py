"""Point 5 of issue 14: a store that is safe when shared.

Staging folders carry a lease (host, process, expiry): a writer on another host is never
swept while its lease holds, whatever its process id means here. gc and a running pipeline
exclude each other through the data dir's lock: two real processes, a `knoxel run` and gc.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from knoxel.errors import StoreBusyError
from knoxel.store.retention import apply_gc, plan_gc
from knoxel.store import Store
from tests.support import SCENARIOS
from tests.faults.helpers import check_data_dir, start_cli


def _dead_pid() -> int:
    return int(subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True).stdout)


def _leased(data: Path, name: str, host: str, pid: int, expires_in: float) -> Path:
    folder = data / ".staging" / name
    folder.mkdir(parents=True)
    (folder / "part.parquet").write_bytes(b"half a table")
    (folder / "lease.json").write_text(json.dumps({"host": host, "pid": pid, "expires": time.time() + expires_in}))
    return folder


def _sweep_in_another_process(data: Path) -> None:
    """A real second process opens the store (which sweeps dead staging) and runs gc."""
    code = ("import sys; from knoxel.store import Store; from knoxel.store.retention import apply_gc, plan_gc; "
            "s = Store(sys.argv[1]); apply_gc(s, plan_gc(s, 1))")
    subprocess.run([sys.executable, "-c", code, str(data)], check=True, timeout=120)


def test_a_writer_on_another_host_is_never_swept_while_its_lease_holds(tmp_path):
    data = tmp_path / "data"
    pid = _dead_pid()  # not alive on this host: the old rule took this for a dead writer
    elsewhere = _leased(data, f"{pid}-remote01", "another-host.example", pid, 600)
    expired = _leased(data, f"{pid}-remote02", "another-host.example", pid, -1)
    here_dead = _leased(data, f"{pid}-local001", socket.gethostname(), pid, 600)
    here_alive = _leased(data, f"{os.getpid()}-local002", socket.gethostname(), os.getpid(), 600)
    _sweep_in_another_process(data)
    assert elsewhere.is_dir() and (elsewhere / "part.parquet").is_file()
    assert here_alive.is_dir()
    assert not expired.exists() and not here_dead.exists()


def test_a_commit_claims_its_staging_folder_with_a_lease(tmp_path, monkeypatch):
    import knoxel.store as st

    seen = {}
    real = st.Store._kedro

    def spy(self, entry, root, *a, **kw):  # look at the staging folder while it is in use
        if root.parent.name == ".staging":
            seen.update(json.loads((root / "lease.json").read_text()))
        return real(self, entry, root, *a, **kw)

    monkeypatch.setattr(st.Store, "_kedro", spy)
    store = Store(tmp_path)
    store.commit("domain", {"domain": "(define (domain d))"}, {})
    assert seen["host"] == socket.gethostname() and seen["pid"] == os.getpid()
    assert time.time() < seen["expires"] <= time.time() + st.LEASE_SECONDS


@pytest.mark.slow
def test_gc_removes_nothing_while_a_pipeline_runs(tmp_path, prefect_server):
    data = tmp_path / "data"
    store = Store(data)
    proc = start_cli("run", SCENARIOS / "experiment1.yaml", "--data", data, "--until", "simulate")
    try:
        deadline = time.time() + 300
        while True:  # wait until the pipeline holds the data dir
            try:
                with store.exclusive():
                    pass
            except StoreBusyError:
                break
            assert proc.poll() is None, proc.communicate()
            assert time.time() < deadline
            time.sleep(0.05)
        before = {p for p in data.rglob("*") if ".staging" not in p.parts}
        with pytest.raises(StoreBusyError, match="a pipeline is running"):
            apply_gc(store, plan_gc(store, keep=1))
        assert all(p.exists() for p in before)  # gc removed nothing
        out, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    report = check_data_dir(data)
    assert not report.problems and report.visible["true_poses"]
    apply_gc(store, plan_gc(store, keep=1))  # the pipeline is done: gc may run, and keeps its versions
    assert check_data_dir(data).visible == report.visible
