"""Real planners on the paper's scenes and on special cases; every plan is validated by solve()."""

from __future__ import annotations

from collections import Counter

import pytest
from unified_planning.engines import PlanGenerationResultStatus as Status

from knoxel.planning.errors import PlanningError
from knoxel.planning.params import PlanningParams
from knoxel.planning.planners import SEARCH_OUT_OF_TIME, _run, solve
from knoxel.planning.task import build_task
from knoxel.schemas.planning import Plan
from tests.planning.scenes import (BLUE, EXP1_CONCEPTS, EXP2_CONCEPTS, GREEN, RED, TWO_DESKS, block, concepts,
                                   desk_origins, replay, reproduction_scene, scenario, scene_of, sorting_scene)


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
    # the default planner with time enough to finish on any machine: no fallback by speed
    default = PlanningParams(optimal_budget=120, timeout=120)
    return solve(exp1_task, default), solve(exp2_task, default)


@pytest.mark.slow  # the optimal planner on experiment 2's whole task: 20 s
def test_default_planner_is_optimal_on_both_paper_scenes(default_plans, exp1_task, exp2_task):
    p1, p2 = default_plans
    assert set(p1.planner) == set(p2.planner) == {"symk"} and p1.optimal.all() and p2.optimal.all()
    # the optimum by another optimal planner (A*/LM-cut), with no fallback: with one, a
    # satisficing plan of the same cost could stand in for the proof (experiment 2 takes
    # A*/LM-cut ~20 s at load 7, hence the generous limit)
    opt = PlanningParams(planner="fast-downward-opt", fallback="none", timeout=600)
    o1, o2 = solve(exp1_task, opt), solve(exp2_task, opt)
    assert set(o1.planner) == set(o2.planner) == {"fast-downward-opt"} and o1.optimal.all() and o2.optimal.all()
    assert p1.cost.sum() == o1.cost.sum() == 26
    assert p2.cost.sum() == o2.cost.sum() == 136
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
        # limits far above the ~1 s each run takes: the diagnosis must decide, not time out
        solve(task, PlanningParams(planner="fast-downward", timeout=120, diagnosis_timeout=120))
    assert err.value.concepts == [0, 1] and "not all together" in str(err.value)


def test_timeout_raises_planning_error(exp2_task):
    # 1 ms: no planner process even starts in that time, on any machine; the diagnosis is
    # undecided for each concept alone, so both are named
    with pytest.raises(PlanningError, match="timed out") as err:
        solve(exp2_task, PlanningParams(planner="fast-downward-opt", timeout=0.001, diagnosis_timeout=0.001,
                                        fallback="none"))
    assert err.value.concepts == [0, 1] and "undecided" in err.value.message


def test_every_planner_of_the_chain_timing_out_is_one_error(exp2_task):
    with pytest.raises(PlanningError) as err:
        solve(exp2_task, PlanningParams(timeout=0.001, diagnosis_timeout=0.001))
    msg = err.value.message
    assert "symk timed out after 0.001 s" in msg and "fast-downward timed out after 0.001 s on the committed goal" in msg
    assert err.value.concepts == [0, 1]


def _sorted_into_pallets(task, plan):
    """Each pallet full, of the right shape only, by replaying the plan (not by the planner's validator)."""
    facts = replay(plan, set(task.state.relations))
    things = {t.name: t for t in task.state.things}
    for pallet, shape in (("bright_pallet", "cube"), ("dark_pallet", "cylinder")):
        p = next(t for t in task.state.things if t.properties.get("instance_of") == pallet)
        inside = [x for r, x, y in facts if r == "in" and y == p.name]
        assert len(inside) == p.capacity and all(things[x].properties["shape"] == shape for x in inside), (pallet, inside)


def test_optimal_planner_out_of_budget_falls_back_to_a_validated_plan_not_marked_optimal(exp2_task):
    # budget 0: the optimal planner cannot finish within it, whatever the machine
    plan = Plan.validate(solve(exp2_task, PlanningParams(optimal_budget=0, timeout=120)))
    assert set(plan.planner) == {"fast-downward"} and not plan.optimal.any()
    _exp2_final(exp2_task, plan)
    assert plan.cost.sum() >= 136  # the optimum of this scene (test above)


def test_fallback_stacks_experiment1_by_the_committed_goal(exp1_task):
    # F3 with a chain (yellow on green, red on yellow): the committed goal keeps the chain
    plan = Plan.validate(solve(exp1_task, PlanningParams(optimal_budget=0, timeout=120)))
    assert set(plan.planner) == {"fast-downward"} and not plan.optimal.any()
    _exp1_final(exp1_task, plan)


def test_fallback_plans_a_scene_with_many_objects_over_four_desks():
    # 12 cubes and 12 cylinders over four desks, two pallets of 6 on the first: formula 4
    scene, origins = sorting_scene(24, 4)
    task = build_task(scene, concepts(*EXP2_CONCEPTS), "desk1", desk_origins=origins)
    assert list(task.goals_table.formula) == ["F4", "F4"]
    plan = Plan.validate(solve(task, PlanningParams(optimal_budget=0, timeout=120)))
    assert not plan.optimal.any()
    _sorted_into_pallets(task, plan)


@pytest.fixture(scope="module")
def eighty_task():
    """80 cubes and cylinders over 8 desks, two pallets of 20 on desk1: the issue-13 scale."""
    scene, origins = sorting_scene(80, 8)
    return build_task(scene, concepts(*EXP2_CONCEPTS), "desk1", desk_origins=origins)


def test_the_default_chain_gives_eighty_objects_a_validated_plan_not_marked_optimal(eighty_task):
    # the default parameters: the task is above the size limit, so SymK is not even tried and
    # nothing here depends on how fast the machine is
    plan = Plan.validate(solve(eighty_task))
    assert set(plan.planner) == {"fast-downward"} and not plan.optimal.any()
    _sorted_into_pallets(eighty_task, plan)
    # a pick and a place per object put away (40), a round trip per object fetched from
    # another desk: desk1 holds 5 cubes and 5 cylinders, so 30 are fetched
    move, handle = PlanningParams().costs.move, PlanningParams().costs.pick + PlanningParams().costs.place
    assert plan.cost.sum() >= 40 * handle + 30 * 2 * move


def test_a_skipped_optimal_planner_is_named_with_the_size_that_ruled_it_out(eighty_task):
    # the fallback given 1 ms (no planner process starts in that time): the error says SymK was
    # not run because of the task's size, not that it timed out
    with pytest.raises(PlanningError) as err:
        solve(eighty_task, PlanningParams(timeout=0.001, diagnosis_timeout=0.001))
    msg = err.value.message
    assert "symk not run (" in msg and "ground actions > optimal_size_limit 1000)" in msg
    assert "symk timed out" not in msg and "fast-downward timed out after 0.001 s on the committed goal" in msg


def test_symk_stops_at_its_cpu_budget_and_the_chain_hands_over():
    # 40 objects over 4 desks: SymK found no plan for 20 objects within 40 s (docs/benchmarks.md),
    # so one CPU second of search is out of reach on any machine; the size limit is lifted so
    # that SymK is tried at all
    scene, origins = sorting_scene(40, 4)
    task = build_task(scene, concepts(*EXP2_CONCEPTS), "desk1", desk_origins=origins)
    attempt = _run(task, "symk", 120, cpu_budget=1)
    assert attempt.status == Status.TIMEOUT and attempt.plan is None and SEARCH_OUT_OF_TIME in attempt.log
    plan = Plan.validate(solve(task, PlanningParams(optimal_size_limit=10 ** 6, optimal_budget=1, timeout=120)))
    assert set(plan.planner) == {"fast-downward"} and not plan.optimal.any()
    _sorted_into_pallets(task, plan)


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
    # no fallback: SymK's plan whatever the machine's speed (with one, a slow SymK would hand over)
    for planner in ("symk", "enhsp"):
        plan = solve(task, PlanningParams(planner=planner, fallback="none", timeout=120))
        facts = replay(plan, set(task.state.relations))
        reds = [t.name for t in task.state.things if t.name.startswith("r")]
        for r in reds:  # every red block is on or under another red block
            assert any(rel == "on" and r in (x, y) and {x, y} <= set(reds) for rel, x, y in facts), (planner, r)
    # one stack per desk: two picks, two places, one move
    assert solve(task, PlanningParams(fallback="none", timeout=120)).cost.sum() == 14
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
