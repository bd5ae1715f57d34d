"""knoxel's own warnings: one plain line each on the current stderr.

knoxel keeps Prefect's loggers and the root logger at ERROR (``prefect_env``), so a warning
left to them would be dropped; a logger from ``warnings_logger`` prints its warnings itself.
"""

from __future__ import annotations

import logging
import sys


class _Stderr(logging.Handler):
    """One plain line on the stderr of the moment (a test's captured stderr too)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            print(self.format(record), file=sys.stderr, flush=True)
        except Exception:  # noqa: BLE001 - logging must never fail the run
            pass


def warnings_logger(name: str) -> logging.Logger:
    """The logger ``name``, printing its warnings (and worse) as plain lines, not passing them on."""
    log = logging.getLogger(name)
    log.setLevel(logging.WARNING)
    if not any(isinstance(h, _Stderr) for h in log.handlers):
        log.addHandler(_Stderr(logging.WARNING))
        log.propagate = False
    return log
