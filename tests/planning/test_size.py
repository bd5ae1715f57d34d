"""The size rule: ground actions counted from the state against Fast Downward's own grounder,
and which planner the default chain runs first (a pure decision, never the machine's speed)."""

from __future__ import annotations

import pytest
import unified_planning.shortcuts as ups
from unified_planning.engines import CompilationKind

from knoxel.planning.params import PlanningParams
from knoxel.planning.planners import first_planner
from knoxel.planning.size import ground_actions
from knoxel.planning.task import build_task
from tests.planning.scenes import TWO_DESKS, concepts, sorting_scene, stacked_scene


def _grounded_by_fast_downward(task) -> int:
    """The ground actions Fast Downward's translator keeps (relaxed reachability) for the
    counting form SymK is handed."""
    problem, _ = task.variant(False, True)
    with ups.Compiler(name="fast-downward-reachability-grounder") as grounder:
        return len(grounder.compile(problem, CompilationKind.GROUNDING).problem.actions)


STACKED_CONCEPTS = [
    (({"color": "red"}, {"color": "yellow"}, "on"),),  # on: formed and broken
    (({"color": "red"}, {"instance_of": "bright_pallet"}, "in"),),  # in formed, on only broken
    (({"color": "green"}, {"place": [0.3, 0.2]}, "at"),),  # named places; on and in only broken
]


@pytest.mark.parametrize("rows", STACKED_CONCEPTS, ids=["on", "in", "at"])
def test_ground_actions_are_those_fast_downward_keeps_on_a_stacked_scene(rows):
    # a tower of three, a block in a pallet, a block on another desk: every relation initially
    task = build_task(stacked_scene(), concepts(*rows), "desk1", desk_origins=TWO_DESKS)
    assert {r for r, _, _ in task.state.relations} == {"on", "in"}
    assert ground_actions(task) == _grounded_by_fast_downward(task)


def test_ground_actions_are_those_fast_downward_keeps_on_the_paper_scenes(exp1_task, exp2_task):
    assert ground_actions(exp1_task) == _grounded_by_fast_downward(exp1_task)
    assert ground_actions(exp2_task) == _grounded_by_fast_downward(exp2_task)


def test_ground_actions_of_a_sorting_scene_follow_its_sizes():
    scene, origins = sorting_scene(12, 3)
    rows = (({"shape": "cube"}, {"instance_of": "bright_pallet"}, "in"),
            ({"shape": "cylinder"}, {"instance_of": "dark_pallet"}, "in"))
    task = build_task(scene, concepts(*rows), "desk1", desk_origins=origins)
    assert ground_actions(task) == _grounded_by_fast_downward(task)
    # move: 3 x 2; pick and place-on-desk: 12 blocks x 3 desks each; place-in: 12 x (3 + 3) steps
    assert ground_actions(task) == 6 + 2 * 36 + 12 * 6


def test_size_rule_keeps_symk_for_the_paper_scenes(exp1_task, exp2_task):
    assert first_planner(exp1_task) == first_planner(exp2_task) == "symk"


def test_size_rule_picks_the_fallback_for_eighty_objects_over_eight_desks():
    scene, origins = sorting_scene(80, 8)
    rows = (({"shape": "cube"}, {"instance_of": "bright_pallet"}, "in"),
            ({"shape": "cylinder"}, {"instance_of": "dark_pallet"}, "in"))
    task = build_task(scene, concepts(*rows), "desk1", desk_origins=origins)
    assert first_planner(task) == "fast-downward"
    # the rule is the limit, nothing else: raised above the task's size, SymK is tried again
    assert first_planner(task, PlanningParams(optimal_size_limit=10 ** 6)) == "symk"
    # without a fallback the optimal planner is all there is, whatever the size
    assert first_planner(task, PlanningParams(fallback="none")) == "symk"


def test_budget_zero_picks_the_fallback_whatever_the_size(exp1_task):
    assert first_planner(exp1_task, PlanningParams(optimal_budget=0)) == "fast-downward"
    assert first_planner(exp1_task, PlanningParams(planner="fast-downward")) == "fast-downward"

