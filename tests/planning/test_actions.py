"""The one table of PDDL actions: what the written domain holds and what the robot can run agree with it."""

from __future__ import annotations

import inspect

import pddl
import pytest
from pddl.logic.base import And, Not
from pddl.logic.predicates import Predicate

from knoxel.planning.actions import ACTIONS, BREAKING_ACTION, BY_NAME, FORMING_ACTION
from knoxel.planning.domain import build_model, domain_pddl
from knoxel.sim import Body


@pytest.fixture(scope="module")
def parsed(tmp_path_factory):
    """The numeric domain as the independent ``pddl`` package reads it: action -> (parameters, adds, deletes)."""
    path = tmp_path_factory.mktemp("actions") / "domain.pddl"
    path.write_text(domain_pddl())
    out = {}
    for a in pddl.parse_domain(path).actions:
        effects = a.effect.operands if isinstance(a.effect, And) else (a.effect,)
        adds = {(e.name, tuple(str(t) for t in e.terms)) for e in effects if isinstance(e, Predicate)}
        dels = {(e.argument.name, tuple(str(t) for t in e.argument.terms)) for e in effects
                if isinstance(e, Not) and isinstance(e.argument, Predicate)}
        out[a.name] = ([(str(p.name), sorted(p.type_tags)[0]) for p in a.parameters], adds, dels)
    return out


def test_every_entry_is_an_action_of_the_written_domain_with_its_parameters(parsed):
    assert set(parsed) == set(BY_NAME) and len(BY_NAME) == len(ACTIONS)
    for a in ACTIONS:
        assert parsed[a.name][0] == [(p, t) for p, t in a.params], a.name
        assert a.arity == len(parsed[a.name][0])


def test_the_counting_form_adds_two_count_parameters_to_the_counted_actions_only():
    counting = build_model(numeric=False)
    for a in ACTIONS:
        names = [p.name for p in counting.actions[a.name].parameters]
        assert names == [p for p, _ in a.params] + (["n", "m"] if a.capacity else []), a.name


def test_forming_and_breaking_actions_add_and_delete_their_relation(parsed):
    assert set(FORMING_ACTION) == set(BREAKING_ACTION) == {"on", "in", "at"}
    for rel, name in FORMING_ACTION.items():
        _, adds, _ = parsed[name]
        assert any(p == rel for p, _ in adds), f"{name} does not add {rel}"
    for rel, name in BREAKING_ACTION.items():
        _, _, dels = parsed[name]
        assert any(p == rel for p, _ in dels), f"{name} does not delete {rel}"


def test_picks_take_the_object_into_the_hand_and_places_put_it_down(parsed):
    for a in ACTIONS:
        _, adds, dels = parsed[a.name]
        if a.kind == "pick":
            assert ("holding", ("?o",)) in adds and ("hand-empty", ()) in dels and a.effect == "holding"
        if a.kind == "place":
            assert ("holding", ("?o",)) in dels and ("hand-empty", ()) in adds


def test_the_skill_of_every_action_is_a_method_of_the_robots_body():
    for a in ACTIONS:
        assert inspect.isfunction(getattr(Body, a.skill, None)), f"{a.name}: Body has no skill {a.skill}"
