"""The sweep the service tests share: experiment1 over seeds 1..2, and how to run one."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from subprocess import CompletedProcess

import pandas as pd

from knoxel.store import Store
from tests.support import SCENARIOS, knoxel_cli

EXPERIMENT1 = SCENARIOS / "experiment1.yaml"
SEEDS = "1..2"


@dataclass
class SweepRun:
    data: Path
    proc: CompletedProcess
    seconds: float
    started: float = 0.0

    @property
    def table(self) -> pd.DataFrame:
        store = Store(self.data)
        return store.load(store.latest("sweep"))

    @property
    def manifest(self) -> dict:
        store = Store(self.data)
        return store.manifest(store.latest("sweep"))


def run_sweep(data: Path, *args: str) -> SweepRun:
    started = time.time()
    proc = knoxel_cli("sweep", EXPERIMENT1, "--seeds", SEEDS, "--data", data, *args, timeout=600)
    return SweepRun(data, proc, time.time() - started, started)
