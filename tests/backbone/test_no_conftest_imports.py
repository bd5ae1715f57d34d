"""No test imports ``tests.conftest``: pytest loads a conftest itself, and importing it as a module
gives a second copy of its fixtures and session state (shared helpers live in ``tests/support.py``)."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent


def _imported_modules(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module if node.level == 0 else "." * node.level + node.module)
    return names


def test_no_test_module_imports_a_conftest():
    offenders = {str(p.relative_to(TESTS)): sorted(m for m in _imported_modules(p) if m.split(".")[-1] == "conftest")
                 for p in TESTS.rglob("*.py")}
    assert {p: m for p, m in offenders.items() if m} == {}
