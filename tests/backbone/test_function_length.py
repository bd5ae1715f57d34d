"""Code one can read in a sitting: no function of the project longer than about 60 lines."""

from __future__ import annotations

import ast
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("knoxel", "tasks", "flows", "schemas")
LIMIT = 60  # lines from ``def`` to the function's last line, docstring and nested functions included
# Functions that may be longer, each with the reason: keep this list empty or short.
ALLOWED: dict[str, str] = {}


def _sources() -> list[Path]:
    """Every Python file of the project's packages, once (the package reaches some through links)."""
    seen: dict[Path, None] = {}
    for top in PACKAGES:
        for folder, dirs, files in os.walk(ROOT / top, followlinks=True):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for f in files:
                if f.endswith(".py"):
                    seen.setdefault((Path(folder) / f).resolve(), None)
    return list(seen)


def _long_functions(source: str, limit: int) -> list[tuple[str, int, int]]:
    """(name, first line, length) of every function in ``source`` longer than ``limit`` lines."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            if length > limit:
                out.append((node.name, node.lineno, length))
    return out


def test_the_measure_counts_lines_from_def_to_the_end():
    body = "\n".join(f"    x{i} = {i}" for i in range(LIMIT - 1))
    assert _long_functions(f"def ok():\n{body}\n", LIMIT) == []
    assert _long_functions(f"def too_long():\n{body}\n    return 0\n", LIMIT) == [("too_long", 1, LIMIT + 1)]
    nested = f"class C:\n    def m(self):\n        def inner():\n{body.replace('    ', '            ')}\n            pass\n"
    assert [n for n, _, _ in _long_functions(nested, LIMIT)] == ["m", "inner"]


def test_no_function_is_longer_than_the_limit():
    files = _sources()
    assert len(files) > 50, "the check sees the project's modules"
    found = []
    for path in files:
        rel = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        for name, line, length in _long_functions(path.read_text(encoding="utf-8"), LIMIT):
            if f"{rel}:{name}" not in ALLOWED:
                found.append(f"{rel}:{line} {name} ({length} lines)")
    assert not found, f"functions over {LIMIT} lines (split them): " + "; ".join(sorted(found))
