"""Files shipped with the package: the catalog and the scenarios (package data).

In the repo they are the top-level ``catalog.yaml`` and ``scenarios/``; an installed knoxel has
copies of them inside the package, in ``knoxel/_shipped/`` (pyproject.toml's package-dir maps the
repo's top folder there), so ``knoxel run scenarios/experiment1.yaml`` works from any working folder.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]  # the knoxel package
_INSTALLED = PACKAGE / "_shipped"
SHIPPED = _INSTALLED if _INSTALLED.is_dir() else PACKAGE.parent  # else a source checkout: the repo's top folder
CATALOG = SHIPPED / "catalog.yaml"
SCENARIOS = SHIPPED / "scenarios"

def scenario_file(path: str | Path) -> Path:
    """``path`` if it exists; else the shipped scenario it names (``scenarios/NAME.yaml``,
    ``NAME.yaml`` or ``NAME``); else ``path`` unchanged (the loader reports it missing)."""
    given = Path(path)
    if given.exists() or given.is_absolute():
        return given
    name = given.name if given.suffix in (".yaml", ".yml") else f"{given.name}.yaml"
    if len(given.parts) <= 2 and (len(given.parts) == 1 or given.parts[0] == "scenarios"):
        shipped = SCENARIOS / name
        if shipped.is_file():
            return shipped
    return given
