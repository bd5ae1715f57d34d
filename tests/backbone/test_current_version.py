"""Which version is current after single-stage reruns, as `knoxel versions` marks it and the API reads it.

Current is the version the most recent run or stage used or made: after a stage rerun that
finds an earlier result (Cached), that earlier version is current although a newer one is on disk.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
KNOXEL = Path(sys.executable).parent / "knoxel"
SCENARIO = ROOT / "scenarios" / "experiment1.yaml"


def _cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(KNOXEL), *map(str, args)], capture_output=True, text=True, cwd=ROOT, timeout=900)


def test_current_is_what_the_last_stage_used_not_the_newest(tmp_path, prefect_server):
    data = tmp_path / "d"
    assert _cli("run", SCENARIO, "--data", data, "--until", "keyframes").returncode == 0
    first = sorted(p.name for p in (data / "keyframes.parquet").iterdir() if p.is_dir())
    r = _cli("stage", "keyframes", SCENARIO, "--data", data, "--set", "keyframes.n_average=5")
    assert r.returncode == 0, r.stderr
    r = _cli("stage", "keyframes", SCENARIO, "--data", data)  # the defaults again: found, Cached
    assert r.returncode == 0, r.stderr
    on_disk = sorted(p.name for p in (data / "keyframes.parquet").iterdir() if p.is_dir())
    assert len(first) == 1 and len(on_disk) == 2 and on_disk[0] == first[0]
    newest_record = json.loads(sorted((data / "runs").glob("*.json"))[-1].read_text())
    assert newest_record["artifacts"]["keyframes"] == first[0]

    listing = _cli("versions", "keyframes", "--data", data).stdout.splitlines()
    marked = [line.split()[0] for line in listing if line.endswith("[current]")]
    assert marked == [first[0]], listing

    import knoxel

    expected = pd.read_parquet(data / "keyframes.parquet" / first[0] / "keyframes.parquet")
    pd.testing.assert_frame_equal(knoxel.load(data)["keyframes"], expected)
    pd.testing.assert_frame_equal(knoxel.kedro_catalog(data).load("keyframes"), expected)
    newest = pd.read_parquet(data / "keyframes.parquet" / on_disk[1] / "keyframes.parquet")
    pd.testing.assert_frame_equal(knoxel.kedro_catalog(data, current=False).load("keyframes"), newest)
