"""Shared simulated records: each scenario's demonstrations are simulated once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from knoxel.scenario import load_scenario
from knoxel.sim import SimParams, simulate_demonstrations

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="session")
def exp1():
    return load_scenario(SCENARIOS / "experiment1.yaml")


@pytest.fixture(scope="session")
def exp2():
    return load_scenario(SCENARIOS / "experiment2.yaml")


@pytest.fixture(scope="session")
def record1(exp1):
    return simulate_demonstrations(exp1, SimParams())


@pytest.fixture(scope="session")
def record2(exp2):
    return simulate_demonstrations(exp2, SimParams())
