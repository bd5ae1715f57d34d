"""knoxel: learn what a demonstration meant, plan it in PDDL, do it again in a new scene.

The Python API (``knoxel.api``): ``knoxel.run(scenario, data=..., overrides=...)``,
``knoxel.load(data)`` and ``knoxel.kedro_catalog(data)``. Names are imported on first use
(``knoxel._lazy``), so ``import knoxel`` stays as cheap as the command line needs.
"""

from typing import TYPE_CHECKING

from knoxel._lazy import lazy_exports

if TYPE_CHECKING:
    from knoxel.api import DataDir, Outcome, RunResult, kedro_catalog, load, run

__getattr__, __dir__, __all__ = lazy_exports(__name__, __file__)
