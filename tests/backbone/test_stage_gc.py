"""A stage runs with the objects made before it frozen for the garbage collector, and only then.

Freezing is what keeps the collector's full passes from walking every module and model of
the process while the simulator runs; it must end with the stage, or cyclic garbage from
before the stage would never be freed (``knoxel._gc.older_objects_frozen``)."""

from __future__ import annotations

import gc
import weakref

import pytest

from knoxel.tasks import RunSpec
from knoxel.tasks._stage import Stage, execute_stage
from tests.support import SCENARIOS


class _Node:
    pass


@pytest.fixture
def spec(tmp_path) -> RunSpec:
    return RunSpec(scenario_path=str(SCENARIOS / "experiment1.yaml"), data_dir=str(tmp_path / "data"))


def _cycle_from_before():
    a, b = _Node(), _Node()
    a.other, b.other = b, a
    return a, weakref.ref(a)


@pytest.mark.parametrize("fails", [False, True], ids=["completes", "fails"])
def test_a_stage_runs_with_older_objects_frozen_and_they_are_freed_after(spec, fails):
    assert gc.get_freeze_count() == 0
    holder = {}
    holder["node"], dead = _cycle_from_before()
    seen = {}

    def run(ctx):
        seen["frozen"] = gc.get_freeze_count()
        del holder["node"]  # the cycle is garbage now, but frozen
        gc.collect()
        seen["alive_while_frozen"] = dead() is not None
        if fails:
            raise RuntimeError("the stage failed")
        return {}

    stage = Stage(name="scene", inputs=(), outputs=(), params=lambda s: {}, run=run, reads_scenario=True)
    if fails:
        with pytest.raises(RuntimeError, match="the stage failed"):
            execute_stage(stage, spec, {})
    else:
        execute_stage(stage, spec, {})
    assert seen["frozen"] > 1000  # the interpreter's, pytest's and knoxel's objects
    assert seen["alive_while_frozen"]
    assert gc.get_freeze_count() == 0
    gc.collect()
    assert dead() is None
