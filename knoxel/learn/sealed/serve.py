"""The sealed learner's process: ``python -m knoxel.learn.sealed`` (see ``runner``).

A fresh interpreter, not a multiprocessing child: spawn re-runs the caller's main module in the
child (a plain script that calls ``knoxel.run`` without a ``__main__`` guard would start a second
flow run there). The parent writes pickles to its stdin: first its ``sys.path`` (so the child
finds the same stage code), then one ``run_stage`` call each, and reads one reply per call from
its stdout, ``("ok", outputs)`` or ``("error", exception)``. What a stage's code prints goes to
stderr: stdout is the channel.
"""

from __future__ import annotations

import os
import pickle
import sys
from typing import Any, BinaryIO

from knoxel.learn.sealed.child import SealedStageError, run_stage
from knoxel.learn.sealed.guard import seal


def _channels() -> tuple[BinaryIO, BinaryIO]:
    """The parent's pipes, on descriptors of their own; fd 0 becomes /dev/null and fd 1 stderr."""
    inp = os.fdopen(os.dup(0), "rb")
    out = os.fdopen(os.dup(1), "wb")
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    return inp, out


def _reply(call: tuple) -> bytes:
    try:
        answer: tuple[str, Any] = ("ok", run_stage(*call))
    except KeyboardInterrupt:  # Ctrl-C reached the whole process group: the parent stops the run
        raise
    except BaseException as error:  # noqa: BLE001 - every error goes back to the stage that asked
        answer = ("error", error)
    try:
        return pickle.dumps(answer)
    except Exception as e:  # noqa: BLE001 - outputs that cannot travel are that stage's error
        return pickle.dumps(("error", SealedStageError(f"its result cannot be sent back: {type(e).__name__}: {e}")))


def main() -> None:
    try:
        _serve()
    except KeyboardInterrupt:  # quietly: the parent says what was interrupted
        sys.exit(130)


def _serve() -> None:
    inp, out = _channels()
    sys.path[:] = pickle.load(inp)
    seal()
    while True:
        try:
            call = pickle.load(inp)
        except EOFError:  # the parent closed the pipe: the flow run's learning is over
            return
        out.write(_reply(call))
        out.flush()
