"""`knoxel import`, `knoxel learn` and `knoxel gc`: bring your own recordings, learn from them,
and keep a data dir from growing without bound.

- ``knoxel import FRAMES.csv|FRAMES.parquet OBJECTS.yaml --data DIR``: check a recording
  (``knoxel.store.recordings``) and commit it as new versions of ``frames`` and ``objects``.
- ``knoxel learn --data DIR``: the learning stages (keyframes -> concepts) on the current
  ``frames`` and ``objects`` (those of the latest import or run, or pinned ones); the desks
  come from the manifest of the ``objects`` version, so no scenario file is needed.
- ``knoxel gc --data DIR --keep N [--dry-run]``: drop old versions (``knoxel.store.retention``).

Errors follow ``knoxel.cli``: one line on stderr, exit code 2 for bad input.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from knoxel.cli.commands import flag

from knoxel.errors import InputError


_DATA = typer.Option(Path("data"), "--data", help="the data dir artifacts are versioned in")
_DEBUG = flag("--debug", "show tracebacks")


def _cli():
    import knoxel.cli

    return knoxel.cli


# ------------------------------------------------------------------------------------ import
def import_(frames: Path = typer.Argument(..., help="object tracks: a .csv or .parquet file in the frames schema"),
            objects: Path = typer.Argument(..., help="the known object properties: a YAML file (docs/import.md)"),
            data: Path = _DATA, debug: bool = _DEBUG) -> None:
    """Import a recording (tracks + object properties) as new versions of frames and objects."""
    cli = _cli()
    with cli.reported(debug):
        from knoxel.store.recordings import import_recording
        from knoxel.store import Store

        r = import_recording(Store(data), frames, objects)
        state = "imported" if r.written else "already imported (nothing written)"
        refs = ", ".join(str(ref) for ref in r.refs.values())
        print(f"{state}: {refs}  ({r.frames} frame rows, {r.demonstrations} demonstrations, "
              f"{r.objects} objects; {r.seconds:.1f} s)")
        print(f"next: knoxel learn --data {data}")


# ------------------------------------------------------------------------------------ learn
def learn(data: Path = _DATA,
          version: Optional[list[str]] = typer.Option(None, "--version", help="pin frames or objects: ARTIFACT=VERSION"),
          set_: Optional[list[str]] = typer.Option(None, "--set", help="override a parameter: SECTION.NAME=VALUE"),
          until: Optional[str] = typer.Option(None, "--until", help="stop after this stage"),
          debug: bool = _DEBUG) -> None:
    """Run the learning stages (keyframes -> concepts) on the current frames and objects."""
    cli = _cli()
    with cli.reported(debug):
        from knoxel.flows.learn import FROM_FRAMES

        if until is not None and until not in FROM_FRAMES:
            raise InputError(f"--until {until}: not a learning stage; they are: {', '.join(FROM_FRAMES)}")
        pins: dict[str, str] = {}
        for item in version or []:
            art, sep, v = item.partition("=")
            if not sep or art not in ("frames", "objects"):
                raise InputError(f"--version {item}: expected frames=VERSION or objects=VERSION")
            pins[art] = v
        if not Path(data).is_dir():
            raise InputError(f"--data {data}: no such data dir; import a recording first (`knoxel import`)")
        from knoxel.config import load_config
        from knoxel.store.recordings import recording_desks
        from knoxel.store import Store

        store = Store(data)
        refs = {n: store.current(n, pins.get(n)) for n in ("frames", "objects")}
        desks, height = recording_desks(store, refs["objects"])
        overrides = cli.parse_overrides(set_)
        if height is not None:
            overrides.setdefault("sim.desk_height", height)
        load_config(overrides)
        cli.connect()
        from knoxel.flows.learn import RecordingSpec, learn_recording

        spec = RecordingSpec(scenario_path=f"(recording {refs['frames']}, {refs['objects']})",
                                       data_dir=str(data), overrides=overrides, desks=desks)
        trace = learn_recording(spec, refs, until)
        cli.print_stage_table(trace, f"knoxel learn  (data: {data}; {refs['frames']}, {refs['objects']})")


# ------------------------------------------------------------------------------------ gc
def gc(data: Path = _DATA,
       keep: int = typer.Option(..., "--keep", help="per artifact, keep the newest N versions (and the newest N runs)"),
       dry_run: bool = flag("--dry-run", "print what would be removed; remove nothing"),
       debug: bool = _DEBUG) -> None:
    """Drop old versions: keep the newest N per artifact and runs, and all they were made from."""
    cli = _cli()
    with cli.reported(debug):
        if keep < 1:
            raise InputError(f"--keep {keep}: must be at least 1")
        if not Path(data).is_dir():
            raise InputError(f"--data {data}: no such data dir")
        from knoxel.store.retention import apply_gc, human, plan_gc
        from knoxel.store import Store

        store = Store(data)
        plan = plan_gc(store, keep)
        done = plan.removals if dry_run else apply_gc(store, plan)
        verb = "would remove" if dry_run else "removed"
        for r in done:
            print(f"{verb} {r.what}  ({human(r.bytes)})")
        freed = sum(r.bytes for r in done)
        counts = {k: sum(1 for r in done if r.kind == k) for k in ("version", "run", "debris")}
        print(f"{verb} {counts['version']} versions, {counts['run']} run records, {counts['debris']} debris; "
              f"{'would free' if dry_run else 'freed'} {human(freed)}; kept {len(plan.kept_versions)} versions, "
              f"{len(plan.kept_runs)} run records")


def register(app) -> None:
    app.command(name="import")(import_)
    app.command(name="learn")(learn)
    app.command(name="gc")(gc)
