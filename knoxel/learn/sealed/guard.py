"""What seals the learner's process: run once in the spawned child, before any stage's code."""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import types
from multiprocessing.util import Finalize

ARGV = ["knoxel-learner"]

# What a learning stage must never import: whatever holds the truth (the simulator, the scenario
# and its loader), the store and what writes to it, the stages after learning, and whatever knows
# the run (the stage declarations and flows hold the RunSpec, Prefect the flow run's parameters).
BLOCKED = ("knoxel.sim", "knoxel.scenario", "knoxel.scenarios", "knoxel.store", "knoxel.planning",
           "knoxel.execution", "knoxel.tasks", "knoxel.flows", "knoxel.api", "knoxel.cli", "knoxel.cli.commands",
           "knoxel.store.recordings", "knoxel.store.retention", "knoxel.service.orchestrator", "knoxel.service", "knoxel.service.prefect_env",
           "knoxel.service.prefect_server", "knoxel.service.prefect_supervisor", "knoxel.evaluation", "knoxel.report", "prefect")

# Environment variables that name a run's places (Prefect's home and API, knoxel's own settings).
ENV_PREFIXES = ("KNOXEL", "PREFECT")


class SealedImport(ImportError):
    """A learning stage imported what the sealed learner refuses (``BLOCKED``)."""


def blocked(name: str) -> bool:
    return any(name == b or name.startswith(b + ".") for b in BLOCKED)


class SealedPath(PermissionError):
    """A learning stage looked into another process (``/proc/<pid>``: the pipeline's command
    line, environment and working folder)."""


FILE_EVENTS = ("open", "os.listdir", "os.scandir")


def _other_process(path) -> bool:
    if isinstance(path, int) or path is None:
        return False
    parts = os.path.normpath(os.fsdecode(os.fspath(path))).split(os.sep)
    return len(parts) > 2 and parts[1] == "proc" and parts[2].isdigit() and int(parts[2]) != os.getpid()


def _refuse(event: str, args: tuple) -> None:
    # An audit hook, not a meta-path finder: a stage's code can pop a finder off sys.meta_path,
    # but no code can remove an audit hook. "import" is raised for every module that is loaded.
    if event == "import" and isinstance(args[0], str) and blocked(args[0]):
        raise SealedImport(f"the sealed learner may not import {args[0]} (a learning stage reads only "
                           f"the tables and parameters it was handed)", name=args[0])
    if event in FILE_EVENTS and args and _other_process(args[0]):
        raise SealedPath(f"the sealed learner may not look into another process: {args[0]}")


def _forget_blocked_modules() -> None:
    """Drop what the child imported before it was sealed (the parent's main module runs first)."""
    for name in [n for n in sys.modules if blocked(n)]:
        parent, _, child = name.rpartition(".")
        module = sys.modules.pop(name)
        if parent in sys.modules and getattr(sys.modules[parent], child, None) is module:
            delattr(sys.modules[parent], child)
    # the parent's __main__ (a command line's script) ran here as __mp_main__: replace it
    empty = types.ModuleType("__main__")
    sys.modules["__main__"] = sys.modules["__mp_main__"] = empty


def drop_env(names: tuple[str, ...] = ()) -> None:
    """Remove knoxel's and Prefect's variables and ``names`` (the parent names those whose value
    holds the run's paths, never the values) from this process's environment."""
    for name in [n for n in os.environ if n.startswith(ENV_PREFIXES) or n in names]:
        del os.environ[name]


def seal() -> str:
    """Seal this process; returns its working directory."""
    sys.argv[:] = ARGV
    sys.orig_argv[:] = ARGV
    drop_env()
    workdir = tempfile.mkdtemp(prefix="knoxel-learner-")
    os.chdir(workdir)
    os.environ.pop("OLDPWD", None)  # the shell's folders are the parent's, where a scenario may lie
    os.environ["PWD"] = workdir
    # a pool's worker leaves through os._exit: multiprocessing's finalizers run, atexit's do not
    Finalize(None, shutil.rmtree, args=(workdir,), kwargs={"ignore_errors": True}, exitpriority=0)
    _forget_blocked_modules()
    sys.addaudithook(_refuse)
    return workdir
