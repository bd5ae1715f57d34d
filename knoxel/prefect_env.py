"""Prefect's settings for knoxel, applied before Prefect is imported.

By default Prefect runs on its embedded temporary server (SQLite), with its home from
``prefect_home()``, telemetry off and no network needed. When ``PREFECT_API_URL`` is set,
that server is used instead and none of this is changed but the home. Anything the user
already set in the environment wins.
"""

from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent


def prefect_home() -> Path:
    """Where Prefect keeps its database and results: the one place this is decided.

    In a source checkout (``pyproject.toml`` beside the package): ``.prefect/`` there
    (git-ignored), so each checkout has its own. Installed (site-packages): a per-user
    folder, ``$XDG_STATE_HOME/knoxel/prefect`` (default ``~/.local/state/knoxel/prefect``),
    never inside the installation.
    """
    if (PROJECT_ROOT / "pyproject.toml").is_file() and (PROJECT_ROOT / "knoxel").is_dir():
        return PROJECT_ROOT / ".prefect"
    state = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(state) / "knoxel" / "prefect"


DEFAULTS = {
    "PREFECT_HOME": str(prefect_home()),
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
    Path(os.environ["PREFECT_HOME"]).mkdir(parents=True, exist_ok=True)


configure()
