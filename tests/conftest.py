"""Shared fixtures: the project's scenarios, and Prefect on its temporary server per session."""

from pathlib import Path

import pytest

import knoxel.prefect_env  # noqa: F401  (before anything imports Prefect)

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    return SCENARIOS


@pytest.fixture(scope="session")
def prefect_server():
    """One temporary Prefect server for the whole test session (starting one takes seconds)."""
    from prefect.testing.utilities import prefect_test_harness

    with prefect_test_harness(server_startup_timeout=120):
        yield
