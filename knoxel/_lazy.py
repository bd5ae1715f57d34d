"""Lazy package namespaces (PEP 562): a package's re-exported names are imported on first use.

A command that only reads a parameter default (``knoxel.sim.params``) must not pay for what
the package's other modules import (pybullet, unified-planning, scipy). A package therefore
writes its re-exports as ordinary ``from ... import ...`` statements under
``if TYPE_CHECKING:`` (what readers, type checkers and ``tasks._code`` read; they never run)
and ends with

    __getattr__, __dir__, __all__ = lazy_exports(__name__, __file__)

which reads those statements from the package's own source, once, and imports a name's
module the first time the name is used. The import statements are the one list of what the
package exports.
"""

from __future__ import annotations

import ast
import sys
from importlib import import_module
from pathlib import Path
from typing import Any, Callable


def _type_checking_block(node: ast.stmt) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def exported_names(package: str, source: str | bytes) -> dict[str, tuple[str, str]]:
    """name -> (module, attribute) for every ``from M import a [as b]`` under ``if TYPE_CHECKING:``."""
    where: dict[str, tuple[str, str]] = {}
    for node in ast.parse(source).body:
        if not _type_checking_block(node):
            continue
        for stmt in node.body:
            if not isinstance(stmt, ast.ImportFrom):
                raise TypeError(f"{package}: only `from M import name` belongs in the TYPE_CHECKING block")
            if stmt.level:
                base = package.rsplit(".", stmt.level - 1)[0] if stmt.level > 1 else package
                module = f"{base}.{stmt.module}" if stmt.module else base
            else:
                module = stmt.module or ""
            for alias in stmt.names:
                where[alias.asname or alias.name] = (module, alias.name)
    return where


def lazy_exports(package: str, file: str) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """The package's ``__getattr__``, ``__dir__`` and ``__all__`` (see the module docstring)."""
    where = exported_names(package, Path(file).read_bytes())

    def __getattr__(name: str) -> Any:
        try:
            module, attribute = where[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(import_module(module), attribute)
        setattr(sys.modules[package], name, value)  # later look-ups are plain attribute reads
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(where))

    return __getattr__, __dir__, sorted(where)
