"""The sweeps the service tests share: experiment1, seeds 1..2, once sequentially and once on Dask.

A full experiment1 run takes 15-40 s here, so each sweep is made once per session and the
tests that only need runs to exist (failures, serving) work on copies of its data dir, where
every stage is served from the store's cache.
"""

from __future__ import annotations

import pytest

from tests.service.sweeps import SweepRun, run_sweep


@pytest.fixture(scope="session")
def sequential_sweep(tmp_path_factory, prefect_server) -> SweepRun:
    return run_sweep(tmp_path_factory.mktemp("sweep") / "sequential")


@pytest.fixture(scope="session")
def dask_sweep(tmp_path_factory, prefect_server) -> SweepRun:
    return run_sweep(tmp_path_factory.mktemp("sweep") / "dask", "--runner", "dask")
