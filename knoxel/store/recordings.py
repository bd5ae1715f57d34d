"""Bring your own recordings: object tracks from a real tracker plus the known object properties.

A recording is two files (the format is documented in ``docs/import.md``):

- **frames** (``.csv`` or ``.parquet``): the ``schemas.Frames`` table a tracker delivers, one
  row per camera frame and object: ``demo, frame, time, object_id, x, y, z`` (world frame,
  metres, seconds; ``z`` is the object's centre);
- **objects** (``.yaml``): the desks (``id``, ``xy``, ``size``), the height of the desk tops
  and, per demonstration (list position = the frames' ``demo``), every object's known
  properties and its colour as the camera sees it (``Recording`` below).

``import_recording`` checks both completely before anything is written and commits them as
new versions of ``frames`` and ``objects``, written by the pseudo-stage ``import``. The desks
and desk height go into the manifest's ``params``, where the learning stages find them
(``recording_desks``): an imported recording needs no scenario file. Every fault is one
``RecordingError`` naming the file, where (a YAML key path, or a line/row and a column) and
what is wrong; the CLI prints it as one line and exits with code 2.

No Prefect here; ``knoxel.cli.commands.data`` runs the learning stages on the imported versions.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from knoxel.errors import KnoxelError
from knoxel.scenario import Desk, ObjectKnowledge, _first_error, _KeyFault, read_yaml_file
from knoxel.store import ArtifactRef, Store

IMPORT_STAGE = "import"
IMPORTED = ("frames", "objects")
FRAME_COLUMNS = ["demo", "frame", "time", "object_id", "x", "y", "z"]
OBJECT_COLUMNS = ["demo", "object_id", "desk", "shape", "instance_of", "size_x", "size_y", "size_z", "capacity",
                  "r", "g", "b"]
DEFAULT_DESK_HEIGHT = 0.75


class RecordingError(KnoxelError):
    """A recording that cannot be imported: file, where (key path or line/column) and fault."""

    exit_code = 2

    def __init__(self, file: str | Path, where: str, message: str):
        super().__init__(f"{file}: {where}: {message}")
        self.file, self.where, self.message = str(file), where, message


# ---------------------------------------------------------------------------------- objects.yaml
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class RecordedObject(ObjectKnowledge):
    """One object of one demonstration: what the robot knows of it and the colour it perceives
    (the same fields and rules as a scenario's object, with the desk instead of a position)."""

    desk: str | None = None  # default: the demonstration's desk

    @model_validator(mode="after")
    def _capacity_only_for_pallets(self) -> "RecordedObject":
        if self.shape != "pallet" and self.capacity is not None:
            raise ValueError(f"only pallets have a capacity, not a {self.shape}")
        return self


class RecordedDemonstration(_Strict):
    desk: str | None = None  # the desk of objects that name none
    objects: Annotated[list[RecordedObject], Field(min_length=1)]


class Recording(_Strict):
    """The objects file of a recording (``docs/import.md``)."""

    name: str | None = Field(None, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str | None = None
    desk_height: float = Field(DEFAULT_DESK_HEIGHT, ge=-10, le=10,
                               description="world z of the desk tops (m): the origin of the virtual targets")
    desks: Annotated[list[Desk], Field(min_length=1)]
    demonstrations: Annotated[list[RecordedDemonstration], Field(min_length=1)]

    @model_validator(mode="after")
    def _references(self) -> "Recording":
        seen: set[str] = set()
        for k, d in enumerate(self.desks):
            if d.id in seen:
                raise _KeyFault(f"desks[{k}].id", f"duplicate desk id {d.id!r}")
            seen.add(d.id)
        for i, demo in enumerate(self.demonstrations):
            where = f"demonstrations[{i}]"
            if demo.desk is not None and demo.desk not in seen:
                raise _KeyFault(f"{where}.desk", f"unknown desk {demo.desk!r}; desks are {', '.join(sorted(seen))}")
            ids: set[str] = set()
            for j, o in enumerate(demo.objects):
                if o.id in ids:
                    raise _KeyFault(f"{where}.objects[{j}].id", f"duplicate object id {o.id!r}")
                ids.add(o.id)
                desk = o.desk or demo.desk
                if desk is None:
                    raise _KeyFault(f"{where}.objects[{j}].desk",
                                    "required key is missing (give it here or as the demonstration's desk)")
                if desk not in seen:
                    raise _KeyFault(f"{where}.objects[{j}].desk",
                                    f"unknown desk {desk!r}; desks are {', '.join(sorted(seen))}")
        return self

    def objects_table(self) -> pd.DataFrame:
        """The ``schemas.Objects`` table: one row per demonstration and object."""
        rows = []
        for i, demo in enumerate(self.demonstrations):
            for o in demo.objects:
                ex, ey, ez = o.extent
                rows.append(dict(demo=i, object_id=o.id, desk=o.desk or demo.desk, shape=o.shape,
                                 instance_of=o.instance_of, size_x=ex, size_y=ey, size_z=ez,
                                 capacity=o.capacity if o.shape == "pallet" else None,
                                 r=float(o.rgb[0]), g=float(o.rgb[1]), b=float(o.rgb[2])))
        return pd.DataFrame(rows, columns=OBJECT_COLUMNS).astype({"capacity": "Int64"})

    def desks_params(self) -> list[dict[str, Any]]:
        """The desks as plain data, in the form the simulate stage's manifest holds them."""
        return [d.model_dump(mode="json") for d in self.desks]


def parse_recording(data: Any, source: str = "<objects>") -> Recording:
    if not isinstance(data, dict):
        raise RecordingError(source, "(top level)", "the objects file is a YAML mapping with desks and demonstrations")
    try:
        return Recording.model_validate(data)
    except ValidationError as err:
        path, msg = _first_error(err)
        more = len(err.errors()) - 1
        raise RecordingError(source, path, msg + (f" (and {more} more)" if more > 0 else "")) from None


def load_recording(path: str | Path) -> Recording:
    """The objects file, checked completely; RecordingError (file, key path, fault) if broken."""
    path = Path(path)
    data = read_yaml_file(path, lambda where, msg: RecordingError(path, where, msg))
    return parse_recording(data, str(path))


# ---------------------------------------------------------------------------------- frames
def _row_label(path: Path, i: int) -> str:
    """How a user finds data row ``i`` (0-based) in the file: CSV line number, else row index."""
    return f"line {i + 2}" if path.suffix.lower() == ".csv" else f"row {i}"


def read_frames(path: str | Path) -> pd.DataFrame:
    """The raw table of a frames file (.csv or .parquet), unchecked."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise RecordingError(path, "(file)", "frames must be a .csv or .parquet file")
    if not path.is_file():
        raise RecordingError(path, "(file)", "No such file")
    try:
        if suffix == ".csv":
            return pd.read_csv(path, dtype={"object_id": str}, skipinitialspace=True)
        return pd.read_parquet(path)
    except Exception as e:  # noqa: BLE001 - any parser's fault is the file's
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise RecordingError(path, "(file)", f"cannot read: {first}") from None


def check_frames(raw: pd.DataFrame, recording: Recording, path: str | Path, objects_path: str | Path) -> pd.DataFrame:
    """The frames as a valid ``schemas.Frames`` table, or RecordingError naming row and column.

    Checked by the pandera schemas of ``schemas.recordings``: exactly the frames columns; no
    empty/NaN value; numbers where numbers belong (demo and frame whole numbers >= 0, time >= 0 s,
    finite positions); no object twice in one frame; per object, frame and time increase from row
    to row. Checked here against the objects file: every demonstration of the frames declared in
    it and every declared one present; every object declared for its demonstration. Rows are
    returned ordered by (demo, frame), stably.
    """
    path = Path(path)
    df = raw.reset_index(drop=True)
    _check_raw(df, path)
    out = pd.DataFrame({"object_id": df["object_id"].astype(str).str.strip()})
    for c in ("demo", "frame", "time", "x", "y", "z"):
        values = pd.to_numeric(df[c], errors="coerce").astype(float)
        out[c] = values.astype("int64") if c in ("demo", "frame") else values
    out = out[FRAME_COLUMNS]
    _check_declared(out, recording, path, objects_path)
    _check_tracks(out, path)
    out = out.sort_values(["demo", "frame"], kind="stable").reset_index(drop=True)
    try:
        from knoxel.schemas import Frames

        return Frames.validate(out)
    except Exception as e:  # noqa: BLE001 - pandera's message, first line
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise RecordingError(path, "(table)", f"does not match schema frames: {first}") from None


def _failures(schema, df: pd.DataFrame) -> pd.DataFrame:
    """pandera's failure cases of ``df`` (column, check, failure_case, index), none when valid."""
    import pandera.errors

    try:
        schema.validate(df, lazy=True)
    except pandera.errors.SchemaErrors as e:
        return e.failure_cases
    return pd.DataFrame(columns=["column", "check", "failure_case", "index"])


def _check_raw(df: pd.DataFrame, path: Path) -> None:
    """The raw table against ``schemas.recordings.RecordedFrames``: the first fault, by column then row."""
    from knoxel.schemas.recordings import NEEDS, RecordedFrames

    fails = _failures(RecordedFrames, df)
    wanted = ", ".join(FRAME_COLUMNS)
    absent = set(fails.loc[fails["check"] == "column_in_dataframe", "failure_case"])
    for c in FRAME_COLUMNS:
        if c in absent:
            raise RecordingError(path, f"column {c}", f"missing (the frames columns are {wanted})")
    unknown = set(fails.loc[fails["check"] == "column_in_schema", "failure_case"].astype(str))
    for c in (str(c) for c in df.columns):
        if c in unknown:
            raise RecordingError(path, f"column {c}", f"unknown column (the frames columns are {wanted})")
    if df.empty:
        raise RecordingError(path, "(file)", "no rows")
    fails = fails[fails["index"].notna()]
    if fails.empty:
        return
    empty = fails["check"].isin(["not_nullable", "not empty"])
    order = fails.assign(later=~empty, col=fails["column"].map(FRAME_COLUMNS.index), row=fails["index"].astype(int))
    first = order.sort_values(["later", "col", "row"]).iloc[0]  # empty cells first, then values
    c, i = str(first["column"]), int(first["row"])
    if not first["later"]:
        raise RecordingError(path, f"{_row_label(path, i)}, column {c}", "empty or NaN value")
    raise RecordingError(path, f"{_row_label(path, i)}, column {c}", f"{df[c].iloc[i]!r} is not {NEEDS[first['check']]}")


def _check_declared(out: pd.DataFrame, recording: Recording, path: Path, objects_path: str | Path) -> None:
    """Every demonstration and object of the frames is declared in the objects file, and every declared demo has frames."""
    declared = {i: {o.id for o in d.objects} for i, d in enumerate(recording.demonstrations)}
    n = len(recording.demonstrations)
    demos = out["demo"].to_numpy()
    undeclared_demo = demos >= n
    if undeclared_demo.any():
        i = int(np.argmax(undeclared_demo))
        raise RecordingError(path, f"{_row_label(path, i)}, column demo",
                             f"demonstration {demos[i]} is not declared in {objects_path} (it declares {n}: 0..{n - 1})")
    for d in range(n):
        if not (demos == d).any():
            raise RecordingError(objects_path, f"demonstrations[{d}]", f"declared, but {path} has no frames of demo {d}")
    known = np.array([oid in declared[d] for d, oid in zip(demos, out["object_id"])])
    if not known.all():
        i = int(np.argmax(~known))
        raise RecordingError(path, f"{_row_label(path, i)}, column object_id",
                             f"object {out['object_id'].iloc[i]!r} of demo {demos[i]} is not declared in "
                             f"{objects_path} (demonstrations[{demos[i]}].objects)")


def _check_tracks(out: pd.DataFrame, path: Path) -> None:
    """The typed table against ``schemas.recordings.Tracks``: no object twice in a frame; frame, then time, increase."""
    from knoxel.schemas.recordings import Tracks

    fails = _failures(Tracks, out)
    fails = fails[fails["index"].notna()]
    for check in ("multiple_fields_uniqueness", "frame increases", "time increases"):
        rows = fails.loc[fails["check"] == check, "index"]
        if rows.empty:
            continue
        i = int(rows.astype(int).min())
        oid, demo = out["object_id"].iloc[i], out["demo"].iloc[i]
        if check == "multiple_fields_uniqueness":
            raise RecordingError(path, f"{_row_label(path, i)}",
                                 f"object {oid!r} appears twice in frame {out['frame'].iloc[i]} of demo {demo}")
        c = check.split()[0]
        prev = out.groupby(["demo", "object_id"], sort=False)[c].shift().iloc[i]
        unit = " s" if c == "time" else ""
        raise RecordingError(path, f"{_row_label(path, i)}, column {c}",
                             f"{c} of object {oid!r} (demo {demo}) does not increase: "
                             f"{out[c].iloc[i]:g}{unit} after {prev:g}{unit}")


# ---------------------------------------------------------------------------------- import
@dataclass
class ImportResult:
    refs: dict[str, ArtifactRef]
    written: bool  # False: the same recording was already imported; its versions are reused
    frames: int
    demonstrations: int
    objects: int
    seconds: float


def code_version() -> str:
    return hashlib.sha256(inspect.getsource(inspect.getmodule(code_version)).encode()).hexdigest()[:16]


def _content_key(frames: pd.DataFrame, objects: pd.DataFrame, params: dict[str, Any]) -> str:
    h = hashlib.sha256()
    h.update(pd.util.hash_pandas_object(frames, index=False).to_numpy().tobytes())
    h.update(objects.to_json(orient="records").encode())
    h.update(json.dumps(params, sort_keys=True).encode())
    h.update(code_version().encode())
    return h.hexdigest()[:32]


def import_recording(store: Store, frames_path: str | Path, objects_path: str | Path) -> ImportResult:
    """Check a recording completely, then commit it as new versions of frames and objects.

    Nothing is written when a check fails. Importing the same content again writes no new
    version (the earlier one is found by its cache key). Either way a run record is written,
    so the imported versions are the data dir's current ones (``Store.current``).
    """
    started = time.time()
    frames_path, objects_path = Path(frames_path), Path(objects_path)
    recording = load_recording(objects_path)
    frames = check_frames(read_frames(frames_path), recording, frames_path, objects_path)
    objects = recording.objects_table()
    params = {"name": recording.name, "desks": recording.desks_params(), "desk_height": recording.desk_height}
    key = _content_key(frames, objects, params)
    refs = store.find_run(IMPORT_STAGE, key)
    written = refs is None
    if refs is None:
        manifest = {
            "inputs": {}, "params": params, "code_version": code_version(), "cache_key": key, "scenario": None,
            "sources": {"frames": str(frames_path.resolve()), "objects": str(objects_path.resolve())},
            "seconds": round(time.time() - started, 3),
        }
        refs = store.commit(IMPORT_STAGE, {"frames": frames, "objects": objects}, manifest)
    seconds = time.time() - started
    store.record_run({
        "scenario": None, "overrides": {},
        "import": {"frames": str(frames_path.resolve()), "objects": str(objects_path.resolve())},
        "artifacts": {k: v.version for k, v in refs.items()},
        "stages": [{"stage": IMPORT_STAGE, "state": "Completed" if written else "Cached",
                    "outputs": {k: v.model_dump() for k, v in refs.items()}, "seconds": round(seconds, 3),
                    "message": "" if written else "the same recording is already in the data dir"}],
    })
    return ImportResult(refs=refs, written=written, frames=len(frames), demonstrations=len(recording.demonstrations),
                        objects=len(objects), seconds=seconds)


def recording_desks(store: Store, objects: ArtifactRef) -> tuple[list[dict[str, Any]], float | None]:
    """(desks, desk height or None) of the run that wrote ``objects``: an import or a simulation."""
    params = store.manifest(objects).get("params") or {}
    desks = params.get("desks")
    if not desks:
        from knoxel.errors import InputError

        raise InputError(f"{objects}: its manifest names no desks (written by stage "
                         f"{store.manifest(objects).get('stage')!r}); import the recording with `knoxel import`")
    height = params.get("desk_height", (params.get("sim") or {}).get("desk_height"))
    return [{"id": d["id"], "xy": list(d["xy"]), "size": list(d.get("size") or [1.0, 0.7])} for d in desks], height
