"""A run SIGKILLed while a stage is writing: nothing partial is ever listed, a rerun recovers.

The kill is real: ``knoxel run`` runs as its own process, the test watches the data dir's
``.staging/`` for a folder named after that process (``<pid>-<hex>``) with a file in it, and
SIGKILLs the process at that moment (plus a small random delay, to land at different points
of the commit: while Kedro writes the Parquet, while manifests are written and fsynced,
between the renames).
"""

from __future__ import annotations

import os
import random
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from tests.support import ROOT, SCENARIOS, knoxel_cli, stage_states
from tests.faults.helpers import check_data_dir, kill, start_cli, staging_dirs

pytestmark = pytest.mark.slow

SCENARIO = SCENARIOS / "experiment1.yaml"
MAX_ATTEMPTS = 4
WANT_CAUGHT = 1


def _own_staging_with_files(data: Path, pid: int) -> bool:
    s = data / ".staging"
    try:
        for d in os.scandir(s):
            if d.name.startswith(f"{pid}-"):
                for _root, _dirs, files in os.walk(d.path):
                    if files:
                        return True
    except FileNotFoundError:
        pass
    return False


def _writer(folder: Path) -> int | None:
    """The process a staging folder is named after (``<pid>-...``, ``.claim-<pid>-...`` while claimed)."""
    m = re.match(r"(?:\.claim-)?(\d+)-", folder.name)
    return int(m.group(1)) if m else None


def _kill_while_writing(data: Path, nth_commit: int, rng: random.Random) -> dict:
    """Start a run, SIGKILL it while its ``nth_commit``-th staging write is under way."""
    proc = start_cli("run", SCENARIO, "--data", data, "--until", "keyframes")
    seen, in_commit, deadline = 0, False, time.time() + 240
    while proc.poll() is None and time.time() < deadline:
        now = _own_staging_with_files(data, proc.pid)
        if now and not in_commit:
            seen += 1
            if seen == nth_commit:
                time.sleep(rng.uniform(0.0, 0.004))
                os.kill(proc.pid, signal.SIGKILL)
                break
        in_commit = now
        time.sleep(0.0005)  # poll fast, but leave the (2-core) machine to the run
    kill(proc)
    debris = [d for d in staging_dirs(data) if d.name.startswith(f"{proc.pid}-") and any(d.rglob("*"))]
    return {"pid": proc.pid, "returncode": proc.returncode, "debris": debris, "commits_seen": seen}


@pytest.fixture(scope="module")
def killed(tmp_path_factory, prefect_server):
    """One data dir, killed mid-write again and again, each rerun going on from what is left."""
    data = tmp_path_factory.mktemp("killed") / "data"
    rng = random.Random(int(os.environ.get("KNOXEL_FAULT_SEED", "7")))
    attempts = []
    caught = 0
    for i in range(MAX_ATTEMPTS):
        a = _kill_while_writing(data, nth_commit=1, rng=rng)
        a["report"] = check_data_dir(data)  # right after the kill, before anyone cleans up
        attempts.append(a)
        caught += bool(a["returncode"] == -signal.SIGKILL and a["debris"])
        if caught >= WANT_CAUGHT:
            break
    rerun = knoxel_cli("run", SCENARIO, "--data", data, "--until", "keyframes")
    return data, attempts, rerun


def test_a_kill_was_really_caught_mid_write(killed):
    _, attempts, _ = killed
    caught = [a for a in attempts if a["returncode"] == -signal.SIGKILL and a["debris"]]
    assert caught, f"no attempt left staging debris: {[(a['returncode'], a['commits_seen']) for a in attempts]}"


def test_no_partial_version_is_ever_listed_after_a_kill(killed):
    _, attempts, _ = killed
    for i, a in enumerate(attempts):
        assert a["report"].problems == [], f"attempt {i} (killed at commit {a['commits_seen']}): {a['report'].problems}"


def test_rerun_after_kills_completes_and_everything_is_readable(killed):
    data, attempts, rerun = killed
    assert rerun.returncode == 0, rerun.stderr
    states = stage_states(rerun.stdout)
    assert {states[s] for s in ("simulate", "camera", "keyframes")} <= {"Completed", "Cached"}
    report = check_data_dir(data, via_cli=True)
    assert report.problems == []
    for name in ("true_poses", "objects", "demo_steps", "frames", "omus", "keyframes", "speed_plot"):
        assert report.visible.get(name), f"no readable version of {name} after the rerun"
    # the killed writers' staging debris is gone (the store cleans dead writers' folders)
    dead = {a["pid"] for a in attempts}
    assert not [d for d in staging_dirs(data) if _writer(d) in dead]
    # what the CLI shows is what the last run used, and it reads
    shown = knoxel_cli("show", "keyframes", "--data", data, "--json")
    assert shown.returncode == 0, shown.stderr


KILL_AT_SECOND_MANIFEST = textwrap.dedent("""
    import os, signal, sys
    from knoxel.store import ArtifactRef, Store
    data = sys.argv[1]
    store = Store(data)
    outputs = {n: store.load(store.latest(n)) for n in ("omus", "keyframes", "speed_plot")}
    real_rename = os.rename
    published = []
    def rename(src, dst):
        if str(dst).endswith("manifest.json"):
            if published:  # one output of the stage is visible; die before the next one is
                os.kill(os.getpid(), signal.SIGKILL)
            published.append(dst)
        return real_rename(src, dst)
    os.rename = rename
    store.commit("keyframes", outputs, {"cache_key": "killed-between-outputs", "inputs": {}})
""")


def test_kill_between_two_outputs_of_one_stage_leaves_nothing_visible(killed, tmp_path):
    """A stage writes several outputs under one version; a kill between their publications
    must not leave some of them listed (README: "A killed run leaves nothing visible")."""
    data, _, rerun = killed
    assert rerun.returncode == 0, rerun.stderr
    copy = tmp_path / "data"
    shutil.copytree(data, copy)
    before = {n: Path(copy / f"{n}.parquet").is_dir() and sorted(os.listdir(copy / f"{n}.parquet"))
              for n in ("omus", "keyframes")}
    proc = subprocess.run([sys.executable, "-c", KILL_AT_SECOND_MANIFEST, str(copy)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    report = check_data_dir(copy, load=False)
    new_omus = sorted(set(report.visible["omus"]) - set(before["omus"]))
    assert report.problems == [] and new_omus == [], (
        f"after a kill between the outputs of one commit, omus lists {new_omus} while keyframes "
        f"and speed_plot do not: {report.problems}")
