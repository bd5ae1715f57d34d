"""The initial state from a perceived scene: colours from perceived RGB, relations from positions."""

from __future__ import annotations

import pytest

from knoxel.planning.problem import perceive_state
from tests.planning.scenes import GREEN, RED, TWO_DESKS, block, scene_of, stacked_scene

def test_relations_from_perceived_positions():
    state = perceive_state(stacked_scene(), "desk2", TWO_DESKS)
    assert state.relations == {("on", "b", "a"), ("on", "c", "b"), ("in", "d", "p")}
    assert state.amount("a") == 1 and state.amount("p") == 1 and state.amount("e") == 0
    assert state.thing("p").capacity == 4 and state.thing("a").capacity == 1


def test_colours_are_grounded_from_perceived_rgb():
    state = perceive_state(stacked_scene(), "desk2", TWO_DESKS)
    assert state.thing("c").properties["color"] == "red"  # orange is perceived as red (5.1)
    assert state.thing("b").properties["color"] == "yellow"
    assert state.thing("a").properties["shape"] == "cube"


def test_initial_facts_in_the_problem(exp1_task):
    from knoxel.planning.task import build_task
    from tests.planning.scenes import concepts

    task = build_task(stacked_scene(), concepts(({"color": "red"}, {"color": "blue"}, "on")), "desk2",
                      desk_origins=TWO_DESKS)
    text = task.problem_pddl
    for fact in ("(on b a)", "(on c b)", "(in d p)", "(= (amount p) 1)", "(= (capacity p) 4)",
                 "(clear c)", "(clear e)", "(on-desk a)", "(robot-at desk2)", "(color c red)"):
        assert fact in text, fact
    for absent in ("(clear a)", "(clear b)", "(clear d)", "(on-desk b)", "(on-desk d)"):
        assert absent not in text, absent


def test_named_place_is_occupied_from_position():
    scene = scene_of([block("g", "desk2", 2.5 + 0.10, 0.10 + 0.01, GREEN), block("r", "desk1", 0.1, 0.1, RED)])
    state = perceive_state(scene, "desk1", TWO_DESKS, places=[(0.10, 0.10)])
    assert ("at", "g", "desk2_place_x100_y100") in state.relations
    assert ("at", "r", "desk1_place_x100_y100") in state.relations
    far = scene_of([block("g", "desk2", 2.5 + 0.2, 0.1, GREEN)])
    assert not perceive_state(far, "desk1", TWO_DESKS, places=[(0.10, 0.10)]).relations


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="robot desk"):
        perceive_state(stacked_scene(), "desk9", TWO_DESKS)
    with pytest.raises(ValueError, match="desk_origins"):
        perceive_state(stacked_scene(), "desk1", None, places=[(0.1, 0.1)])
    with pytest.raises(ValueError, match="names of the PDDL model"):
        perceive_state(scene_of([block("clear", "desk1", 0, 0, RED)]), "desk1", TWO_DESKS)
