"""Real planners on the paper's scenes and on special cases; every plan is validated by solve()."""

from __future__ import annotations

from collections import Counter

import pytest

from knoxel.planning.errors import PlanningError
from knoxel.planning.params import PlanningParams
from knoxel.planning.planners import solve
from knoxel.planning.task import build_task
from knoxel.schemas.planning import Plan
from tests.planning.scenes import (BLUE, EXP1_CONCEPTS, GREEN, RED, TWO_DESKS, block, concepts, desk_origins,
                                   replay, reproduction_scene, scenario, scene_of)


def _exp1_final(task, plan):
    facts = replay(plan, set(task.state.relations))
    assert ("on", "yellow_prism_r", "green_prism_r") in facts
    assert ("on", "red_prism_r", "yellow_prism_r") in facts


def _exp2_final(task, plan):
    facts = replay(plan, set(task.state.relations))
    shapes = {t.name: t.properties["shape"] for t in task.state.things}
    held = {p: Counter(shapes[x] for r, x, y in facts if r == "in" and y == p) for p in ("bright_pallet_a", "dark_pallet_b")}
    assert held == {"bright_pallet_a": Counter(cube=4), "dark_pallet_b": Counter(cylinder=4)}
    assert (plan["action"] == "place-in").sum() == 8


@pytest.mark.parametrize("planner", ["fast-downward", "enhsp"])
def test_fast_downward_and_enhsp_solve_both_paper_scenes(planner, exp1_task, exp2_task):
    params = PlanningParams(planner=planner, timeout=60)
    p1 = Plan.validate(solve(exp1_task, params))
    _exp1_final(exp1_task, p1)
    p2 = Plan.validate(solve(exp2_task, params))
    _exp2_final(exp2_task, p2)
    assert set(p1.planner) == {planner} and p1.planning_time.nunique() == 1


@pytest.fixture(scope="module")
def default_plans(exp1_task, exp2_task):
    default = PlanningParams()
    return solve(exp1_task, default), solve(exp2_task, default)


def test_default_planner_is_optimal_on_both_paper_scenes(default_plans, exp1_task, exp2_task):
    p1, p2 = default_plans
    opt = PlanningParams(planner="fast-downward-opt", timeout=90)
    assert p1.cost.sum() == solve(exp1_task, opt).cost.sum() == 26
    assert p2.cost.sum() == solve(exp2_task, opt).cost.sum() == 136
    # moving costs more than handling, so the optimal plans move as little as possible
    assert (p1.action == "move").sum() == 2  # fetch the green prism to desk2 and stack there


def test_experiment2_fills_each_pallet_with_four_of_the_right_shape(default_plans, exp2_task):
    _exp2_final(exp2_task, default_plans[1])


def test_unsolvable_concept_is_named():
    sc = scenario("experiment1")
    scene = reproduction_scene(sc)
    rows = (*EXP1_CONCEPTS, ({"color": "red"}, {"color": "purple"}, "on"))
    task = build_task(scene, concepts(*rows), "desk2", desk_origins=desk_origins(sc))
    assert list(task.goals_table.formula) == ["F3", "F3", "F3"]
    assert "(color ?y purple)" in task.problem_pddl
    with pytest.raises(PlanningError) as err:
        solve(task)
    assert err.value.concepts == [2] and "concept(s) 2" in str(err.value)


def test_jointly_unsolvable_concepts_are_named_together():
    # one red prism cannot be on the green one and on the blue one: each alone is fine
    sc = scenario("experiment1")
    rows = (({"color": "red"}, {"color": "green"}, "on"), ({"color": "red"}, {"color": "blue"}, "on"))
    task = build_task(reproduction_scene(sc), concepts(*rows), "desk2", desk_origins=desk_origins(sc))
    with pytest.raises(PlanningError) as err:
        solve(task, PlanningParams(planner="fast-downward", timeout=30))
    assert err.value.concepts == [0, 1] and "not all together" in str(err.value)


def test_timeout_raises_planning_error(exp2_task):
    with pytest.raises(PlanningError, match="timed out") as err:
        solve(exp2_task, PlanningParams(planner="fast-downward-opt", timeout=0.3, diagnosis_timeout=0.3))
    assert err.value.concepts == [0, 1]


def _reds(n_per_desk: int):
    rows = [block("g1", "desk1", 0.3, 0.2, GREEN)]
    for d, (desk, x0) in enumerate((("desk1", 0.0), ("desk2", 2.5))):
        rows += [block(f"r{d}{i}", desk, x0 - 0.3 + 0.1 * i, 0.0, RED) for i in range(n_per_desk)]
    return scene_of(rows)


def test_indistinguishable_source_and_target_read_the_relation_symmetrically():
    task = build_task(_reds(2), concepts(({"color": "red"}, {"color": "red"}, "on")), "desk1", desk_origins=TWO_DESKS)
    goal = task.goals[0]
    assert goal.symmetric and goal.formula == "F3"
    assert "(or (on ?x ?y) (on ?y ?x))" in task.goals_table.goal_pddl[0]
    for planner in ("symk", "enhsp"):
        plan = solve(task, PlanningParams(planner=planner))
        facts = replay(plan, set(task.state.relations))
        reds = [t.name for t in task.state.things if t.name.startswith("r")]
        for r in reds:  # every red block is on or under another red block
            assert any(rel == "on" and r in (x, y) and {x, y} <= set(reds) for rel, x, y in facts), (planner, r)
    assert solve(task).cost.sum() == 14  # one stack per desk: two picks, two places, one move
    # a single red block has no other red block to pair with
    one = scene_of([block("r", "desk1", 0, 0, RED), block("b", "desk1", 0.2, 0, BLUE)])
    lone = build_task(one, concepts(({"color": "red"}, {"color": "red"}, "on")), "desk1", desk_origins=TWO_DESKS)
    with pytest.raises(PlanningError) as err:
        solve(lone)
    assert err.value.concepts == [0]


def test_absolute_position_concept_uses_named_places():
    rows = (({"color": "green"}, {"place": [0.3, 0.2]}, "at"), ({"color": "red"}, {"color": "green"}, "on"))
    task = build_task(_reds(1), concepts(*rows), "desk2", desk_origins=TWO_DESKS)
    assert list(task.goals_table.formula) == ["F3", "F4"]  # two red blocks, one green block
    assert "(named ?y place_x300_y200)" in task.goals_table.goal_pddl[0]
    plan = solve(task, PlanningParams(planner="fast-downward"))
    facts = replay(plan, set(task.state.relations))
    assert ("at", "g1", "desk1_place_x300_y200") in facts or ("at", "g1", "desk2_place_x300_y200") in facts
    assert sum(1 for r, x, y in facts if r == "on" and y == "g1" and x.startswith("r")) == 1
