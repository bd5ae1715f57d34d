"""The sweeps the service tests share, and how to run one.

The session's two sweeps (``SHARED`` over ``SHARED_SEEDS``, once sequentially and once on Dask)
are also issue 21's comparison of a Dask sweep with a sequential one, which asks for at least
two scenarios times three seeds; the tests that sweep again on a copy of their data dir sweep
``EXPERIMENT1`` over ``SEEDS``, a part of it, so that every stage comes from the cache.
"""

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
SHARED = (EXPERIMENT1, SCENARIOS / "place.yaml")
SHARED_SEEDS = "1..3"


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


def run_sweep(data: Path, *args: str, scenarios=(EXPERIMENT1,), seeds: str = SEEDS, timeout: float = 600) -> SweepRun:
    started = time.time()
    proc = knoxel_cli("sweep", *scenarios, "--seeds", seeds, "--data", data, *args, timeout=timeout)
    return SweepRun(data, proc, time.time() - started, started)


def run_shared_sweep(data: Path, *args: str) -> SweepRun:
    """One of the session's two sweeps (a guard of an hour: they took 15 and 30+ min at load 35-45)."""
    return run_sweep(data, *args, scenarios=SHARED, seeds=SHARED_SEEDS, timeout=3600)
