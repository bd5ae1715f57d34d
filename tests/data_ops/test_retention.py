"""Retention rules on a small synthetic store: what gc keeps, what it removes, and debris."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time

import pytest

from knoxel.store.retention import DEBRIS_AGE, apply_gc, plan_gc
from knoxel.store import ArtifactRef, Catalog, Store
from tests.data_ops.helpers import tree

CATALOG = """
a: {type: json.JSONDataset, filepath: a.json, metadata: {knoxel: {description: first}}}
b: {type: json.JSONDataset, filepath: b.json, metadata: {knoxel: {description: from a}}}
b2: {type: json.JSONDataset, filepath: b2.json, metadata: {knoxel: {description: sibling of b}}}
c: {type: json.JSONDataset, filepath: c.json, metadata: {knoxel: {description: from b}}}
"""


@pytest.fixture
def store(tmp_path):
    (tmp_path / "catalog.yaml").write_text(CATALOG)
    # its writers as stages would declare them (Stage.outputs)
    writers = {"a": "sa", "b": "sb", "b2": "sb", "c": "sc"}
    return Store(tmp_path / "data", catalog=Catalog(tmp_path / "catalog.yaml", writers=writers))


def commit(store, stage, inputs=None, tag=0):
    outs = {n: {"tag": tag} for n in store.catalog.written_by(stage)}
    refs = store.commit(stage, outs, {"inputs": {k: v.version for k, v in (inputs or {}).items()},
                                      "cache_key": f"{stage}-{tag}"})
    return refs


def chain(store, tag, a=None):
    a = a or commit(store, "sa", tag=tag)["a"]
    b = commit(store, "sb", {"a": a}, tag=tag)
    c = commit(store, "sc", {"b": b["b"]}, tag=tag)["c"]
    return a, b["b"], c


def versions(store):
    return {n: store.versions(n) for n in ("a", "b", "b2", "c")}


def test_keep_newest_plus_what_they_were_made_from(store):
    a1, b1, c1 = chain(store, 1)
    a2, b2, c2 = chain(store, 2)
    # newest b was made from the old a; a newer c from an older b
    b3 = commit(store, "sb", {"a": a1}, tag=3)["b"]
    c3 = commit(store, "sc", {"b": b2}, tag=3)["c"]
    plan = plan_gc(store, keep=1)
    kept = plan.kept_versions
    assert ("c", c3.version) in kept and ("b", b2.version) in kept and ("a", a2.version) in kept
    assert ("b", b3.version) in kept and ("a", a1.version) in kept  # b3 is newest, it needs a1
    assert ("b2", b2.version) in kept and ("b2", b3.version) in kept  # siblings of kept stage runs
    removed = {r.what for r in plan.removals if r.kind == "version"}
    assert removed == {f"b@{b1.version}", f"b2@{b1.version}", f"c@{c1.version}", f"c@{c2.version}"}
    done = apply_gc(store, plan)
    assert {r.what for r in done} == removed
    vs = versions(store)
    assert vs["c"] == [c3.version] and vs["b"] == sorted([b2.version, b3.version])
    assert store.load(ArtifactRef(name="c", version=c3.version)) == {"tag": 3}
    assert not any((store.root / ".staging").iterdir())


def test_kept_run_records_keep_their_versions(store):
    a1, b1, c1 = chain(store, 1)
    store.record_run({"artifacts": {"a": a1.version, "b": b1.version, "c": c1.version}})
    chain(store, 2)
    chain(store, 3)
    plan = plan_gc(store, keep=1)
    assert ("c", c1.version) in plan.kept_versions  # the newest run used it
    store.record_run({"artifacts": {}})
    plan = plan_gc(store, keep=1)
    assert ("c", c1.version) not in plan.kept_versions
    assert [r.kind for r in plan.removals].count("run") == 1
    apply_gc(store, plan)
    assert len(list((store.root / "runs").glob("*.json"))) == 1
    plan2 = plan_gc(store, keep=2)
    assert plan2.removals == [] or all(r.kind != "run" for r in plan2.removals)


def test_dry_plan_touches_nothing_and_keep_n_keeps_n(store):
    for t in range(4):
        chain(store, t)
    before = tree(store.root)
    plan = plan_gc(store, keep=2)
    assert tree(store.root) == before
    apply_gc(store, plan)
    assert all(len(v) == 2 for v in versions(store).values())
    with pytest.raises(ValueError):
        plan_gc(store, keep=0)


def test_debris_old_reserved_folders_and_dead_staging_go_young_ones_stay(store):
    chain(store, 1)
    old = store.artifact_dir("c") / "2020-01-01T00.00.00.000Z"
    old.mkdir()
    (old / "c.json").write_text("{}")
    young = store.artifact_dir("c") / "2099-01-01T00.00.00.000Z"
    young.mkdir()
    past = time.time() - DEBRIS_AGE - 30
    os.utime(old / "c.json", (past, past))
    os.utime(old, (past, past))
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    staging = store.root / ".staging" / f"{int(dead.stdout)}-deadbeef"
    staging.mkdir(parents=True)
    (staging / "x").write_text("partial")
    live = store.root / ".staging" / f"{os.getpid()}-inflight"
    live.mkdir()
    # each writer's lease (knoxel.store): this host, its process, not expired
    for folder, pid in ((staging, int(dead.stdout)), (live, os.getpid())):
        (folder / "lease.json").write_text(json.dumps({"host": socket.gethostname(), "pid": pid,
                                                       "expires": time.time() + 600}))
    plan = plan_gc(store, keep=1)
    debris = {r.path for r in plan.removals if r.kind == "debris"}
    assert debris == {old, staging}
    assert old.name not in store.versions("c")  # never a version: no manifest
    apply_gc(store, plan)
    assert not old.exists() and not staging.exists() and young.is_dir() and live.is_dir()
