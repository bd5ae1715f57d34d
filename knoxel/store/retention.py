"""Retention: which versions of a data dir to keep, and removing the rest safely.

What is kept, with ``keep = N``:

- per artifact of the catalog, its newest N complete versions;
- the newest N run records (``runs/*.json``) and every version they refer to;
- transitively, every version a kept version was made from (its manifest's ``inputs``), and
  the other outputs of the stage run that made it (same version, the manifest's ``outputs``),
  so a kept stage run stays whole and can still be served from the cache.

Everything else among the complete versions and run records is removed, and so is debris:
staging folders whose lease says their writer is gone (``knoxel.store.staging_is_dead``: a
writer on another host only once its lease expired), temporary run records, and reserved
version folders without a manifest (a killed run's) older than ``DEBRIS_AGE`` seconds.
Nothing is removed while a pipeline runs in the data dir (``apply_gc``).

Removal is safe for concurrent readers: a version folder is first renamed out of its artifact
folder into ``.staging/<pid>-gc<hex>/`` (one atomic rename: it vanishes from ``Store.versions``
with its manifest and data together), and only then deleted. A reader that already opened
the file keeps reading it; a gc killed half way leaves only staging debris, which the next
``Store`` removes.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from knoxel.errors import ArtifactError
from knoxel.store import MANIFEST, RUNS, STAGING, ArtifactRef, Store, claim_staging, staging_is_dead

DEBRIS_AGE = 60.0  # s: a reserved version folder without a manifest this old belongs to a killed run


@dataclass(frozen=True)
class Removal:
    kind: str  # version | run | debris
    path: Path
    bytes: int
    what: str  # frames@2026-...; a run record's name; why a folder is debris


@dataclass
class GcPlan:
    keep: int
    removals: list[Removal] = field(default_factory=list)
    kept_versions: set[tuple[str, str]] = field(default_factory=set)
    kept_runs: list[str] = field(default_factory=list)

    @property
    def bytes(self) -> int:
        return sum(r.bytes for r in self.removals)

    def count(self, kind: str) -> int:
        return sum(1 for r in self.removals if r.kind == kind)


def _size(path: Path) -> int:
    if path.is_file() or path.is_symlink():
        try:
            return path.lstat().st_size
        except OSError:
            return 0
    total = 0
    for dirpath, _dirs, files in os.walk(path):
        for f in files:
            try:
                total += os.lstat(os.path.join(dirpath, f)).st_size
            except OSError:
                pass
    return total


def _age(path: Path, now: float) -> float:
    """Seconds since anything in ``path`` (the folder or a file directly in it) last changed."""
    try:
        latest = path.lstat().st_mtime
        if path.is_dir():
            for p in path.iterdir():
                latest = max(latest, p.lstat().st_mtime)
    except OSError:
        return 0.0
    return now - latest


def _run_files(store: Store) -> list[Path]:
    d = store.root / RUNS
    return sorted(d.glob("*.json")) if d.is_dir() else []


def plan_gc(store: Store, keep: int, now: float | None = None) -> GcPlan:
    """What ``gc`` with ``keep`` would remove (nothing is touched)."""
    if keep < 1:
        raise ValueError("keep must be at least 1")
    now = time.time() if now is None else now
    plan = GcPlan(keep=keep)
    names = [e.name for e in store.catalog]
    versions = {n: store.versions(n) for n in names}

    wanted: list[tuple[str, str]] = [(n, v) for n in names for v in versions[n][-keep:]]
    runs = _run_files(store)
    for f in runs[-keep:]:
        plan.kept_runs.append(f.name)
        try:
            record = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        for n, v in (record.get("artifacts") or {}).items():
            if n in versions and v in versions[n]:
                wanted.append((n, v))
    kept = plan.kept_versions
    while wanted:
        n, v = wanted.pop()
        if (n, v) in kept or n not in versions or v not in versions[n]:
            continue
        kept.add((n, v))
        try:
            m = store.manifest(ArtifactRef(name=n, version=v))
        except ArtifactError:  # an unreadable manifest keeps only itself
            continue
        wanted.extend((i, iv) for i, iv in (m.get("inputs") or {}).items() if isinstance(iv, str))
        wanted.extend((o, v) for o in (m.get("outputs") or []))

    for n in names:
        for v in versions[n]:
            if (n, v) not in kept:
                d = store.version_dir(ArtifactRef(name=n, version=v))
                plan.removals.append(Removal("version", d, _size(d), f"{n}@{v}"))
    for f in runs[:-keep]:
        plan.removals.append(Removal("run", f, _size(f), f"run record {f.name}"))

    plan.removals.extend(_debris(store, names, now))
    return plan


def _debris(store: Store, names: list[str], now: float) -> list[Removal]:
    """Debris: reserved version folders without a manifest, dead staging, temporary run records."""
    out: list[Removal] = []
    for n in names:
        adir = store.artifact_dir(n)
        if not adir.is_dir():
            continue
        for d in sorted(adir.iterdir()):
            if d.is_dir() and not (d / MANIFEST).is_file() and _age(d, now) > DEBRIS_AGE:
                out.append(Removal("debris", d, _size(d), f"{n}: reserved version {d.name} without a manifest"))
    staging = store.root / STAGING
    if staging.is_dir():
        for d in sorted(staging.iterdir()):
            why = staging_is_dead(d, now) if d.is_dir() else None
            if why:
                out.append(Removal("debris", d, _size(d), f"staging {d.name}: {why}"))
    rdir = store.root / RUNS
    if rdir.is_dir():
        for f in sorted(rdir.glob(".*.tmp")):
            if _age(f, now) > DEBRIS_AGE:
                out.append(Removal("debris", f, _size(f), f"unfinished run record {f.name}"))
    return out


def apply_gc(store: Store, plan: GcPlan) -> list[Removal]:
    """Remove what ``plan`` lists and still would list: each rename out of place first, then
    delete; returns what went.

    Holds the data dir exclusively (``Store.exclusive``): while a pipeline runs, gc removes
    nothing and raises ``StoreBusyError``; while gc removes, a starting pipeline waits. The
    plan is made again under the lock, and only what both plans list is removed, so a run
    that finished after ``plan`` was made keeps what it used.
    """
    with store.exclusive():
        again = {r.path for r in plan_gc(store, plan.keep).removals}
        return _remove(store, [r for r in plan.removals if r.path in again])


def _remove(store: Store, removals: list[Removal]) -> list[Removal]:
    trash = claim_staging(store.root, tag="gc")
    done: list[Removal] = []
    try:
        for k, r in enumerate(removals):
            if not r.path.exists() and not r.path.is_symlink():
                continue  # gone meanwhile (another gc, a store cleaning its staging)
            if r.path.parent == trash.parent and r.kind == "debris":
                shutil.rmtree(r.path, ignore_errors=True)  # already staging: no reader looks here
                done.append(r)
                continue
            dest = trash / f"{k:05d}-{r.path.name}"
            try:
                os.rename(r.path, dest)
            except FileNotFoundError:
                continue
            done.append(r)
    finally:
        shutil.rmtree(trash, ignore_errors=True)
    return done


def human(n: int) -> str:
    size = float(n)
    for unit in ("B", "kB", "MB", "GB"):
        if size < 1000 or unit == "GB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.1f} {unit}"
        size /= 1000
    return f"{n} B"  # pragma: no cover
