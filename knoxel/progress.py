"""Progress on a terminal: a live "running <stage>" line for every stage, bars for long loops.

    with within("run 1 of 2: experiment1 seed 1"):   # a sweep, around each run (optional)
    with status("simulate"):                 # the flow, around each stage
        with progress(total, "simulating demonstrations") as advance:   # inside a long stage
            for step in steps:
                ...
                advance()            # one unit done; advance(0, total=n) changes the total

On a terminal ``status`` shows a spinner, "running <stage>" and the time it has taken, and a
``progress`` bar inside it joins the same display (one live display: rich allows no second);
everything disappears when the block ends. Nothing at all is shown (rich is not even imported)
unless stdout is a TTY and the environment variable ``KNOXEL_PROGRESS`` is not ``0``: tests,
CI, pipes, ``--json`` output and the Python API stay clean.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager, nullcontext as _nothing
from typing import Any, Callable, Iterator, Protocol


class Advance(Protocol):
    def __call__(self, steps: float = 1, *, total: float | None = None) -> None: ...


def _noop(steps: float = 1, *, total: float | None = None) -> None:
    return None


# The live display of the block running now (``status``'s, or a lone ``progress``'s); the bars of
# nested blocks are tasks of it.
_live: Any = None

# Told the name of each stage as it starts, terminal or not: a `knoxel demo` worker process,
# whose own terminal output would overwrite its siblings', tells its parent (``board``).
_listener: Callable[[str], None] | None = None


# What the stage lines are part of ("run 2 of 4: experiment1 seed 2", a sweep's run), or "".
_within = ""


@contextmanager
def within(text: str) -> Iterator[None]:
    """Inside the block, every stage's line starts with ``text: `` (which run of a sweep it is)."""
    global _within
    outer, _within = _within, text
    try:
        yield
    finally:
        _within = outer


def tell(listener: Callable[[str], None] | None) -> None:
    """From now on, call ``listener(stage)`` as each stage starts (None: stop)."""
    global _listener
    _listener = listener


def enabled() -> bool:
    """Whether anything is shown: stdout is a terminal and KNOXEL_PROGRESS is not 0."""
    if os.environ.get("KNOXEL_PROGRESS", "").strip() == "0":
        return False
    try:
        return sys.stdout.isatty()
    except (AttributeError, ValueError):  # replaced or closed stdout
        return False


def _display(redirect: bool = False):
    from rich.console import Console
    from rich.progress import BarColumn, Progress, ProgressColumn, SpinnerColumn, TextColumn, TimeElapsedColumn
    from rich.text import Text

    class Count(ProgressColumn):
        """``3/7`` for a bar, nothing for a status line (no total)."""

        def render(self, task) -> Text:
            return Text("" if task.total is None else f"{task.completed:g}/{task.total:g}", style="progress.download")

    return Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), Count(), TimeElapsedColumn(),
                    console=Console(file=sys.stdout), transient=True, redirect_stdout=redirect, redirect_stderr=redirect)


@contextmanager
def _shown(description: str, total: float | None) -> Iterator[tuple[Any, Any]]:
    """(display, task) of a new line: in the live display if there is one, else in a display of its own."""
    global _live
    if _live is not None:
        task = _live.add_task(description, total=total)
        try:
            yield _live, task
        finally:
            _live.remove_task(task)
        return
    display = _display()
    with display:
        task = display.add_task(description, total=total)
        display.refresh()  # shown at once, even for a block that ends before rich's first refresh
        _live = display
        try:
            yield display, task
        finally:
            _live = None


@contextmanager
def status(stage: str) -> Iterator[None]:
    """A live "running <stage>" line while the block runs (see the module docstring)."""
    if _listener is not None:
        _listener(stage)
    with busy(f"{_within}: running {stage}" if _within else f"running {stage}"):
        yield


@contextmanager
def busy(text: str) -> Iterator[None]:
    """A live line saying ``text`` while the block runs (a wait that is no stage: the server's start)."""
    if not enabled():
        yield
        return
    with _shown(text, None):
        yield


@contextmanager
def progress(total: float | None, description: str) -> Iterator[Callable[..., None]]:
    """A context manager yielding ``advance(steps=1, *, total=None)``; see the module docstring."""
    if not enabled():
        yield _noop
        return
    with _shown(description, total) as (display, task):

        def advance(steps: float = 1, *, total: float | None = None) -> None:
            if total is not None:
                display.update(task, total=total)
            display.advance(task, steps)

        yield advance


@contextmanager
def board() -> Iterator[Callable[[str, str | None], None]]:
    """Live lines by key, for work that runs elsewhere (``knoxel demo``'s worker processes):
    ``show(key, text)`` sets a line, ``show(key, None)`` removes it. What the block prints goes
    above the lines; a ``status`` inside joins them. Off a terminal ``show`` does nothing."""
    global _live
    if not enabled():
        yield lambda key, text: None
        return
    outer = _live  # inside another live display the lines join it: rich allows one at a time
    display, lines = outer or _display(redirect=True), {}

    def show(key: str, text: str | None) -> None:
        if text is None:
            if key in lines:
                display.remove_task(lines.pop(key))
        elif key in lines:
            display.update(lines[key], description=text, refresh=True)
        else:
            lines[key] = display.add_task(text, total=None)
            display.refresh()

    with _nothing() if outer else display:
        _live = display
        try:
            yield show
        finally:
            for key in list(lines):
                show(key, None)
            _live = outer
