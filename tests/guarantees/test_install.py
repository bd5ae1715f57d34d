"""Point 4 of issue 14: what a plain install gets (the full fresh-venv check is .ci/plain_install).

The wheel is built for real (``pip wheel``), unpacked as an installation would be, and run
from another folder with only that code (the editable finder removed): one top-level
package, catalog and scenarios inside it, Prefect's home outside it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from tests.support import ROOT

ONLY_THE_WHEEL = "import sys; sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f).lower()]; "


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
                   check=True, capture_output=True, timeout=600)
    (found,) = out.glob("knoxel-*.whl")
    return found


def test_the_wheel_claims_one_top_level_name_and_ships_its_data(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == {"knoxel"}
    top_level = next(n for n in names if n.endswith("top_level.txt"))
    assert zipfile.ZipFile(wheel).read(top_level).decode().split() == ["knoxel"]
    for needed in ("knoxel/_shipped/catalog.yaml", "knoxel/_shipped/scenarios/experiment1.yaml",
                   "knoxel/_shipped/scenarios/experiment2.yaml", "knoxel/perception/focal_colours.csv",
                   "knoxel/tasks/__init__.py", "knoxel/tasks/outcome.py", "knoxel/flows/run.py",
                   "knoxel/schemas/__init__.py"):
        assert needed in names, needed


def _run(site: Path, cwd: Path, code: str, home: Path) -> subprocess.CompletedProcess:
    env = {"PATH": os.environ["PATH"], "HOME": str(home), "PYTHONPATH": str(site)}
    return subprocess.run([sys.executable, "-c", ONLY_THE_WHEEL + code], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def test_the_unpacked_wheel_runs_from_another_folder(wheel, tmp_path):
    site, elsewhere, home = tmp_path / "site", tmp_path / "elsewhere", tmp_path / "home"
    for d in (elsewhere, home):
        d.mkdir()
    zipfile.ZipFile(wheel).extractall(site)
    where = _run(site, elsewhere, "import knoxel, knoxel.service.prefect_env as p, knoxel.store as s; "
                 "print(knoxel.__file__); print(p.prefect_home()); print(s.CATALOG_PATH)", home)
    assert where.returncode == 0, where.stderr
    package, prefect_home, catalog = (Path(line) for line in where.stdout.split())
    assert package.is_relative_to(site)  # the code run is the wheel's
    assert prefect_home.is_relative_to(home) and not prefect_home.is_relative_to(site)
    assert catalog.is_file() and catalog.is_relative_to(site)
    no_generic = _run(site, elsewhere, "import tasks", home)
    assert no_generic.returncode != 0 and "No module named 'tasks'" in no_generic.stderr
    for command in ("params", "artifacts"):
        r = _run(site, elsewhere, f"from knoxel.cli import app; sys.argv = ['knoxel', '{command}']; app()", home)
        assert r.returncode == 0 and r.stdout.strip(), r.stderr
    shipped = _run(site, elsewhere, "from knoxel.store.resources import scenario_file; "
                   "print(scenario_file('scenarios/experiment1.yaml'))", home)
    assert Path(shipped.stdout.strip()).is_relative_to(site)


def _setuptools() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_the_listed_packages_are_the_folders_of_the_repo():
    """Discovery does not follow package-dir mappings, so pyproject.toml lists the packages: a
    package folder missing from the list would be missing from every plain install."""
    mapped = {name: folder for name, folder in _setuptools()["package-dir"].items() if folder != "."}
    folders = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "knoxel").rglob("__init__.py")}
    for name, folder in mapped.items():
        folders |= {".".join((name, *p.parent.relative_to(ROOT / folder).parts)) for p in (ROOT / folder).rglob("__init__.py")}
    assert set(_setuptools()["packages"]) - {"knoxel._shipped"} == folders


def test_the_code_versions_map_the_same_folders_as_the_install():
    from knoxel.tasks import _code

    assert _code.PACKAGE_DIRS == {name: folder for name, folder in _setuptools()["package-dir"].items() if folder != "."}


def test_the_repo_has_no_symbolic_link():
    """tasks/, flows/, schemas/, catalog.yaml and scenarios/ reach the package through pyproject.toml."""
    r = subprocess.run(["git", "ls-files", "-s"], cwd=ROOT, capture_output=True, text=True, check=True)
    assert [line for line in r.stdout.splitlines() if line.startswith("120000")] == []
