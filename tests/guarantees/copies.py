"""A temporary copy of the project, and `knoxel` run from it (not from the installed tree).

An editable install puts a finder on ``sys.meta_path`` that maps the project's packages to
this checkout; a module missing in the copy would silently be found there. The command run
on a copy removes that finder first, so the copy is all the code there is.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from tests.support import ROOT

PACKAGES = ("knoxel", "tasks", "flows", "schemas")
ONLY_THE_COPY = ("import sys; sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f).lower()]; "
                 "from knoxel.cli import app; app()")


def copy_project(dest: Path) -> Path:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in PACKAGES:
        shutil.copytree(ROOT / name, dest / name, symlinks=True, ignore=ignore)
    for name in ("catalog.yaml", "pyproject.toml"):
        shutil.copy2(ROOT / name, dest / name)
    shutil.copytree(ROOT / "scenarios", dest / "scenarios")
    return dest


def knoxel_in(root: Path, *args: str, env: dict[str, str] | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """`knoxel ARGS` with the copy at ``root`` as the only project code, run in ``root``."""
    return subprocess.run([sys.executable, "-c", ONLY_THE_COPY, *args], cwd=root,
                          env=dict(env if env is not None else os.environ, PYTHONPATH=str(root)),
                          capture_output=True, text=True, timeout=timeout)
