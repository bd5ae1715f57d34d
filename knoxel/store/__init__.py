"""Versioned artifacts on disk: the catalog, atomic writes, manifests, checksums, pinned reads.

Formats and the on-disk layout are Kedro's: ``catalog.yaml`` is a Kedro catalog and every
artifact is a versioned kedro-datasets dataset, so a version of ``frames`` lives at
``<data>/frames.parquet/<version>/frames.parquet`` and can be read with plain pandas or with
``kedro.io.DataCatalog``. What Kedro does not give, this module adds:

- **Atomic versions.** A stage's outputs are written into ``<data>/.staging/`` first, each
  with its ``manifest.json``, and only then renamed into place (a rename within one file
  system is atomic). A reader never sees a half-written version; a killed run leaves only
  staging debris, which the next store removes.
- **Manifests.** Input versions, parameters, code version, cache key, row count, checksum
  and time of every version, so a version says how it was made.
- **Checks on read.** The checksum is verified and the table is validated against its
  pandera schema every time it is loaded.

Versions are Kedro timestamps (``2026-12-13T02.20.58.744Z``), so they sort by time.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import io
import json
import os
import re
import shutil
import socket
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Iterator

import yaml
from pydantic import BaseModel, ConfigDict

from knoxel.errors import ArtifactError, InputError, KnoxelError, StageError, StoreBusyError
from knoxel.say import warnings_logger
from knoxel.store.resources import CATALOG

if TYPE_CHECKING:  # imported where used: a warm run reads manifests only, never a table
    import pandas as pd
    from kedro.io import DataCatalog

CATALOG_PATH = CATALOG  # package data (knoxel.store.resources)
MANIFEST = "manifest.json"
STAGING = ".staging"
RUNS = "runs"
LEASE = "lease.json"      # in every staging folder: who writes there, and until when
CLAIM = ".claim-"         # a staging folder being claimed, before its lease is in it (claim_staging)
LEASE_SECONDS = 600.0     # a staging folder's lease; renewed on every file its writer stages
LOCK = ".lock"            # pipelines hold it shared while they run, gc exclusively
UNLEASED_AGE = 60.0       # s: a staging folder without a lease this old was never claimed (killed at birth)


class ArtifactRef(BaseModel):
    """A small, typed handle on one version of one artifact; what Prefect tasks pass around."""

    model_config = ConfigDict(frozen=True)
    name: str
    version: str

    def __str__(self) -> str:
        return f"{self.name}@{self.version}"


@dataclass(frozen=True)
class Entry:
    """One catalog entry: Kedro's dataset config plus knoxel's metadata."""

    name: str
    kedro: dict[str, Any]
    stages: tuple[str, ...]  # who writes it: the pipeline stage declaring it, then `import`, `sweep`
    schema: str | None
    description: str
    evaluation_only: bool

    @property
    def stage(self) -> str:
        return self.stages[0]

    @property
    def filename(self) -> str:
        return Path(self.kedro["filepath"]).name

    @property
    def is_table(self) -> bool:
        return self.schema is not None

    @property
    def is_image(self) -> bool:
        return self.kedro["type"].startswith("pillow.")


def pipeline_writers() -> dict[str, str]:
    """Which pipeline stage writes each artifact, from the stages' own declarations."""
    from knoxel.tasks import WRITER

    return dict(WRITER)


class Catalog:
    """The artifacts declared in ``catalog.yaml`` (one place says what flows between stages).

    Which stage writes an artifact is declared by the stage (``Stage.outputs``); the catalog
    names only writers that are no pipeline stage (``written_by: [import]``). ``writers``
    replaces the pipeline's for a catalog of other artifacts (tests)."""

    def __init__(self, path: Path = CATALOG_PATH, writers: dict[str, str] | None = None):
        raw = yaml.safe_load(Path(path).read_text())
        pipeline = pipeline_writers() if writers is None else writers
        self.entries: dict[str, Entry] = {}
        for name, cfg in raw.items():
            meta = (cfg.get("metadata") or {}).get("knoxel") or {}
            if "stage" in meta:
                raise ValueError(f"{path}: {name}: metadata.knoxel.stage is no longer read; "
                                 f"declare {name} in the outputs of the stage that writes it")
            stages = ((pipeline[name],) if name in pipeline else ()) + tuple(meta.get("written_by", ()))
            if not stages:
                raise ValueError(f"{path}: {name}: no stage declares it among its outputs "
                                 f"(nor does metadata.knoxel.written_by name a writer)")
            self.entries[name] = Entry(
                name=name,
                kedro={k: v for k, v in cfg.items() if k != "metadata"},
                stages=stages,
                schema=meta.get("schema"),
                description=meta.get("description", ""),
                evaluation_only=bool(meta.get("evaluation_only", False)),
            )
        undeclared = sorted(set(pipeline) - set(self.entries))
        if undeclared:
            raise ValueError(f"{path}: stages write artifacts the catalog does not declare: {', '.join(undeclared)}")

    def __getitem__(self, name: str) -> Entry:
        try:
            return self.entries[name]
        except KeyError:
            raise InputError(f"unknown artifact {name!r}; the catalog has: {', '.join(self.entries)}") from None

    def __iter__(self):
        return iter(self.entries.values())

    def written_by(self, stage: str) -> list[str]:
        return [e.name for e in self if stage in e.stages]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_lease(folder: Path) -> None:
    """Claim (or renew) ``folder`` for this process: host, process id and an expiry time."""
    lease = {"host": socket.gethostname(), "pid": os.getpid(), "expires": time.time() + LEASE_SECONDS}
    tmp = folder / f".{LEASE}.{uuid.uuid4().hex[:6]}"
    tmp.write_text(json.dumps(lease))
    os.replace(tmp, folder / LEASE)


def claim_staging(root: Path, tag: str = "") -> Path:
    """A new staging folder under ``root``, leased to this process (see ``staging_is_dead``).

    It appears under its writer's name only with its lease in it: it is made as a hidden claim
    whose name says who makes it (``.claim-<pid>-<name>@<host>``), leased, then renamed. An
    unleased folder (its writer killed between the folder and its lease) counted as debris only
    after ``UNLEASED_AGE``, so a rerun soon after kept it; an unleased claim is judged by its name."""
    staging = root / STAGING
    staging.mkdir(parents=True, exist_ok=True)
    name = f"{os.getpid()}-{tag}{uuid.uuid4().hex[:8]}"
    claim = staging / f"{CLAIM}{name}@{socket.gethostname()}"
    claim.mkdir()
    _write_lease(claim)
    folder = staging / name
    os.rename(claim, folder)
    return folder


def staging_is_dead(folder: Path, now: float | None = None) -> str | None:
    """Why ``folder`` (under ``.staging/``) is debris, or None while its writer may be alive.

    A lease names its writer's host and process and expires: on this host a writer whose
    process is gone is dead at once; a writer on another host (a shared data dir, a Dask
    worker) is dead only when its lease has expired, since its process id means nothing here.
    """
    now = time.time() if now is None else now
    try:
        lease = json.loads((folder / LEASE).read_text())
        host, pid, expires = str(lease["host"]), int(lease["pid"]), float(lease["expires"])
    except FileNotFoundError:
        claim = re.fullmatch(rf"{re.escape(CLAIM)}(\d+)-.*@(.+)", folder.name)
        if claim and claim.group(2) == socket.gethostname() and not _pid_alive(int(claim.group(1))):
            return f"its claim's writer (process {claim.group(1)} on this host) is gone"
        try:
            age = now - folder.lstat().st_mtime
        except OSError:
            return None
        return f"no lease after {age:.0f} s" if age > UNLEASED_AGE else None
    except (OSError, ValueError, KeyError, TypeError):
        return "an unreadable lease"
    if expires < now:
        return f"its lease ({host}, process {pid}) expired"
    if host == socket.gethostname() and not _pid_alive(pid):
        return f"its writer (process {pid} on this host) is gone"
    return None


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Store:
    """Artifacts under one data dir, as the catalog declares them."""

    def __init__(self, data_dir: str | Path, catalog: Catalog | None = None):
        self.root = Path(data_dir).resolve()
        self.catalog = catalog or Catalog()
        self._clean_staging()

    # -- where things are ---------------------------------------------------------------
    def artifact_dir(self, name: str) -> Path:
        return self.root / self.catalog[name].kedro["filepath"]

    def version_dir(self, ref: ArtifactRef) -> Path:
        return self.artifact_dir(ref.name) / ref.version

    def file(self, ref: ArtifactRef) -> Path:
        return self.version_dir(ref) / self.catalog[ref.name].filename

    # -- versions -----------------------------------------------------------------------
    def versions(self, name: str) -> list[str]:
        """Complete versions of an artifact, oldest first.

        A version is complete when its manifest is there *and* so are the manifests of the
        other outputs of the same stage run: a run killed between publishing two outputs
        shows none of them.
        """
        d = self.artifact_dir(name)
        if not d.is_dir():
            return []
        out = []
        for v in sorted(p.name for p in d.iterdir() if (p / MANIFEST).is_file()):
            try:
                siblings = json.loads((d / v / MANIFEST).read_text()).get("outputs", [name])
            except (ValueError, AttributeError):
                _warn_damaged(self.catalog[name].stage, [ArtifactRef(name=name, version=v)], "its manifest is unreadable")
                continue
            if all((self.artifact_dir(o) / v / MANIFEST).is_file() for o in siblings if o in self.catalog.entries):
                out.append(v)
        return out

    def intact(self, ref: ArtifactRef) -> bool:
        """The version's file still has the checksum its manifest recorded."""
        try:
            return self.file(ref).is_file() and _sha256(self.file(ref)) == self.manifest(ref).get("checksum")
        except ArtifactError:
            return False

    def latest(self, name: str) -> ArtifactRef | None:
        vs = self.versions(name)
        return ArtifactRef(name=name, version=vs[-1]) if vs else None

    def resolve(self, name: str, version: str | None = None) -> ArtifactRef:
        """The pinned version if given (it must exist), else the latest; InputError if none."""
        self.catalog[name]
        if version is None:
            ref = self.latest(name)
            if ref is None:
                raise InputError(f"no version of {name!r} in {self.root}; run the stage that writes it "
                                 f"({self.catalog[name].stage}) first")
            return ref
        if version not in self.versions(name):
            raise InputError(f"{name!r} has no version {version!r} in {self.root}")
        return ArtifactRef(name=name, version=version)

    def content_hash(self, ref: ArtifactRef) -> str:
        """What the version holds, as a hash kept in its manifest (read, never recomputed: a
        warm run loads no table). It is the SHA-256 of the file as written: every writer here
        is deterministic (pyarrow's Parquet holds the schema and library versions, no time;
        Pillow's PNG and the text and JSON writers hold the data only), so the same data
        written twice has the same hash. A manifest without one counts as new content."""
        checksum = self.manifest(ref).get("checksum")
        return f"sha256:{checksum}" if checksum else f"unhashed:{ref}"

    def manifest(self, ref: ArtifactRef) -> dict[str, Any]:
        try:
            return json.loads((self.version_dir(ref) / MANIFEST).read_text())
        except (OSError, ValueError) as e:
            raise ArtifactError(f"{ref}: manifest unreadable: {e}") from None

    # -- reading ------------------------------------------------------------------------
    def verified_file(self, ref: ArtifactRef, verify: bool = True) -> Path:
        """The artifact's file, there and (with ``verify``) matching its manifest's checksum."""
        path = self.file(ref)
        if not path.is_file():
            raise InputError(f"{ref}: file {path} is missing")
        if verify:
            expected = self.manifest(ref).get("checksum")
            actual = _sha256(path)
            if expected != actual:
                raise ArtifactError(f"{ref}: checksum mismatch in {path} (the file is damaged; "
                                    f"rerun stage {self.catalog[ref.name].stage} to write a new version)")
        return path

    def peek(self, ref: ArtifactRef) -> Any:
        """The artifact's data for a viewer (`knoxel show`): checksum verified, read with pandas
        (Parquet), json or as text, without Kedro's dataset classes or the schema's validation on
        read, whose imports (SQLAlchemy, Dask through pandera) cost seconds. ``load`` for all else."""
        entry = self.catalog[ref.name]
        kind = entry.kedro["type"]
        if kind not in ("pandas.ParquetDataset", "json.JSONDataset", "text.TextDataset"):
            return self.load(ref)
        path = self.verified_file(ref)
        if kind == "pandas.ParquetDataset":
            import pandas as pd

            return pd.read_parquet(path, **entry.kedro.get("load_args", {}))
        if kind == "json.JSONDataset":
            return json.loads(path.read_text(encoding="utf-8"))
        return path.read_text(encoding="utf-8")

    def load(self, ref: ArtifactRef, verify: bool = True) -> Any:
        """The artifact's data; checksum verified and tables validated against their schema."""
        entry = self.catalog[ref.name]
        self.verified_file(ref, verify)
        data = self._kedro(entry, self.root, load_version=ref.version).load(ref.name)
        if entry.is_table:
            data = self._validate(entry, data, f"{ref} (on read)")
        return data

    # -- writing ------------------------------------------------------------------------
    def commit(self, stage: str, outputs: dict[str, Any], manifest: dict[str, Any],
               expected: Iterable[str] | None = None) -> dict[str, ArtifactRef]:
        """Write one stage run's outputs as new versions, atomically each; returns their refs.

        Tables are validated before anything is written. All outputs of one run share one
        version string; ``manifest`` (inputs, params, cache key...) is stored with each.
        ``expected``: the outputs the stage declares (default: what the catalog says it writes).
        """
        expected = set(self.catalog.written_by(stage) if expected is None else expected)
        if set(outputs) != expected:
            raise ValueError(f"stage {stage} must write {sorted(expected)}, got {sorted(outputs)}")
        prepared = {}
        for name, data in outputs.items():
            entry = self.catalog[name]
            if entry.is_table:
                data = self._validate(entry, data, f"{name} (written by {stage})")
            elif entry.is_image and isinstance(data, (bytes, bytearray)):
                from PIL import Image

                data = Image.open(io.BytesIO(bytes(data)))
                data.load()
            prepared[name] = data

        with _writing(stage, ", ".join(prepared)):
            staging = claim_staging(self.root)
        try:
            files = {}
            for name, data in prepared.items():
                entry = self.catalog[name]
                with _writing(stage, name):
                    _write_lease(staging)  # a long write keeps its lease
                    self._kedro(entry, staging, save_version="staged").save(name, data)
                files[name] = staging / entry.kedro["filepath"] / "staged" / entry.filename
            return self._publish(stage, prepared, manifest, files)
        finally:
            shutil.rmtree(staging, ignore_errors=True)

    def _publish(self, stage: str, prepared: dict[str, Any], manifest: dict[str, Any],
                 files: dict[str, Path]) -> dict[str, ArtifactRef]:
        """Manifests written and fsynced beside the staged files, then both renamed into place."""
        with _writing(stage, ", ".join(prepared)):
            version = self._reserve(list(prepared))
        refs = {}
        for name, data in prepared.items():
            with _writing(stage, name):
                refs[name] = self._publish_one(stage, name, data, version, manifest, files[name], sorted(prepared))
        return refs

    def _publish_one(self, stage: str, name: str, data: Any, version: str, manifest: dict[str, Any],
                     staged: Path, outputs: list[str]) -> ArtifactRef:
        """One output: its manifest beside the staged file, both fsynced, then both renamed into place."""
        entry = self.catalog[name]
        meta = dict(manifest)
        meta.update(
            artifact=name, version=version, stage=stage, format=entry.kedro["type"],
            rows=int(len(data)) if entry.is_table else None,
            checksum=_sha256(staged),
            created=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            outputs=outputs,
        )
        mpath = staged.parent / MANIFEST
        mpath.write_text(json.dumps(meta, indent=2, sort_keys=True, default=str))
        for f in (staged, mpath):
            with open(f, "rb+") as fh:
                os.fsync(fh.fileno())
        ref = ArtifactRef(name=name, version=version)
        dst = self.version_dir(ref)
        os.rename(staged, dst / entry.filename)
        # The manifest goes last: a version is visible only once its manifest is there.
        os.rename(mpath, dst / MANIFEST)
        _fsync_dir(dst)
        return ref

    def _reserve(self, names: list[str]) -> str:
        """A version string free for every one of ``names``: its (empty) folders are made here.

        mkdir is atomic, so two runs writing at once can never take the same version.
        """
        for _ in range(100):
            version = _timestamp()
            made = []
            try:
                for name in names:
                    d = self.artifact_dir(name) / version
                    d.parent.mkdir(parents=True, exist_ok=True)
                    d.mkdir()
                    made.append(d)
                return version
            except FileExistsError:
                for d in made:
                    d.rmdir()
                time.sleep(0.002)
        raise ArtifactError(f"could not reserve a new version for {names}")

    # -- caching support ----------------------------------------------------------------
    def find_run(self, stage: str, cache_key: str, outputs: Iterable[str] | None = None) -> dict[str, ArtifactRef] | None:
        """The outputs of an earlier complete run of ``stage`` with this cache key, if any
        (``outputs``: what the stage declares; default: what the catalog says it writes)."""
        names = list(outputs) if outputs else self.catalog.written_by(stage)
        for version in reversed(self.versions(names[0])):
            ref = ArtifactRef(name=names[0], version=version)
            try:
                if self.manifest(ref).get("cache_key") != cache_key:
                    continue
            except ArtifactError:
                continue
            refs = {n: ArtifactRef(name=n, version=version) for n in names}
            # A damaged output is no cache hit: rerunning the stage is how it is repaired.
            if not all(version in self.versions(n) for n in refs):
                continue  # another run is still publishing it (or was killed doing so): not damaged
            damaged = [r for r in refs.values() if not self.intact(r)]
            if not damaged:
                return refs
            _warn_damaged(stage, damaged)
        return None

    # -- runs -------------------------------------------------------------------------
    # A run record says which version of every artifact one run used or wrote, so "the
    # latest" means "as of the most recent run" even when that run was served from cache.
    def record_run(self, record: dict[str, Any]) -> Path:
        runs = self.root / RUNS
        name = f"{_timestamp()}-{uuid.uuid4().hex[:6]}.json"
        tmp = runs / f".{name}.tmp"
        try:
            runs.mkdir(parents=True, exist_ok=True)
            tmp.write_text(json.dumps(record, indent=2, sort_keys=True, default=str))
            os.replace(tmp, runs / name)
        except OSError as e:
            tmp.unlink(missing_ok=True)
            raise KnoxelError(f"{_reason(e)} writing the run record in {runs}") from e
        return runs / name

    def runs(self) -> list[dict[str, Any]]:
        d = self.root / RUNS
        if not d.is_dir():
            return []
        out = []
        for f in sorted(d.glob("*.json")):
            try:
                out.append(json.loads(f.read_text()))
            except ValueError:
                continue
        return out

    def last_run(self) -> dict[str, Any] | None:
        """The newest readable run record (``runs()[-1]``) without reading the older ones."""
        d = self.root / RUNS
        for f in sorted(d.glob("*.json"), reverse=True) if d.is_dir() else ():
            try:
                return json.loads(f.read_text())
            except ValueError:
                continue
        return None

    def current(self, name: str, version: str | None = None) -> ArtifactRef:
        """A pinned version, else the one the most recent run used, else the latest."""
        if version is None:
            for run in reversed(self.runs()):
                v = run.get("artifacts", {}).get(name)
                if v and v in self.versions(name):
                    return ArtifactRef(name=name, version=v)
        return self.resolve(name, version)

    # -- internals ----------------------------------------------------------------------
    def _kedro(self, entry: Entry, root: Path, load_version: str | None = None, save_version: str | None = None) -> DataCatalog:
        from kedro.io import DataCatalog

        cfg = dict(entry.kedro, filepath=str(root / entry.kedro["filepath"]), versioned=True)
        return DataCatalog.from_config(
            {entry.name: cfg},
            load_versions={entry.name: load_version} if load_version else None,
            save_version=save_version,
        )

    @staticmethod
    def _validate(entry: Entry, df: Any, what: str) -> pd.DataFrame:
        import pandas as pd
        import pandera.errors
        from knoxel.schemas import SCHEMAS

        if not isinstance(df, pd.DataFrame):
            raise ArtifactError(f"{what}: expected a table, got {type(df).__name__}")
        try:
            return SCHEMAS[entry.schema].validate(df.reset_index(drop=True))
        except (pandera.errors.SchemaError, pandera.errors.SchemaErrors) as e:
            first = str(e).strip().splitlines()[0]
            raise ArtifactError(f"{what}: does not match schema {entry.schema}: {first}") from None

    def _clean_staging(self) -> None:
        staging = self.root / STAGING
        if not staging.is_dir():
            return
        now = time.time()
        for d in staging.iterdir():
            if d.is_dir() and staging_is_dead(d, now):
                shutil.rmtree(d, ignore_errors=True)

    # -- who may remove what ------------------------------------------------------------
    # A running pipeline needs the versions it was served (cached ones may be old); gc needs
    # the data dir to stand still while it decides what is old. flock(2) on DATA/.lock:
    # shared for pipelines (any number at once), exclusive for gc.
    @contextmanager
    def in_use(self) -> Iterator[None]:
        """Held by a running pipeline: gc waits for none and refuses while any holds it."""
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / LOCK, "a") as fh:
            fcntl.flock(fh, fcntl.LOCK_SH)  # waits only while a gc is removing
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    @contextmanager
    def exclusive(self) -> Iterator[None]:
        """Held by gc; ``StoreBusyError`` at once when a pipeline is running in this data dir."""
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / LOCK, "a") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise StoreBusyError(f"{self.root}: a pipeline is running in this data dir; "
                                     f"nothing was removed (try again when it has finished)") from None
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)


def _cause(e: BaseException) -> OSError | None:
    """The operating system's error under ``e`` (Kedro wraps it in a DatasetError), if any."""
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, OSError) and e.errno is not None:
            return e
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return None


@contextmanager
def _writing(stage: str, what: str) -> Iterator[None]:
    """A write that the file system refuses is one line naming the stage, the artifact and
    the cause ("stage camera: no space left on device writing frames"), not Kedro's repr."""
    try:
        yield
    except KnoxelError:
        raise
    except Exception as e:  # noqa: BLE001 - only an operating-system cause is rewritten
        os_error = _cause(e)
        if os_error is None:
            raise
        raise StageError(stage, f"{_reason(os_error)} writing {what}") from e


def _reason(e: OSError) -> str:
    """``no space left on device``: the operating system's words for ``e``, without the path."""
    reason = os.strerror(e.errno) if e.errno in errno.errorcode else str(e)
    return f"{reason[:1].lower()}{reason[1:]}"


_warned: set[str] = set()
log = warnings_logger("knoxel.store")


def _warn_damaged(stage: str, refs: list[ArtifactRef],
                  why: str = "a file is missing or its checksum does not verify") -> None:
    """Once per version and process: a stored version is damaged, so it is never used again."""
    new = [str(r) for r in refs if str(r) not in _warned]
    if not new:
        return
    _warned.update(new)
    log.warning("knoxel: warning: %s damaged (%s): ignored; stage %s writes a new version when it runs",
                ", ".join(new), why, stage)


def _timestamp() -> str:
    """A new version string, Kedro's format (``generate_timestamp``)."""
    from kedro.io.core import generate_timestamp

    return generate_timestamp()


def refs_by_name(refs: Iterable[ArtifactRef]) -> dict[str, str]:
    return {r.name: r.version for r in refs}
