"""Further `knoxel` sub-commands, one module each, each with ``register(app)``.

``knoxel.cli`` registers every module found here, in name order, so adding a command means
adding a module, never editing a list.
"""

import pkgutil
from importlib import import_module


def register_all(app) -> None:
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        import_module(f"{__name__}.{info.name}").register(app)
