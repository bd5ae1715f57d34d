"""The versioned store: atomic versions with manifests, checksums, schema checks, pinning."""

import json
import os
import subprocess
import sys
import textwrap
import time

import pandas as pd
import pytest

from knoxel.errors import ArtifactError, InputError
from knoxel.store import ArtifactRef, Catalog, Store


def frames(n=4, sigma_tag=0.0):
    return pd.DataFrame({
        "demo": [0] * n, "frame": list(range(n)), "time": [i / 30 for i in range(n)],
        "object_id": ["a"] * n, "x": [sigma_tag] * n, "y": [0.0] * n, "z": [0.8] * n,
    })


def test_catalog_declares_every_artifact_of_the_chain():
    names = set(Catalog().entries)
    for required in ["frames", "objects", "keyframes", "knoxels", "projections", "clusters", "concepts",
                     "domain", "problem", "plan", "execution_log", "outcome"]:
        assert required in names
    from knoxel.schemas import SCHEMAS
    for e in Catalog():
        assert e.stage and e.description
        assert e.schema is None or e.schema in SCHEMAS


def test_commit_writes_kedro_layout_with_manifest(tmp_path):
    store = Store(tmp_path)
    refs = store.commit("camera", {"frames": frames()}, {"params": {"sigma": 0.1}, "cache_key": "k1", "inputs": {}})
    ref = refs["frames"]
    f = tmp_path / "frames.parquet" / ref.version / "frames.parquet"
    assert f.is_file()
    m = json.loads((f.parent / "manifest.json").read_text())
    assert m["rows"] == 4 and m["params"] == {"sigma": 0.1} and len(m["checksum"]) == 64 and m["stage"] == "camera"
    # plain pandas reads it
    assert len(pd.read_parquet(f)) == 4
    assert store.load(ref).equals(store.load(store.resolve("frames")))
    assert not (tmp_path / ".staging").exists() or not any((tmp_path / ".staging").iterdir())


def test_versions_accumulate_and_old_ones_stay_readable(tmp_path):
    store = Store(tmp_path)
    a = store.commit("camera", {"frames": frames(sigma_tag=1.0)}, {"cache_key": "a"})["frames"]
    b = store.commit("camera", {"frames": frames(sigma_tag=2.0)}, {"cache_key": "b"})["frames"]
    assert store.versions("frames") == sorted([a.version, b.version])
    assert store.load(a)["x"].iloc[0] == 1.0 and store.load(b)["x"].iloc[0] == 2.0
    assert store.find_run("camera", "a") == {"frames": a}
    assert store.find_run("camera", "zzz") is None


def test_schema_violation_writes_nothing(tmp_path):
    store = Store(tmp_path)
    bad = frames().drop(columns=["z"])
    with pytest.raises(ArtifactError, match="schema frames"):
        store.commit("camera", {"frames": bad}, {})
    assert store.versions("frames") == []


def test_flipped_byte_is_detected(tmp_path):
    store = Store(tmp_path)
    ref = store.commit("camera", {"frames": frames()}, {})["frames"]
    f = store.file(ref)
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0xFF
    f.write_bytes(bytes(data))
    with pytest.raises(ArtifactError, match="checksum mismatch"):
        store.load(ref)


def test_pinned_and_missing_versions(tmp_path):
    store = Store(tmp_path)
    with pytest.raises(InputError, match="no version of 'frames'"):
        store.resolve("frames")
    store.commit("camera", {"frames": frames()}, {})
    with pytest.raises(InputError, match="no version '2020"):
        store.resolve("frames", "2020-01-01T00.00.00.000Z")
    with pytest.raises(InputError, match="unknown artifact"):
        store.resolve("framez")


def test_a_killed_writer_leaves_no_visible_version(tmp_path):
    """A real SIGKILL in the middle of a commit: nothing half-written is ever listed."""
    script = textwrap.dedent(f"""
        import os, signal, pandas as pd
        from knoxel.store import Store
        import knoxel.store as st
        real = st._sha256
        def dying(path):  # the data file is staged; die before the manifest exists
            os.kill(os.getpid(), signal.SIGKILL)
        st._sha256 = dying
        df = pd.DataFrame({{"demo": [0], "frame": [0], "time": [0.0], "object_id": ["a"], "x": [0.0], "y": [0.0], "z": [0.0]}})
        Store({str(tmp_path)!r}).commit("camera", {{"frames": df}}, {{}})
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode == -9
    assert any((tmp_path / ".staging").iterdir())  # debris was really left behind
    store = Store(tmp_path)  # a new store cleans the dead writer's staging area
    assert store.versions("frames") == []
    assert not any((tmp_path / ".staging").iterdir())
    ref = store.commit("camera", {"frames": frames()}, {})["frames"]
    assert store.versions("frames") == [ref.version]


def test_concurrent_writers_get_distinct_versions(tmp_path):
    script = textwrap.dedent(f"""
        import sys, pandas as pd
        from knoxel.store import Store
        s = Store({str(tmp_path)!r})
        for i in range(15):
            df = pd.DataFrame({{"demo": [0], "frame": [i], "time": [0.0], "object_id": [sys.argv[1]], "x": [float(i)], "y": [0.0], "z": [0.0]}})
            s.commit("camera", {{"frames": df}}, {{"cache_key": sys.argv[1] + str(i)}})
    """)
    procs = [subprocess.Popen([sys.executable, "-c", script, w]) for w in ("p", "q")]
    assert all(p.wait() == 0 for p in procs)
    store = Store(tmp_path)
    vs = store.versions("frames")
    assert len(vs) == 30
    seen = {(store.load(ArtifactRef(name="frames", version=v))["object_id"].iloc[0]) for v in vs}
    assert seen == {"p", "q"}


def test_the_last_run_is_the_newest_readable_record(tmp_path):
    store = Store(tmp_path)
    assert store.last_run() is None
    for k in range(3):
        store.record_run({"k": k})
        time.sleep(0.002)  # records are named by the millisecond: one each, so "newest" is defined
    (tmp_path / "runs" / "9999-unreadable.json").write_text("{not json")  # sorts last, is skipped
    assert store.last_run() == store.runs()[-1] == {"k": 2}


def test_a_writer_killed_while_claiming_its_staging_folder_leaves_debris_a_new_store_removes(tmp_path):
    """SIGKILLed for real between making its staging folder and writing the lease in it: what is
    left says whose it was, so the next store removes it at once (not after UNLEASED_AGE)."""
    script = textwrap.dedent(f"""
        import os, signal
        import knoxel.store as st
        st._write_lease = lambda folder: os.kill(os.getpid(), signal.SIGKILL)
        st.claim_staging(st.Path({str(tmp_path)!r}))
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode == -9
    left = [d.name for d in (tmp_path / ".staging").iterdir()]
    assert len(left) == 1 and left[0].startswith(".claim-")  # never under the writer's own name unleased
    Store(tmp_path)
    assert not any((tmp_path / ".staging").iterdir())
