"""The written PDDL: domain and problem texts, and the paper's goal forms in them."""

from __future__ import annotations

from pddl.logic.base import And, ExistsCondition, ForallCondition, Imply
from pddl.logic.functions import EqualTo as FunctionEqualTo

from knoxel.planning.domain import build_model, domain_pddl
from knoxel.planning.params import ActionCosts
from tests.planning.pddl_parse import parse

ACTIONS = {"move", "pick", "unstack", "pick-from-pallet", "pick-from-place",
           "place-on", "place-in", "place-on-desk", "place-at"}


def test_domain_parses_with_the_pddl_package(exp1_task, tmp_path):
    domain, problem = parse(exp1_task.domain_pddl, exp1_task.problem_pddl, tmp_path)
    assert {a.name for a in domain.actions} == ACTIONS
    assert {str(f.name) for f in domain.functions} >= {"amount", "capacity", "total-cost"}
    assert {"color", "shape", "instance_of", "on", "in", "at", "clear"} <= {p.name for p in domain.predicates}
    assert problem.domain_name == domain.name
    assert "(:metric minimize (total-cost))" in exp1_task.problem_pddl


def test_capacity_rule_in_place_in_and_move_costs_more():
    text = domain_pddl(ActionCosts(move=10, pick=1, place=1))
    place_in = text[text.index("(:action place-in"):text.index("(:action place-on-desk")]
    assert "(< (amount ?p) (capacity ?p))" in place_in and "(increase (amount ?p) 1)" in place_in
    pick = text[text.index("(:action pick-from-pallet"):text.index("(:action pick-from-place")]
    assert "(decrease (amount ?p) 1)" in pick
    move = text[text.index("(:action move"):text.index("(:action pick\n")]
    assert "(increase (total-cost) 10)" in move
    assert "(increase (total-cost) 1)" in place_in
    assert "(increase (total-cost) 25)" in domain_pddl(ActionCosts(move=25))


def test_counting_form_has_no_numeric_fluents_and_same_actions():
    numeric, counting = build_model(numeric=True), build_model(numeric=False)
    assert set(numeric.actions) == set(counting.actions)
    assert not any(f.type.is_int_type() or f.type.is_real_type() for f in counting.fluents.values())
    for name, a in counting.actions.items():
        assert [p.name for p in a.parameters[: numeric.arity[name]]] == [p.name for p in numeric.actions[name].parameters]


def _f3(goal, rel):
    """Formula 3: (forall (?x) (exists (?y) (imply P_s (and P_t R))))."""
    assert isinstance(goal, ForallCondition)
    inner = goal.condition
    assert isinstance(inner, ExistsCondition) and isinstance(inner.condition, Imply)
    consequent = inner.condition.operands[1]
    assert isinstance(consequent, And)
    assert any(getattr(op, "name", None) == rel for op in consequent.operands)


def test_experiment1_problem_holds_formula_3(exp1_task, tmp_path):
    _, problem = parse(exp1_task.domain_pddl, exp1_task.problem_pddl, tmp_path)
    assert isinstance(problem.goal, And) and len(problem.goal.operands) == 2
    for g in problem.goal.operands:
        _f3(g, "on")
    assert "(imply (color ?x yellow) (and (color ?y green) (on ?x ?y)))" in exp1_task.problem_pddl
    assert "(imply (color ?x red) (and (color ?y yellow) (on ?x ?y)))" in exp1_task.problem_pddl
    assert list(exp1_task.goals_table.formula) == ["F3", "F3"]


def test_experiment2_problem_holds_formula_4(exp2_task, tmp_path):
    _, problem = parse(exp2_task.domain_pddl, exp2_task.problem_pddl, tmp_path)
    assert len(problem.goal.operands) == 2
    for g in problem.goal.operands:
        # (forall (?y) (imply P_t (and (= (amount ?y) (capacity ?y)) (forall (?x) (imply R P_s)))))
        assert isinstance(g, ForallCondition) and isinstance(g.condition, Imply)
        full, only = g.condition.operands[1].operands
        assert isinstance(full, FunctionEqualTo)
        assert isinstance(only, ForallCondition) and isinstance(only.condition, Imply)
    table = exp2_task.goals_table
    assert list(table.formula) == ["F4", "F4"]
    assert list(table.n_sources) == [5, 5] and list(table.n_capacity) == [4, 4]
    for text in table.goal_pddl:
        assert text in exp2_task.problem_pddl
        assert "(= (amount ?y) (capacity ?y))" in text


def test_goals_table_follows_the_schema(exp1_task, exp2_task):
    from knoxel.schemas.planning import Goals

    for task in (exp1_task, exp2_task):
        Goals.validate(task.goals_table)
