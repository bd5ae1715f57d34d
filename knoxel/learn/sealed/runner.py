"""The pipeline's side of the sealed learner: one child process per flow run, reused by its stages.

``learner()`` opens a sealed learner for what runs inside it (a flow run); its child process is
started when the first stage needs it (a run whose learning stages are all cached starts none)
and ends with the block. ``run_sealed`` outside such a block starts a child for that one stage.

The child is a fresh interpreter, ``python -m knoxel.learn.sealed`` (``serve``), talking over
its stdin and stdout: not a multiprocessing spawn, which runs the caller's main module again in
the child (a script calling ``knoxel.run`` without an ``if __name__ == "__main__"`` guard).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import subprocess
import sys
import threading
from contextvars import ContextVar
from pathlib import Path
from typing import Any, Callable, Iterator

# -P: the folder the pipeline runs in is not put on the child's sys.path (it gets the parent's own)
COMMAND = (sys.executable, "-P", "-m", "knoxel.learn.sealed")


def _naming(places: tuple[str, ...]) -> tuple[str, ...]:
    """The environment variables whose value names one of ``places`` (the run's paths)."""
    forms = {str(p) for p in places if p} | {str(Path(p).resolve()) for p in places if p}
    return tuple(sorted(n for n, v in os.environ.items() if any(f in v for f in forms)))


class Learner:
    """A sealed child process, started on first use and kept for the stages that follow."""

    def __init__(self, on_start: Callable[[], None] | None = None) -> None:
        """``on_start``: called each time the child is started, i.e. when a stage first needs it (a
        learning stage really runs), and again after ``close`` if another stage does."""
        self._child: subprocess.Popen | None = None
        self._lock = threading.Lock()
        self._on_start = on_start

    def _start(self) -> subprocess.Popen:
        child = subprocess.Popen(COMMAND, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        child.stdin.write(pickle.dumps(list(sys.path)))
        child.stdin.flush()
        return child

    def run(self, target: str, stage: str, params: dict[str, Any], handed: dict[str, Any],
            tables: dict[str, Any], hide: tuple[str, ...]) -> dict[str, Any]:
        with self._lock:  # one call at a time on the one pipe
            if self._child is None:
                self._child = self._start()
                if self._on_start is not None:
                    self._on_start()
            child = self._child
            try:
                child.stdin.write(pickle.dumps((target, stage, params, handed, tables, _naming(hide))))
                child.stdin.flush()
                status, value = pickle.load(child.stdout)
            except (EOFError, OSError, pickle.UnpicklingError) as e:
                raise RuntimeError(f"stage {stage}: the sealed learner's process ended before the stage did "
                                   f"(exit code {child.poll()}: {type(e).__name__})") from e
        if status == "error":
            raise value
        return value

    def close(self, grace: float = 30.0) -> None:
        with self._lock:
            child, self._child = self._child, None
        if child is None:
            return
        with contextlib.suppress(OSError):
            child.stdin.close()  # its end of input: the child leaves its loop and exits
        try:
            child.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        child.stdout.close()


_CURRENT: ContextVar[Learner | None] = ContextVar("knoxel_sealed_learner", default=None)


@contextlib.contextmanager
def learner(on_start: Callable[[], None] | None = None) -> Iterator[Learner]:
    """One sealed learner for the stages run inside the block; its process ends with it.
    ``on_start`` as for ``Learner``."""
    one = Learner(on_start)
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
