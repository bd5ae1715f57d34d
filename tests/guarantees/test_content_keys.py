"""Issue 20 points 2 and 3: keys by content, and package data in the code version.

A stage's key is built from the content of its inputs (a hash kept in each version's
manifest), its declared parameters and its code, which covers the package data its modules
read. The fast tests check that on a real store and a copy of the project; the slow one runs
the real pipeline on a copy twice edited: a figure-only change reruns only the stage that
draws it, and a focal colour moved reruns the colour-dependent stages and changes the grounding.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd
import pytest

from knoxel.store import ArtifactRef, Store
from knoxel.tasks import ORDER, STAGES, RunSpec
from tests.support import SCENARIOS
from tests.guarantees.copies import copy_project, knoxel_in
from tests.guarantees.test_code_versions import _runs

# a frames table as the camera writes it (schemas/frames.py)
FRAMES = pd.DataFrame({"demo": [0, 0, 1], "frame": [0, 1, 0], "time": [0.0, 0.1, 0.0], "object_id": ["a", "a", "b"],
                       "x": [0.1, 0.2, 0.3], "y": [0.0, 0.0, 0.1], "z": [0.8, 0.8, 0.8]})


@pytest.fixture
def spec(tmp_path) -> RunSpec:
    return RunSpec(scenario_path=str(SCENARIOS / "experiment1.yaml"), data_dir=str(tmp_path / "data"))


def test_the_same_table_written_twice_has_one_content_hash_and_one_key(spec):
    store = spec.store
    table = FRAMES
    first = store.commit("camera", {"frames": table}, {"params": {}})["frames"]
    again = store.commit("camera", {"frames": table.copy()}, {"params": {}})["frames"]
    assert first.version != again.version
    # the bytes on disk are equal, so the writer put no time or other run-specific thing in them
    assert store.file(first).read_bytes() == store.file(again).read_bytes()
    assert store.content_hash(first) == store.content_hash(again)
    assert json.loads((store.version_dir(first) / "manifest.json").read_text())["checksum"] in store.content_hash(first)
    keyframes = STAGES["keyframes"]
    params = keyframes.parameters(spec)
    key = keyframes.cache_key(spec, {"frames": first}, params)
    assert keyframes.cache_key(spec, {"frames": again}, params) == key
    changed = table.copy()
    changed.iloc[0, changed.columns.get_loc("x")] = float(changed["x"].iloc[0]) + 1.0
    other = store.commit("camera", {"frames": changed}, {"params": {}})["frames"]
    assert store.content_hash(other) != store.content_hash(first)
    assert keyframes.cache_key(spec, {"frames": other}, params) != key


# ------------------------------------------------------------------ package data (point 3)
def _code_versions(root: Path) -> dict[str, str]:
    return {name: stage.code_version(root) for name, stage in STAGES.items()}


def test_a_focal_colour_edit_changes_the_code_of_exactly_the_stages_that_read_the_table(tmp_path):
    root = copy_project(tmp_path / "project").resolve()
    colour = (root / "knoxel" / "perception" / "colour.py").resolve()
    readers = {name for name in ORDER if colour in _runs(STAGES[name].module or STAGES[name].run.__module__, root)}
    assert {"knoxels", "problem"} <= readers < set(ORDER)
    before = _code_versions(root)
    table = root / "knoxel" / "perception" / "focal_colours.csv"
    table.write_text(table.read_text().replace("yellow,60,", "yellow,200,"))
    after = _code_versions(root)
    assert {n for n in ORDER if after[n] != before[n]} == readers


def test_every_data_file_of_the_package_is_declared_by_the_module_that_reads_it():
    """A file shipped in the package (a table, a template, a model) that no module declares
    in ``PACKAGE_DATA`` would be outside every code version."""
    import importlib

    package = Path(importlib.import_module("knoxel").__file__).parent
    declared: set[Path] = set()
    for source in package.rglob("*.py"):
        if "PACKAGE_DATA =" not in source.read_text():
            continue
        module = ".".join(source.relative_to(package.parent).with_suffix("").parts)
        declared |= {(source.parent / f).resolve() for f in importlib.import_module(module).PACKAGE_DATA}
    # the catalog and the scenarios are shipped for the commands (knoxel.store.resources, in
    # knoxel/_shipped/ once installed), not read by a stage's code: a stage's key holds the scenario
    # facts it reads, the catalog only says where versions are and which schema checks them
    not_code = {package / "_shipped"}
    shipped = set()
    for folder, dirs, files in os.walk(package):
        here = Path(folder)
        dirs[:] = [d for d in dirs if d != "__pycache__" and here / d not in not_code]
        shipped |= {(here / f).resolve() for f in files
                    if not f.endswith((".py", ".pyc")) and here / f not in not_code}
    assert shipped, "the check sees the package's data files"
    assert shipped <= declared, f"undeclared package data: {sorted(str(p) for p in shipped - declared)}"


# ------------------------------------------------------------------ a real pipeline (slow)
def _run(root: Path, data: Path) -> dict[str, str]:
    proc = knoxel_in(root, "run", "scenarios/experiment1.yaml", "--data", str(data), "--until", "concepts")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    record = json.loads(max((data / "runs").glob("*.json"), key=lambda p: p.stat().st_mtime_ns).read_text())
    return {s["stage"]: s["state"] for s in record["stages"]}


def _edited(path: Path, old: str, new: str):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    return text


def _versions(data: Path, artifact: str) -> list[Path]:
    return sorted(p for p in (data / f"{artifact}.parquet").iterdir() if (p / "manifest.json").is_file())


@pytest.fixture(scope="module")
def edited_runs(tmp_path_factory, prefect_server):
    """experiment1 up to the concepts on a copy of the project: cold, after a figure-only
    edit, and after yellow's focal hue moved from 60 to 200 degrees (each edit undone after)."""
    base = tmp_path_factory.mktemp("content")
    root = copy_project(base / "project")
    data = base / "data"
    cold = _run(root, data)
    figure = root / "knoxel" / "figures" / "speeds.py"
    old = _edited(figure, 'color=c, lw=1.8, label=obj', 'color=c, lw=2.6, label=obj')
    try:
        figure_only = _run(root, data)
    finally:
        figure.write_text(old)
    table = root / "knoxel" / "perception" / "focal_colours.csv"
    old = _edited(table, "yellow,60,", "yellow,200,")
    try:
        colour = _run(root, data)
    finally:
        table.write_text(old)
    return data, cold, figure_only, colour


@pytest.mark.slow
def test_a_figure_only_change_reruns_only_the_stage_that_draws_it(edited_runs):
    data, cold, figure_only, _ = edited_runs
    learning = ["simulate", "camera", "keyframes", "knoxels", "projections", "clusters", "concepts"]
    assert [cold[s] for s in learning] == ["Completed"] * 7
    assert [figure_only[s] for s in learning] == ["Cached", "Cached", "Completed", "Cached", "Cached", "Cached", "Cached"]
    for table in ("omus", "keyframes"):  # the rerun wrote the same tables again, byte for byte
        first, second = _versions(data, table)[:2]
        assert (first / f"{table}.parquet").read_bytes() == (second / f"{table}.parquet").read_bytes()
    plots = sorted(p for p in (data / "speed_plot.png").iterdir() if (p / "manifest.json").is_file())
    assert len(plots) == 2 and (plots[0] / "speed_plot.png").read_bytes() != (plots[1] / "speed_plot.png").read_bytes()


@pytest.mark.slow
def test_moving_yellow_reruns_the_colour_stages_and_changes_the_grounding(edited_runs):
    data, cold, _, colour = edited_runs
    assert [colour[s] for s in ("simulate", "camera", "keyframes")] == ["Cached"] * 3
    assert colour["knoxels"] == colour["concepts"] == "Completed"
    first, last = (pd.read_parquet(v / "concepts.parquet") for v in _versions(data, "concepts")[::len(_versions(data, "concepts")) - 1])
    words = lambda df: " ".join(df["source"]) + " ".join(df["target"])  # noqa: E731
    assert "yellow" in words(first) and "yellow" not in words(last)
