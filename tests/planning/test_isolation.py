"""Planners run side by side from one working folder, and each plans its own problem (issue 21).

The Fast Downward and SymK drivers write their translated task to ``output.sas`` in their working
folder; started at once from one folder, a planner read another's task (a sweep on Dask proved a
solvable goal UNSOLVABLE_PROVEN). Here eight different problems are planned at once by every
planner of the portfolio, in processes of their own started from one folder, as ``knoxel demo``
and a Dask sweep do; each plan is checked against its own problem by unified-planning's
validator and by replaying its on-facts, neither of which is the code under test.
"""

from __future__ import annotations

import multiprocessing
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor

import pandas as pd
import pytest
import unified_planning.shortcuts as ups
from unified_planning.engines import ValidationResultStatus
from unified_planning.plans import ActionInstance, SequentialPlan

from knoxel.planning.params import PlanningParams
from knoxel.planning.planners import PLANNERS, solve
from knoxel.planning.task import build_task
from tests.planning.scenes import BLUE, GREEN, RED, TWO_DESKS, YELLOW, block, concepts, replay, scene_of

PROBLEMS = 8
CONCEPTS = (({"color": "yellow"}, {"color": "green"}, "on"), ({"color": "red"}, {"color": "yellow"}, "on"))


def _task(k: int):
    """Problem k: a green, a yellow and (k >= 4) a red block to stack, k % 4 blue ones beside,
    spread over two desks, every object named after its problem: no two problems share a name,
    so a plan of another problem's task cannot pass for this one's."""
    colours = [("green", GREEN), ("yellow", YELLOW)] + ([("red", RED)] if k >= 4 else [])
    colours += [(f"blue{i}", BLUE) for i in range(k % 4)]
    rows = []
    for i, (name, rgb) in enumerate(colours):
        desk = ("desk1", "desk2")[(i + k) % 2]
        x = (0.0, 2.5)[(i + k) % 2] - 0.3 + 0.12 * (i // 2)
        rows.append(block(f"p{k}_{name}", desk, x, 0.1 * (k % 3), rgb))
    wanted = CONCEPTS if k >= 4 else CONCEPTS[:1]
    return build_task(scene_of(rows), concepts(*wanted), ("desk1", "desk2")[k % 2], desk_origins=TWO_DESKS,
                      name=f"p{k}")


def _plan(job: tuple[int, str]) -> pd.DataFrame:
    k, planner = job
    return solve(_task(k), PlanningParams(planner=planner, fallback="none", timeout=120))


def _check(k: int, plan: pd.DataFrame) -> None:
    """The plan is valid for problem k (UP's validator) and reaches its goal (a replay of it)."""
    task = _task(k)
    p = task.problem
    steps = SequentialPlan([ActionInstance(p.action(a), [p.object(o) for o in args])
                            for a, args in zip(plan["action"], plan["arguments"])])
    with ups.PlanValidator(name="sequential_plan_validator") as validator:
        assert validator.validate(p, steps).status == ValidationResultStatus.VALID, (k, plan)
    facts = replay(plan, set(task.state.relations))
    assert ("on", f"p{k}_yellow", f"p{k}_green") in facts
    assert k < 4 or ("on", f"p{k}_red", f"p{k}_yellow") in facts


@pytest.mark.slow  # eight real planner processes at once
def test_eight_problems_at_once_from_one_folder_each_get_their_own_plan(tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    # the same planner on eight problems at once, then the next planner: every planner of the
    # portfolio runs beside others that write the same file names
    jobs = [(k, planner) for planner in sorted(PLANNERS) for k in range(PROBLEMS)]
    with ProcessPoolExecutor(max_workers=PROBLEMS, mp_context=multiprocessing.get_context("fork")) as pool:
        plans = list(pool.map(_plan, jobs))
    for (k, planner), plan in zip(jobs, plans):
        assert set(plan["planner"]) == {planner}
        _check(k, plan)
    assert sorted(os.listdir(work)) == []  # nothing was written into the working folder


@pytest.mark.parametrize("planner", sorted(PLANNERS))
def test_a_planner_writes_nothing_in_the_working_folder_and_removes_its_own(planner, tmp_path, monkeypatch):
    """An ``output.sas`` in the working folder is neither read nor written, and the planner's own
    temporary folder is gone afterwards."""
    work, temp = tmp_path / "work", tmp_path / "temp"
    (work / "output.sas").mkdir(parents=True)  # a planner that writes its task here fails
    temp.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    plan = solve(_task(5), PlanningParams(planner=planner, fallback="none", timeout=120))
    _check(5, plan)
    assert sorted(os.listdir(work)) == ["output.sas"] and os.listdir(work / "output.sas") == []
    assert os.listdir(temp) == []
