"""Fixtures of the planning tests: the paper's two reproduction tasks, built once per session."""

from __future__ import annotations

import pytest

from knoxel.planning.task import build_task
from knoxel.schemas.objects import Scene
from tests.planning.scenes import EXP1_CONCEPTS, EXP2_CONCEPTS, concepts, desk_origins, reproduction_scene, scenario


def _task(name: str, rows):
    sc = scenario(name)
    scene = Scene.validate(reproduction_scene(sc))
    return build_task(scene, concepts(*rows), sc.reproduction.robot.desk, desk_origins=desk_origins(sc))


@pytest.fixture(scope="session")
def exp1_task():
    return _task("experiment1", EXP1_CONCEPTS)


@pytest.fixture(scope="session")
def exp2_task():
    return _task("experiment2", EXP2_CONCEPTS)
