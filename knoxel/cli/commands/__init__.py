"""Further `knoxel` sub-commands, one module each, each with ``register(app)``.

``knoxel.cli`` registers every module found here, in name order, so adding a command means
adding a module, never editing a list.
"""

import pkgutil
from importlib import import_module
from typing import Any

import typer


def flag(name: str, help: str, **kw: Any):
    """A boolean option that takes no value. ``metavar=""``: typer's rich help would list it as
    ``<bool>``, as if it took one."""
    return typer.Option(False, name, help=help, metavar="", **kw)


def register_all(app) -> None:
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        import_module(f"{__name__}.{info.name}").register(app)
