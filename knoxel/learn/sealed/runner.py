"""The pipeline's side of the sealed learner: one spawned child per flow run, reused by its stages.

``learner()`` opens a sealed learner for what runs inside it (a flow run); its child process is
spawned when the first stage needs it (a run whose learning stages are all cached spawns none)
and ends with the block. ``run_sealed`` outside such a block spawns a child for that one stage.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import threading
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextvars import ContextVar
from pathlib import Path
from typing import Any, Iterator

from knoxel.learn.sealed.child import run_stage
from knoxel.learn.sealed.guard import seal


def _naming(places: tuple[str, ...]) -> tuple[str, ...]:
    """The environment variables whose value names one of ``places`` (the run's paths)."""
    forms = {str(p) for p in places if p} | {str(Path(p).resolve()) for p in places if p}
    return tuple(sorted(n for n, v in os.environ.items() if any(f in v for f in forms)))


class Learner:
    """A sealed child process, spawned on first use and kept for the stages that follow."""

    def __init__(self) -> None:
        self._pool: ProcessPoolExecutor | None = None
        self._lock = threading.Lock()

    def run(self, target: str, stage: str, params: dict[str, Any], handed: dict[str, Any],
            tables: dict[str, Any], hide: tuple[str, ...]) -> dict[str, Any]:
        with self._lock:
            if self._pool is None:
                if multiprocessing.current_process().daemon:
                    raise RuntimeError(f"stage {stage}: the sealed learner cannot start in a daemonic process "
                                       f"(a dask worker: set distributed.worker.daemon to false)")
                self._pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                                 initializer=seal)
            pool = self._pool
        try:
            return pool.submit(run_stage, target, stage, params, handed, tables, _naming(hide)).result()
        except BrokenProcessPool as e:
            raise RuntimeError(f"stage {stage}: the sealed learner's process ended before the stage did "
                               f"({e})") from e

    def close(self) -> None:
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


_CURRENT: ContextVar[Learner | None] = ContextVar("knoxel_sealed_learner", default=None)


@contextlib.contextmanager
def learner() -> Iterator[Learner]:
    """One sealed learner for the stages run inside the block; its process ends with it."""
    one = Learner()
    token = _CURRENT.set(one)
    try:
        yield one
    finally:
        _CURRENT.reset(token)
        one.close()


def run_sealed(target: str, stage: str, params: dict[str, Any], handed: dict[str, Any],
               tables: dict[str, Any], hide: tuple[str, ...] = ()) -> dict[str, Any]:
    """Stage ``stage``'s code ``target`` (``module:function``) on ``tables`` in the sealed learner:
    the current one (``learner()``), else one for this stage alone. ``hide``: the run's paths,
    whose environment variables the child drops (it is told their names, never the paths)."""
    current = _CURRENT.get()
    if current is not None:
        return current.run(target, stage, params, handed, tables, hide)
    with learner() as one:
        return one.run(target, stage, params, handed, tables, hide)
