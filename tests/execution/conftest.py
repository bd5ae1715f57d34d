"""Fixtures of the executor tests: the paper's two scenarios."""

from __future__ import annotations

import pytest

from knoxel.scenario import Scenario, load_scenario
from tests.execution.plans import SCENARIOS


@pytest.fixture(scope="session")
def exp1() -> Scenario:
    return load_scenario(SCENARIOS / "experiment1.yaml")


@pytest.fixture(scope="session")
def exp2() -> Scenario:
    return load_scenario(SCENARIOS / "experiment2.yaml")
