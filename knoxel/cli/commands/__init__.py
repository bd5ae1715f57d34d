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


def help_without_a_value() -> None:
    """typer lists its own ``--help`` as ``<bool>``, as if it took a value: give every command's
    help option the empty metavar ``flag`` gives knoxel's own flags."""
    from typer.core import TyperCommand, TyperGroup

    for cls in (TyperCommand, TyperGroup):
        if getattr(cls.get_help_option, "_knoxel", False):
            continue
        made = cls.get_help_option

        def get_help_option(self, ctx, _made=made):
            option = _made(self, ctx)
            if option is not None:
                option.metavar = ""
            return option

        get_help_option._knoxel = True
        cls.get_help_option = get_help_option


def register_all(app) -> None:
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        import_module(f"{__name__}.{info.name}").register(app)
