"""A Prefect server that goes away during a command: noticed, said once, never waited for.

Stages run on knoxel's own store and need no server: Prefect's server only keeps the records
(flow and task runs, events, artifacts). Left alone, Prefect treats a lost server as something
to wait out: every API call is retried with exponential backoff (``PREFECT_CLIENT_MAX_RETRIES``,
about a minute per call), every queued event is retried and logged as an error, and the events
worker is drained at interpreter exit, which took minutes. So once this process knows the
server is gone (``lost()``):

- Prefect's client stops retrying (``max_retries`` 0 in the settings in use) and its
  per-item errors are dropped (``_Quiet``): they would all say the same thing;
- ``ending_command`` prints one line saying the Prefect records are incomplete and ends the
  process with the exit code of the work, skipping the drain of events nobody can receive.

"Gone" is decided conservatively, so a busy server is never given up on: knoxel's own
background server is gone when its process is (``prefect_server.is_supervisor``); a user's
``PREFECT_API_URL`` when two health checks in a row fail.
"""

from __future__ import annotations

import logging
import os
import sys
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Iterator

CHECK_EVERY = 0.5  # s: lost() asks again at most this often (it is called for every Prefect log record)


@dataclass
class _Target:
    url: str
    pid: int | None  # knoxel's background server's process; None for a user's server
    lost_at: float | None = None
    checked: float = 0.0
    answer: bool = False


_target: _Target | None = None
_settings: list = []  # Prefect settings objects this process entered for the rest of its life


def remember_settings(settings) -> None:
    """``settings`` (a Prefect ``Settings`` in use) also stops retrying once the server is lost."""
    _settings.append(settings)


def watch(url: str, pid: int | None = None) -> None:
    """From now on this process reports to the Prefect server at ``url`` (knoxel's own when ``pid``)."""
    global _target
    _target = _Target(url=url, pid=pid)
    _install_quiet()


def lost() -> bool:
    """The server this process reports to has gone away (sticky: once gone, always gone)."""
    t = _target
    if t is None:
        return False
    if t.lost_at is not None:
        return True
    now = time.monotonic()
    if now - t.checked < CHECK_EVERY:
        return t.answer
    t.checked, t.answer = now, _gone(t)
    if t.answer:
        t.lost_at = time.time()
        _install_quiet()
        _stop_retrying()
    return t.answer


def _gone(t: _Target) -> bool:
    from knoxel.service.prefect_server import healthy, is_supervisor

    if t.pid is not None:
        return not is_supervisor(t.pid)
    return not healthy(t.url, timeout=3.0) and not healthy(t.url, timeout=3.0)


def _stop_retrying() -> None:
    """No more minute-long retries of calls to a server that is not there."""
    if "prefect.settings" not in sys.modules:
        return
    from prefect.context import GLOBAL_SETTINGS_CONTEXT
    from prefect.settings import get_current_settings

    for settings in (get_current_settings(), GLOBAL_SETTINGS_CONTEXT.settings, *_settings):
        try:
            settings.client.max_retries = 0
        except Exception:  # noqa: BLE001 - a Prefect without this setting just retries as it always did
            pass


class _Quiet(logging.Filter):
    """Drops Prefect's own log records once the server is lost: knoxel says it once, itself."""

    def filter(self, record: logging.LogRecord) -> bool:
        name = record.name
        prefect = name == "prefect" or name.startswith("prefect.") or name.endswith("Worker")
        return not (prefect and lost())


_QUIET = _Quiet()


def quiet_when_lost() -> None:
    """Called where flows start (Prefect's logging is configured by then): Prefect's records
    about a lost server are dropped from then on."""
    if _target is not None:
        _install_quiet()


def _install_quiet() -> None:
    """The filter on every handler Prefect's records reach: the root logger's and those of
    Prefect's loggers (``prefect._internal``, where the services log, does not propagate).
    Again whenever asked, since Prefect configures its logging when it is first imported."""
    loggers = [logging.getLogger()] + [logging.getLogger(name) for name in list(logging.Logger.manager.loggerDict)
                                       if name == "prefect" or name.startswith("prefect.")]
    for logger in loggers:
        for handler in logger.handlers:
            if _QUIET not in handler.filters:
                handler.addFilter(_QUIET)


def incomplete_line() -> str:
    t = _target
    when = time.strftime("%H:%M:%S", time.localtime(t.lost_at)) if t and t.lost_at else "?"
    return (f"knoxel: the Prefect server ({t.url if t else '?'}) went away during this command (noticed at "
            f"{when}); its Prefect records (flow run, task runs, events, artifacts) are incomplete; "
            f"the results are in the data dir")


@contextmanager
def ending_command() -> Iterator[None]:
    """Around a command that ran flows: when the server was lost, say so once and end the
    process now, with the command's own exit code, instead of draining Prefect's events."""
    code: int | None = None
    try:
        yield
        code = 0
    except SystemExit as e:  # typer.Exit is turned into SystemExit by click, after this
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        raise
    except Exception as e:  # noqa: BLE001 - click.exceptions.Exit (typer.Exit) is an Exception
        exit_code = getattr(e, "exit_code", None)
        code = exit_code if isinstance(exit_code, int) else 1
        if not isinstance(exit_code, int) and lost():  # an error the command did not report (--debug)
            traceback.print_exception(e, file=sys.stderr)
        raise
    finally:
        if code is not None and lost():
            _hard_exit(code)


def _hard_exit(code: int) -> None:
    _install_quiet()
    try:
        print(incomplete_line(), file=sys.stderr, flush=True)
        sys.stdout.flush()
    finally:
        from knoxel.service.prefect_server import touch_last_use

        touch_last_use()
        os._exit(code)
