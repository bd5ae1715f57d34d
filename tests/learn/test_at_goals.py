"""``at`` goals: places are slots (two objects never planned onto one spot) and the
demonstrated height is kept; real planners through unified-planning, validated plans."""

from __future__ import annotations

import math

import pytest

from knoxel.planning.errors import PlanningError
from knoxel.planning.goals import parse_concept, place_slots
from knoxel.planning.params import PlanningParams
from knoxel.planning.planners import solve
from knoxel.planning.task import build_task
from tests.planning.scenes import BLUE, RED, TWO_DESKS, block, concepts, replay, scene_of

ONE_DESK = {"desk1": (0.0, 0.0)}


def _scene():
    return scene_of([block("r1", "desk1", -0.2, 0.1, RED), block("b1", "desk1", 0.2, -0.1, BLUE)])


def test_places_two_millimetres_apart_are_one_slot():
    rows = (({"color": "red"}, {"place": [-0.200, 0.100], "height": 0.0}, "at"),
            ({"color": "blue"}, {"place": [-0.202, 0.100], "height": 0.0}, "at"))
    slots = place_slots(concepts(*rows))
    assert set(slots.values()) == {(-0.2, 0.1)}
    targets = {parse_concept(r, slots)[3]["place"] for r in concepts(*rows).to_dict("records")}
    assert len(targets) == 1


def test_places_far_apart_stay_two_slots():
    rows = (({"color": "red"}, {"place": [-0.20, 0.10]}, "at"), ({"color": "blue"}, {"place": [0.10, 0.10]}, "at"))
    assert sorted(place_slots(concepts(*rows)).values()) == [(-0.2, 0.1), (0.1, 0.1)]


def test_two_objects_are_never_planned_onto_one_spot():
    """Two concepts whose places are 2 mm apart on one desk: one slot holds one object, so
    the planner reports the pair as not solvable together instead of a plan that puts a red
    and a blue block 2 mm apart."""
    rows = (({"color": "red"}, {"place": [-0.100, 0.150], "height": 0.0}, "at"),
            ({"color": "blue"}, {"place": [-0.102, 0.150], "height": 0.0}, "at"))
    task = build_task(_scene(), concepts(*rows), "desk1", desk_origins=ONE_DESK)
    assert [t.name for t in task.state.things if t.kind == "place"] == ["desk1_place_xm100_y150"]
    with pytest.raises(PlanningError):
        solve(task, PlanningParams(planner="fast-downward", timeout=30))


def test_separate_places_are_both_reached():
    rows = (({"color": "red"}, {"place": [-0.10, 0.15]}, "at"), ({"color": "blue"}, {"place": [0.15, 0.15]}, "at"))
    task = build_task(_scene(), concepts(*rows), "desk1", desk_origins=ONE_DESK)
    plan = solve(task, PlanningParams(planner="fast-downward"))
    facts = replay(plan, set(task.state.relations))
    assert {("at", "r1", "desk1_place_xm100_y150"), ("at", "b1", "desk1_place_x150_y150")} <= facts


def test_an_at_goal_keeps_the_demonstrated_height():
    """A place is on the desk top: a concept demonstrated standing there is planned; one
    demonstrated higher up (a stacked object) is refused loudly rather than planned onto the
    desk top, which would lose its height."""
    ok = concepts(({"color": "red"}, {"place": [0.1, 0.1], "height": 0.004}, "at"))
    assert parse_concept(ok.to_dict("records")[0])[3] == {"place": "place_x100_y100"}
    high = concepts(({"color": "red"}, {"place": [0.1, 0.1], "height": 0.05}, "at"))
    with pytest.raises(ValueError, match="above the desk top"):
        build_task(_scene(), high, "desk1", desk_origins=ONE_DESK)
