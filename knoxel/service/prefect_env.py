"""Prefect's settings for knoxel, applied before Prefect is imported.

Prefect's home is ``prefect_home()`` (the one place that decides where it is), telemetry is
off and no network is needed. The commands that run flows share one local background server
(``knoxel.service.prefect_server``) unless ``PREFECT_API_URL`` is set, in which case that server is
used. Anything the user already set in the environment wins.
"""

from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[2]


def default_home() -> Path:
    """Where Prefect's home (database, results, knoxel's server record) goes unless PREFECT_HOME is set.

    In a source checkout (``pyproject.toml`` beside the package): ``.prefect/`` there
    (git-ignored), so each checkout has its own. Installed (site-packages): a per-user
    folder, ``$XDG_STATE_HOME/knoxel/prefect`` (default ``~/.local/state/knoxel/prefect``),
    never inside the installation.
    """
    if (PROJECT_ROOT / "pyproject.toml").is_file() and (PROJECT_ROOT / "knoxel").is_dir():
        return PROJECT_ROOT / ".prefect"
    state = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(state) / "knoxel" / "prefect"


def prefect_home() -> Path:
    """Prefect's home for this process: PREFECT_HOME if set, else ``default_home()``."""
    return Path(os.environ.get("PREFECT_HOME") or default_home())


DEFAULTS = {
    "PREFECT_HOME": str(default_home()),
    "PREFECT_SERVER_ANALYTICS_ENABLED": "false",
    "PREFECT_SERVER_UI_ENABLED": "false",
    "PREFECT_CLOUD_ENABLE_ORCHESTRATION_TELEMETRY": "false",
    "DO_NOT_TRACK": "1",
    "KEDRO_DISABLE_TELEMETRY": "true",
    # knoxel prints its own stage table; Prefect's per-task INFO lines would drown it.
    "PREFECT_LOGGING_LEVEL": "ERROR",
    # Loggers outside prefect.* (the EventsWorker's "still processing" at exit) use the root level.
    "PREFECT_LOGGING_ROOT_LEVEL": "ERROR",
    # A failing stage is reported by knoxel as one line; Prefect's tracebacks are for --debug.
    "PREFECT_LOGGING_LOGGERS_PREFECT_FLOW_RUNS_LEVEL": "CRITICAL",
    "PREFECT_LOGGING_LOGGERS_PREFECT_TASK_RUNS_LEVEL": "CRITICAL",
    # The temporary server starts in a subprocess; a loaded 2-core CI machine needs time.
    "PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS": "120",
    "PREFECT_RESULTS_PERSIST_BY_DEFAULT": "true",
}


def configure() -> None:
    for key, value in DEFAULTS.items():
        os.environ.setdefault(key, value)
    prefect_home().mkdir(parents=True, exist_ok=True)


configure()
