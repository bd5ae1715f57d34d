"""An imported recording through the learning stages (real CLI, Prefect server), then gc."""

from __future__ import annotations

import json

import pytest

from knoxel.evaluation.judge import one_to_one
from knoxel.store import ArtifactRef, Store
from tests.support import knoxel_cli, stage_states
from tests.data_ops.helpers import EXPECTED, FRAMES, OBJECTS, tree

pytestmark = pytest.mark.slow

LEARNING = ["keyframes", "knoxels", "projections", "clusters", "concepts"]


@pytest.fixture(scope="module")
def learned(tmp_path_factory, prefect_server):
    data = tmp_path_factory.mktemp("recording") / "data"
    imported = knoxel_cli("import", FRAMES, OBJECTS, "--data", data)
    first = knoxel_cli("learn", "--data", data)
    again = knoxel_cli("learn", "--data", data)
    return data, imported, first, again


def test_imported_recording_learns_experiment1s_concepts(learned):
    data, imported, first, _ = learned
    assert imported.returncode == 0, imported.stderr
    assert first.returncode == 0, first.stderr + first.stdout
    assert {stage_states(first.stdout)[s] for s in LEARNING} == {"Completed"}
    concepts = json.loads(knoxel_cli("show", "concepts", "--data", data, "--json").stdout)
    assert one_to_one(concepts, EXPECTED), concepts
    store = Store(data)
    knoxels = store.manifest(store.current("knoxels"))
    assert knoxels["inputs"]["objects"] == store.current("objects").version
    assert knoxels["params"]["desk_origins"] == {"desk1": [0.0, 0.0, 0.75], "desk2": [2.5, 0.0, 0.75]}


def test_learning_again_is_cached(learned):
    _, _, _, again = learned
    assert again.returncode == 0, again.stderr
    assert {stage_states(again.stdout)[s] for s in LEARNING} == {"Cached"}


def test_learn_refuses_bad_input_with_one_line(learned, tmp_path):
    data = learned[0]
    for args in (["--until", "plan"], ["--version", "frames=nope"], ["--set", "learn.nope=1"]):
        r = knoxel_cli("learn", "--data", data, *args)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, (args, r.stderr)
    r = knoxel_cli("learn", "--data", tmp_path / "empty")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


def _all_versions(store: Store) -> list[ArtifactRef]:
    return [ArtifactRef(name=e.name, version=v) for e in store.catalog for v in store.versions(e.name)]


def test_gc_keeps_what_kept_versions_depend_on(learned):
    data = learned[0]
    runs = [
        knoxel_cli("learn", "--data", data, "--set", "keyframes.n_average=10"),
        # the newest keyframes, but not the ones the newest knoxels/concepts were made from
        knoxel_cli("learn", "--data", data, "--set", "keyframes.n_average=12", "--until", "keyframes"),
    ]
    for r in runs:
        assert r.returncode == 0, r.stderr + r.stdout
    store = Store(data)
    assert len(store.versions("keyframes")) == 3 and len(store.versions("concepts")) == 2
    concepts = store.latest("concepts")
    knoxels_v = store.manifest(concepts)["inputs"]["knoxels"]
    keyframes_v = store.manifest(ArtifactRef(name="knoxels", version=knoxels_v))["inputs"]["keyframes"]
    assert keyframes_v != store.latest("keyframes").version

    before = tree(data)
    dry = knoxel_cli("gc", "--data", data, "--keep", "1", "--dry-run")
    assert dry.returncode == 0, dry.stderr
    assert "would remove" in dry.stdout and "would free" in dry.stdout
    assert tree(data) == before

    r = knoxel_cli("gc", "--data", data, "--keep", "1")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1].startswith("removed ") and "freed" in r.stdout
    removed = {line.split()[1] for line in r.stdout.splitlines()[:-1]}
    assert removed == {line.split()[2] for line in dry.stdout.splitlines()[:-1]}
    store = Store(data)
    assert len(list((data / "runs").glob("*.json"))) == 1
    # kept: the newest of each, and the keyframes the newest knoxels were made from
    assert store.versions("keyframes") == sorted([keyframes_v, store.latest("keyframes").version])
    assert store.versions("concepts") == [concepts.version] and store.versions("knoxels") == [knoxels_v]
    assert not (data / ".staging").exists() or not any((data / ".staging").iterdir())
    for ref in _all_versions(store):
        for name, v in store.manifest(ref)["inputs"].items():
            assert v in store.versions(name), (ref, name, v)
        store.load(ref)  # what `knoxel show` does: checksum and schema checked
    for ref in (ArtifactRef(name="keyframes", version=keyframes_v), store.latest("frames")):
        shown = knoxel_cli("show", ref.name, "--data", data, "--version", ref.version, "--json")
        assert shown.returncode == 0, (ref, shown.stderr)
    concepts_now = json.loads(knoxel_cli("show", "concepts", "--data", data, "--json").stdout)
    assert concepts_now and all("relation" in c for c in concepts_now)
    # nothing left to drop: a second gc removes nothing
    again = knoxel_cli("gc", "--data", data, "--keep", "1")
    assert again.returncode == 0 and again.stdout.startswith("removed 0 versions"), again.stdout


def test_gc_refuses_bad_input(tmp_path):
    for args in (["--keep", "0", "--data", tmp_path], ["--keep", "1", "--data", tmp_path / "nope"]):
        r = knoxel_cli("gc", *args)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
