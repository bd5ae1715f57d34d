"""Point 3 of issue 14: errors surface.

An expected failure has its own exception type (the planner's ``PlanningError``); anything
else is a bug and propagates. A missing or broken stage module stops ``knoxel``: one line
and a non-zero exit, the traceback under ``--debug``.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from knoxel.execution import ExecParams, execute_plan
from knoxel.planning.errors import PlanningError
from knoxel.scenario import load_scenario
from knoxel.sim import Body, build_reproduction
from tests.support import SCENARIOS
from tests.execution.plans import plan_table
from tests.guarantees.copies import copy_project, knoxel_in


def test_a_bug_in_the_replanner_propagates_and_no_plan_is_an_expected_end():
    exp1 = load_scenario(SCENARIOS / "experiment1.yaml")
    bad = plan_table([("place-on", ["yellow_prism_r", "red_prism_r", "desk2"])])  # holds nothing: not seen

    def buggy(scene, desk, holding):
        return scene.no_such_column  # an AttributeError: a programming error, not "no plan"

    def no_plan(scene, desk, holding):
        raise PlanningError([1], "the goal is false in every state")

    with build_reproduction(exp1) as world:
        with pytest.raises(AttributeError, match="no_such_column"):
            execute_plan(Body(world, world.robot), bad, buggy, ExecParams(), exp1.vision.sigma, 1)
    with build_reproduction(exp1) as world:
        result = execute_plan(Body(world, world.robot), bad, no_plan, ExecParams(), exp1.vision.sigma, 1)
    assert not result.completed and "replan failed: PlanningError" in result.failure


@pytest.fixture
def project_copy(tmp_path) -> Path:
    return copy_project(tmp_path)


def _knoxel(root: Path, *args: str) -> subprocess.CompletedProcess:
    return knoxel_in(root, *args, env={"PATH": "/usr/bin:/bin", "HOME": str(root)}, timeout=300)


@pytest.mark.parametrize("fault", ["missing", "broken"])
def test_a_missing_or_broken_stage_module_is_an_error(project_copy, fault):
    module = project_copy / "tasks" / "clusters.py"
    if fault == "missing":
        module.unlink()
    else:
        text = module.read_text()  # a learning stage's module declares its Stage; its code is in knoxel/learn/sealed
        assert "STAGE = Stage(" in text
        module.write_text(text.replace("STAGE = Stage(", "STAGE = Stage(:"))
    args = ("run", "scenarios/experiment1.yaml", "--data", str(project_copy / "data"), "--until", "simulate")
    quiet = _knoxel(project_copy, *args)
    assert quiet.returncode != 0
    lines = quiet.stderr.strip().splitlines()
    # the stages are the modules found in tasks/: a missing one is seen as the artifact it wrote
    # that another stage reads and none writes now; a broken one by its import error
    named = "reads clusters, which no stage writes" if fault == "missing" else "clusters.py"
    assert len(lines) == 1 and (named in lines[0] or "tasks.clusters" in lines[0]), quiet.stderr
    assert "Traceback" not in quiet.stderr
    assert not (project_copy / "data" / "true_poses.parquet").exists()  # nothing ran
    loud = _knoxel(project_copy, *args, "--debug")
    assert loud.returncode != 0 and "Traceback" in loud.stderr
    assert ("ValueError" if fault == "missing" else "SyntaxError") in loud.stderr
