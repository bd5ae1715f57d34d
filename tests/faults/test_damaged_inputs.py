"""Damaged and missing inputs after a real run: one clear line, non-zero, nothing read or written.

One real ``knoxel run --until camera`` is shared; each test works on its own copy of the
data dir and damages it for real: one flipped byte in the stored ``frames`` Parquet, or the
only ``frames`` version folder removed with ``rm -r``.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from tests.support import SCENARIOS, knoxel_cli, stage_states
from tests.faults.helpers import one_line, run_records

pytestmark = pytest.mark.slow

SCENARIO = SCENARIOS / "experiment1.yaml"
KEYFRAMES_OUTPUTS = ("omus", "keyframes", "speed_plot")


@pytest.fixture(scope="module")
def camera_run(tmp_path_factory, prefect_server) -> Path:
    data = tmp_path_factory.mktemp("damaged") / "data"
    r = knoxel_cli("run", SCENARIO, "--data", data, "--until", "camera")
    assert r.returncode == 0, r.stderr
    return data


def _copy(src: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "data"
    shutil.copytree(src, dst)
    return dst


def _only_version(data: Path, name: str) -> Path:
    (v,) = [p for p in (data / f"{name}.parquet").iterdir() if p.is_dir()]
    return v


def _nothing_of(data: Path, names) -> bool:
    return not any((data / f"{n}.parquet").exists() or (data / f"{n}.png").exists() for n in names)


@pytest.fixture
def flipped(camera_run, tmp_path) -> tuple[Path, Path]:
    data = _copy(camera_run, tmp_path)
    f = _only_version(data, "frames") / "frames.parquet"
    raw = bytearray(f.read_bytes())
    raw[len(raw) // 2] ^= 0x01  # one bit of one byte, inside the data pages
    f.write_bytes(bytes(raw))
    return data, f


def test_flipped_byte_show_reports_the_checksum(flipped):
    data, f = flipped
    r = knoxel_cli("show", "frames", "--data", data)
    assert r.returncode != 0
    assert one_line(r.stderr), r.stderr
    assert "checksum" in r.stderr and "frames@" in r.stderr
    assert r.stdout.strip() == ""  # nothing of the damaged table was printed


def test_flipped_byte_stage_reports_it_and_writes_nothing(flipped):
    data, f = flipped
    runs_before = len(run_records(data))
    r = knoxel_cli("stage", "keyframes", SCENARIO, "--data", data)
    assert r.returncode != 0
    assert one_line(r.stderr), r.stderr
    assert "checksum" in r.stderr and "frames@" in r.stderr
    # the stage never got past loading its input: nothing of it was written
    assert _nothing_of(data, KEYFRAMES_OUTPUTS)
    assert len(run_records(data)) <= runs_before + 1


def test_flipped_byte_can_be_repaired_as_the_error_says(flipped):
    """The error says "rerun stage camera to write a new version": doing so must heal the
    data dir, i.e. a damaged version must never be served as a cache hit."""
    data, f = flipped
    damaged = f.parent.name
    r = knoxel_cli("stage", "camera", SCENARIO, "--data", data)
    assert r.returncode == 0, r.stderr
    fixed = knoxel_cli("stage", "keyframes", SCENARIO, "--data", data)
    assert fixed.returncode == 0, (
        f"`knoxel stage camera` answered {stage_states(r.stdout)} and served the damaged "
        f"frames@{damaged} again; keyframes still fails: {fixed.stderr.strip()}")
    assert stage_states(fixed.stdout) == {"keyframes": "Completed"}
    # the recomputed version was named, once, in a warning
    assert one_line(r.stderr) and f"frames@{damaged}" in r.stderr and "damaged" in r.stderr, r.stderr


def test_a_damaged_manifest_is_named_and_its_version_recomputed(camera_run, tmp_path):
    data = _copy(camera_run, tmp_path)
    version = _only_version(data, "frames")
    (version / "manifest.json").write_text('{"artifact": "frames", "vers')  # cut short, as by a crash
    r = knoxel_cli("run", SCENARIO, "--data", data, "--until", "camera")
    assert r.returncode == 0, r.stderr
    assert stage_states(r.stdout)["camera"] == "Completed"
    assert f"frames@{version.name}" in r.stderr and "manifest" in r.stderr, r.stderr
    assert len([line for line in r.stderr.splitlines() if "damaged" in line]) == 1, r.stderr


@pytest.fixture
def frames_removed(camera_run, tmp_path) -> Path:
    data = _copy(camera_run, tmp_path)
    subprocess.run(["rm", "-r", str(_only_version(data, "frames"))], check=True)
    return data


def test_missing_input_version_is_one_clear_error(frames_removed):
    data = frames_removed
    runs_before = len(run_records(data))
    r = knoxel_cli("stage", "keyframes", SCENARIO, "--data", data)
    assert r.returncode == 2, r.stderr
    assert one_line(r.stderr), f"expected one line on stderr, got:\n{r.stderr}"
    assert r.stderr.startswith("knoxel: ") and "'frames'" in r.stderr
    assert _nothing_of(data, KEYFRAMES_OUTPUTS)
    assert len(run_records(data)) == runs_before


def test_missing_input_version_show_and_versions_say_so(frames_removed):
    data = frames_removed
    for args in (("show", "frames"), ("versions", "frames")):
        r = knoxel_cli(*args, "--data", data)
        assert r.returncode == 2 and one_line(r.stderr) and "'frames'" in r.stderr, (args, r.stderr)


def test_missing_input_version_a_rerun_writes_it_again(frames_removed):
    data = frames_removed
    r = knoxel_cli("run", SCENARIO, "--data", data, "--until", "camera")
    assert r.returncode == 0, r.stderr
    states = stage_states(r.stdout)
    # simulate is Cached unless its code changed since the shared run (others edit the code)
    assert states["simulate"] in ("Cached", "Completed") and states["camera"] == "Completed"
    shown = knoxel_cli("show", "frames", "--data", data, "--json")
    assert shown.returncode == 0, shown.stderr
