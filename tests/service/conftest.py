"""The sweeps the service tests share: experiment1, seeds 1..2, once sequentially and once on Dask.

A full experiment1 run takes 15-40 s here, so each sweep is made once per session and the
tests that only need runs to exist (failures, serving) work on copies of its data dir, where
every stage is served from the store's cache.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from subprocess import CompletedProcess

import pandas as pd
import pytest

from knoxel.store import Store
from tests.conftest import SCENARIOS, knoxel_cli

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


@pytest.fixture(scope="session")
def sequential_sweep(tmp_path_factory, prefect_server) -> SweepRun:
    return run_sweep(tmp_path_factory.mktemp("sweep") / "sequential")


@pytest.fixture(scope="session")
def dask_sweep(tmp_path_factory, prefect_server) -> SweepRun:
    return run_sweep(tmp_path_factory.mktemp("sweep") / "dask", "--runner", "dask")
