"""A tiny progress hook for long stages (simulation, execution).

    with progress(total, "simulating demonstrations") as advance:
        for step in steps:
            ...
            advance()            # one unit done; advance(0, total=n) changes the total

On a terminal this shows a rich progress bar that disappears when the block ends. It does
nothing at all (rich is not even imported) unless stdout is a TTY and the environment
variable ``KNOXEL_PROGRESS`` is not ``0``: tests, CI, pipes and ``--json`` output stay clean.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from typing import Callable, Iterator, Protocol


class Advance(Protocol):
    def __call__(self, steps: float = 1, *, total: float | None = None) -> None: ...


def _noop(steps: float = 1, *, total: float | None = None) -> None:
    return None


def enabled() -> bool:
    """Whether bars are shown: stdout is a terminal and KNOXEL_PROGRESS is not 0."""
    if os.environ.get("KNOXEL_PROGRESS", "").strip() == "0":
        return False
    try:
        return sys.stdout.isatty()
    except (AttributeError, ValueError):  # replaced or closed stdout
        return False


@contextmanager
def progress(total: float | None, description: str) -> Iterator[Callable[..., None]]:
    """A context manager yielding ``advance(steps=1, *, total=None)``; see the module docstring."""
    if not enabled():
        yield _noop
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   console=Console(file=sys.stdout), transient=True, redirect_stdout=False, redirect_stderr=False)
    with bar:
        task = bar.add_task(description, total=total)

        def advance(steps: float = 1, *, total: float | None = None) -> None:
            if total is not None:
                bar.update(task, total=total)
            bar.advance(task, steps)

        yield advance
