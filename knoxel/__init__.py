"""knoxel: learn what a demonstration meant, plan it in PDDL, do it again in a new scene.

The Python API (``knoxel.api``): ``knoxel.run(scenario, data=..., overrides=...)``,
``knoxel.load(data)`` and ``knoxel.kedro_catalog(data)``, imported on first use, so that
``import knoxel`` stays as cheap as the command line needs.
"""

from importlib import import_module

API = ("run", "load", "kedro_catalog", "DataDir", "Outcome", "RunResult")


def __getattr__(name: str):
    # By name, not by an import statement: a stage's code version (tasks._code) follows the import
    # statements of every package its modules pass through, and no stage runs the API.
    if name in API:
        return getattr(import_module("knoxel.api"), name)
    raise AttributeError(f"module 'knoxel' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(API))
