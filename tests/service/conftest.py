"""The sweeps the service tests share: experiment1 and place, seeds 1..3, once sequentially and
once on Dask (``tests.service.sweeps``).

A full run takes 15-40 s here, so each sweep is made once per session and the tests that only
need runs to exist (failures, serving, the history) work on copies of its data dir, where
every stage is served from the store's cache.
"""

from __future__ import annotations

import pytest

from tests.service.sweeps import SweepRun, run_shared_sweep


@pytest.fixture(scope="session")
def sequential_sweep(tmp_path_factory, prefect_server) -> SweepRun:
    return run_shared_sweep(tmp_path_factory.mktemp("sweep") / "sequential")


@pytest.fixture(scope="session")
def dask_sweep(tmp_path_factory, prefect_server) -> SweepRun:
    return run_shared_sweep(tmp_path_factory.mktemp("sweep") / "dask", "--runner", "dask")
