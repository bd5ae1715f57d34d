"""What the fault tests share: an independent check of a data dir's versions and runs.

``check_data_dir`` does not trust the store's own listing: it walks every artifact folder,
recomputes checksums itself, and then asks the real store (and, when asked, the real CLI)
what is visible, so a half-written version that the store listed would be caught.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from knoxel.store import MANIFEST, STAGING, ArtifactRef, Catalog, Store
from tests.support import BIN, ROOT, knoxel_cli

CATALOG = Catalog()


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass
class DirReport:
    visible: dict[str, list[str]] = field(default_factory=dict)  # artifact -> listed versions
    hidden: dict[str, list[str]] = field(default_factory=dict)   # version dirs without a manifest
    problems: list[str] = field(default_factory=list)


def check_data_dir(data: Path, via_cli: bool = False, load: bool = True) -> DirReport:
    """Every listed version is complete, intact and readable; nothing incomplete is listed."""
    store = Store(data)
    rep = DirReport()
    for entry in CATALOG:
        adir = data / entry.kedro["filepath"]
        if not adir.is_dir():
            continue
        listed = store.versions(entry.name)
        rep.visible[entry.name] = listed
        for vdir in sorted(p for p in adir.iterdir() if p.is_dir()):
            v = vdir.name
            has_manifest = (vdir / MANIFEST).is_file()
            if not has_manifest:
                rep.hidden.setdefault(entry.name, []).append(v)
                if v in listed:
                    rep.problems.append(f"{entry.name}@{v}: listed without a manifest")
                continue
            try:
                m = json.loads((vdir / MANIFEST).read_text())
            except ValueError as e:
                rep.problems.append(f"{entry.name}@{v}: manifest is not JSON: {e}")
                continue
            # All outputs of one stage run share the version: a version whose sibling outputs
            # are not all published is half of a stage's commit, and must not be listed.
            missing = [s for s in m.get("outputs", [])
                       if not (data / CATALOG[s].kedro["filepath"] / v / MANIFEST).is_file()]
            if missing:
                rep.hidden.setdefault(entry.name, []).append(v)
                if v in listed:
                    rep.problems.append(f"{entry.name}@{v}: listed, but its sibling output(s) "
                                        f"{', '.join(f'{s}@{v}' for s in missing)} are not")
                continue
            if v not in listed:
                rep.problems.append(f"{entry.name}@{v}: complete, but not listed")
            f = vdir / entry.filename
            if not f.is_file():
                rep.problems.append(f"{entry.name}@{v}: listed but its file is missing")
                continue
            if m.get("checksum") != sha256(f):
                rep.problems.append(f"{entry.name}@{v}: checksum does not verify")
            if m.get("artifact") != entry.name or m.get("version") != v:
                rep.problems.append(f"{entry.name}@{v}: manifest names {m.get('artifact')}@{m.get('version')}")
            if load:
                try:
                    store.load(ArtifactRef(name=entry.name, version=v))
                except Exception as e:  # noqa: BLE001 - any failure to read is a finding
                    rep.problems.append(f"{entry.name}@{v}: unreadable: {type(e).__name__}: {e}")
        if via_cli:
            r = knoxel_cli("versions", entry.name, "--data", data)
            cli_listed = [line.split()[0] for line in r.stdout.splitlines() if line.strip()]
            if listed and (r.returncode != 0 or cli_listed != listed):
                rep.problems.append(f"knoxel versions {entry.name}: rc={r.returncode}, lists {cli_listed}, "
                                    f"store lists {listed}: {r.stderr.strip()}")
            if not listed and r.returncode != 2:
                rep.problems.append(f"knoxel versions {entry.name} with no version: rc={r.returncode}")
    return rep


def run_records(data: Path) -> list[dict]:
    d = data / "runs"
    return [json.loads(f.read_text()) for f in sorted(d.glob("*.json"))] if d.is_dir() else []


def _same_bytes(data: Path, name: str, v1: str, v2: str) -> bool:
    entry = CATALOG[name]
    files = [data / entry.kedro["filepath"] / v / entry.filename for v in (v1, v2)]
    return all(f.is_file() for f in files) and files[0].read_bytes() == files[1].read_bytes()


def lineage_problems(data: Path, record: dict) -> list[str]:
    """A run record's versions exist, and each one was made from the record's own inputs (or
    from a version of them with the same bytes)."""
    problems = []
    versions = record.get("artifacts", {})
    for name, v in versions.items():
        mpath = data / CATALOG[name].kedro["filepath"] / v / MANIFEST
        if not mpath.is_file():
            problems.append(f"run record names {name}@{v}, which is not in the data dir")
            continue
        m = json.loads(mpath.read_text())
        for inp, iv in (m.get("inputs") or {}).items():
            # keys are by content: a stage found in the store may have been made from another
            # version of its input with the same bytes (two racing runs both wrote it)
            if inp in versions and versions[inp] != iv and not _same_bytes(data, inp, versions[inp], iv):
                problems.append(f"run record pairs {name}@{v} with {inp}@{versions[inp]}, "
                                f"but {name}@{v} was made from {inp}@{iv}")
    return problems


def staging_dirs(data: Path) -> list[Path]:
    s = data / STAGING
    return sorted(s.iterdir()) if s.is_dir() else []


def start_cli(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / "knoxel"), *map(str, args)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def one_line(stderr: str) -> bool:
    return len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr


def kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)


def wait_all(procs: list[subprocess.Popen], timeout: float) -> list[tuple[int, str, str]]:
    deadline = time.time() + timeout
    results = []
    for p in procs:
        try:
            out, err = p.communicate(timeout=max(1.0, deadline - time.time()))
        except subprocess.TimeoutExpired:
            kill(p)
            raise
        results.append((p.returncode, out, err))
    return results
