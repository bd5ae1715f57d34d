"""A temporary copy of the project, and `knoxel` run from it (not from the installed tree).

An editable install puts a finder on ``sys.meta_path`` that maps the project's packages to
this checkout; a module missing in the copy would silently be found there. The command run
on a copy removes that finder first, so the copy is all the code there is, and maps the copy's
tasks/, flows/ and schemas/ to knoxel.tasks etc. as pyproject.toml's package-dir does.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

from tests.support import ROOT

# knoxel.tasks -> tasks, ...: the subpackages pyproject.toml installs from folders outside knoxel/
# (not knoxel._shipped, the data package of the repo's top folder)
PACKAGE_DIRS = {name: folder for name, folder in
                tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"].items()
                if folder != "."}
PACKAGES = ("knoxel", *PACKAGE_DIRS.values())
ONLY_THE_COPY = ("import sys; sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f).lower()]; "
                 "import os, knoxel; knoxel.__path__.append(os.path.dirname(knoxel.__path__[0])); "  # tasks/: knoxel.tasks
                 "from knoxel.cli import app; app()")


def copy_project(dest: Path) -> Path:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in PACKAGES:
        shutil.copytree(ROOT / name, dest / name, symlinks=True, ignore=ignore)
    for name in ("catalog.yaml", "pyproject.toml"):
        shutil.copy2(ROOT / name, dest / name)
    shutil.copytree(ROOT / "scenarios", dest / "scenarios")
    return dest


def source_file(name: str, root: Path) -> Path | None:
    """The file of project module ``name`` in the repo layout under ``root`` (None: no project module)."""
    parts = name.split(".")
    if parts[0] != "knoxel":
        return None
    folder = PACKAGE_DIRS.get(".".join(parts[:2]))
    base = root.joinpath(folder, *parts[2:]) if folder else root.joinpath(*parts)
    for f in (Path(f"{base}.py"), base / "__init__.py"):
        if f.is_file():
            return f
    return None


def knoxel_in(root: Path, *args: str, env: dict[str, str] | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """`knoxel ARGS` with the copy at ``root`` as the only project code, run in ``root``."""
    return subprocess.run([sys.executable, "-c", ONLY_THE_COPY, *args], cwd=root,
                          env=dict(env if env is not None else os.environ, PYTHONPATH=str(root)),
                          capture_output=True, text=True, timeout=timeout)
