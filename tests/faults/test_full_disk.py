"""A data dir on a file system that fills up during a real run: one line naming the stage, the
artifact and the cause; nothing half-written is left; the rerun on a freed disk completes.

The data dir is a real tmpfs (mounted by the test, so it needs root or CAP_SYS_ADMIN; skipped
otherwise). ``--until simulate`` runs first on a roomy tmpfs; the tmpfs is then shrunk to what
it holds plus two pages: the staging folder's lease fits, the camera's frames (about 25 KiB of
experiment 1's at 5 Hz) do not.
"""

from __future__ import annotations

import os
import re
import subprocess
import uuid

import pytest

from tests.support import SCENARIOS, knoxel_cli, stage_states
from tests.faults.helpers import check_data_dir, one_line, staging_dirs

pytestmark = pytest.mark.slow

SCENARIO = SCENARIOS / "experiment1.yaml"
ROOM = 2 * 4096  # bytes left free once simulate's outputs are stored (tmpfs counts whole pages)


def _mount(path, size: str, remount: bool = False) -> subprocess.CompletedProcess:
    opts = f"remount,size={size}" if remount else f"size={size}"
    return subprocess.run(["mount", "-t", "tmpfs", "-o", opts, f"knoxel-{uuid.uuid4().hex[:6]}", str(path)],
                          capture_output=True, text=True)


def _used(path) -> int:
    st = os.statvfs(path)
    return (st.f_blocks - st.f_bfree) * st.f_frsize


@pytest.fixture(scope="module")
def full_disk(tmp_path_factory, prefect_server):
    data = tmp_path_factory.mktemp("full-disk") / "data"
    data.mkdir()
    if _mount(data, "64m").returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root or CAP_SYS_ADMIN)")
    try:
        first = knoxel_cli("run", SCENARIO, "--data", data, "--until", "simulate")
        assert first.returncode == 0, first.stderr
        shrink = _mount(data, str(_used(data) + ROOM), remount=True)
        assert shrink.returncode == 0, shrink.stderr
        full = knoxel_cli("run", SCENARIO, "--data", data, "--until", "camera")
        after_full = {"report": check_data_dir(data), "staging": [p for d in staging_dirs(data) for p in d.rglob("*")
                                                                  if p.is_file()]}
        grow = _mount(data, "64m", remount=True)
        assert grow.returncode == 0, grow.stderr
        rerun = knoxel_cli("run", SCENARIO, "--data", data, "--until", "camera")
        yield {"data": data, "full": full, "after_full": after_full, "rerun": rerun}
    finally:
        subprocess.run(["umount", "-l", str(data)], capture_output=True)


def test_the_full_disk_is_one_line_naming_stage_artifact_and_cause(full_disk):
    r = full_disk["full"]
    assert r.returncode == 1, r.stderr
    assert one_line(r.stderr), r.stderr
    assert re.fullmatch(r"knoxel: stage camera: no space left on device writing frames", r.stderr.strip()), r.stderr


def test_the_full_disk_leaves_nothing_half_written(full_disk):
    after = full_disk["after_full"]
    assert after["report"].problems == []
    assert after["staging"] == [], after["staging"]
    assert not after["report"].visible.get("frames"), "a frames version was listed after the disk filled"


def test_the_rerun_on_a_freed_disk_completes(full_disk):
    r = full_disk["rerun"]
    assert r.returncode == 0, r.stderr
    ran = {k: v for k, v in stage_states(r.stdout).items() if v != "Skipped"}
    assert ran == {"simulate": "Cached", "camera": "Completed"}, r.stdout
    assert check_data_dir(full_disk["data"]).visible.get("frames")
