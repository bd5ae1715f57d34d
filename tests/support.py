"""What many test modules share: the project's paths, the real `knoxel` command, stage states.

A helper module rather than ``tests/conftest.py``: pytest loads a conftest itself, and a test
importing it as a module would get a second copy of its fixtures and state.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
BIN = Path(sys.executable).parent


def knoxel_cli(*args: str, cwd: Path | None = None, timeout: float = 900) -> subprocess.CompletedProcess:
    """Run the real `knoxel` console script."""
    return subprocess.run([str(BIN / "knoxel"), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=timeout)


def stage_states(stdout: str) -> dict[str, str]:
    """Each stage's state in the table a `knoxel run` prints."""
    states = {}
    for line in stdout.splitlines():
        cells = [c.strip() for c in line.strip("│ ").split("│")]
        if len(cells) >= 2 and cells[1] in ("Completed", "Cached", "Failed", "Skipped"):
            states[cells[0]] = cells[1]
    return states


class Runs:
    """`knoxel run` of each scenario, made the first time a test asks for it: one run per
    scenario file for every test that needs it (a session fixture, ``scenario_runs``).

    The data dirs are shared: a test that changes one (a rerun, other parameters, a damaged
    file) works on a copy (``shutil.copytree``), where every stage is served from the cache.
    """

    def __init__(self, root: Path) -> None:
        self.root = root
        self._made: dict[Path, tuple[Path, subprocess.CompletedProcess]] = {}

    def __getitem__(self, scenario: str | Path) -> tuple[Path, subprocess.CompletedProcess]:
        """(data dir, the run's process) for a shipped scenario's name or a scenario file."""
        path = (SCENARIOS / f"{scenario}.yaml" if isinstance(scenario, str) else Path(scenario)).resolve()
        if path not in self._made:
            data = self.root / f"{len(self._made)}-{path.stem}"
            self._made[path] = (data, knoxel_cli("run", path, "--data", data))
        return self._made[path]
