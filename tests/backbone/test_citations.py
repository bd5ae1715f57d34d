"""Nothing in the package or its docs cites a file the repository does not hold."""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# Files that lived beside the first checkout, never in the repository.
OUTSIDE = ("../shared", "DESIGN.md", "SCENARIOS.md")
SCANNED = ("knoxel", "tasks", "flows", "schemas", "docs", "scenarios", "examples", "README.md", "catalog.yaml")


def _texts() -> dict[Path, str]:
    out: dict[Path, str] = {}
    for top in SCANNED:
        base = ROOT / top
        paths = [base] if base.is_file() else [Path(d) / f for d, ds, fs in os.walk(base, followlinks=True)
                                                 if "__pycache__" not in d for f in fs]
        for p in paths:
            try:
                out.setdefault(p.resolve(), p.read_text(encoding="utf-8"))
            except (UnicodeDecodeError, OSError):
                continue  # images and other binaries cite nothing
    return out


def test_no_file_cites_a_file_outside_the_repository():
    texts = _texts()
    assert any(p.name == "keyframes.py" for p in texts) and any(p.suffix == ".md" for p in texts)
    cited = [f"{p.relative_to(ROOT) if p.is_relative_to(ROOT) else p}: {name}"
             for p, text in texts.items() for name in OUTSIDE if name in text]
    assert not cited, "cites a file outside the repository: " + "; ".join(sorted(cited))


def test_every_design_page_a_module_links_to_exists():
    linked = {}
    for p, text in _texts().items():
        if p.suffix == ".py":
            for page in re.findall(r"docs/design/[\w.-]+\.md", text):
                linked.setdefault(page, p)
    assert len(set(linked)) >= 5, f"the method essays are linked from their modules: {sorted(linked)}"
    missing = {page: str(p) for page, p in linked.items() if not (ROOT / page).is_file()}
    assert not missing, f"modules link to design pages that do not exist: {missing}"
