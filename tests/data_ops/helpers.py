"""Shared pieces of the data-ops tests: the shipped example recording and tree snapshots."""

from __future__ import annotations

from pathlib import Path

from tests.support import ROOT

EXAMPLE = ROOT / "examples" / "recording"
FRAMES = EXAMPLE / "frames.csv"
OBJECTS = EXAMPLE / "objects.yaml"

# What experiment 1 must teach (scenarios/experiment1.yaml, expect.concepts).
EXPECTED = [
    {"source": {"color": "yellow"}, "target": {"color": "green"}, "relation": "on"},
    {"source": {"color": "red"}, "target": {"color": "yellow"}, "relation": "on"},
]


def tree(root: Path) -> dict[str, int]:
    """Every file under ``root`` with its size: a snapshot to compare before and after."""
    if not root.exists():
        return {}
    return {str(p.relative_to(root)): p.stat().st_size for p in sorted(root.rglob("*")) if p.is_file()}


def one_line_exit_2(r) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("knoxel: "), r.stderr
