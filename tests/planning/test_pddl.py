"""The written PDDL: domain and problem texts, and the paper's goal forms in them."""

from __future__ import annotations

import pytest

from pddl.logic.base import And, ExistsCondition, ForallCondition, Imply
from pddl.logic.functions import EqualTo as FunctionEqualTo

from knoxel.planning.domain import build_model, domain_pddl
from knoxel.planning.params import ActionCosts
from tests.planning.pddl_parse import parse
from tests.planning.scenes import ROOT, concepts, desk_origins, reproduction_scene, scenario

ACTIONS = {"move", "pick", "unstack", "pick-from-pallet", "pick-from-place",
           "place-on", "place-in", "place-on-desk", "place-at"}


OVER_BLOCKS = {"move", "pick", "unstack", "place-on", "place-on-desk"}
OVER_PALLETS = {"pick-from-pallet", "place-in"}


@pytest.mark.parametrize("which, actions, relations", [
    # experiment 1 has no pallet and no named place: no action or relation over them is declared
    ("exp1_task", OVER_BLOCKS, {"on"}),
    ("exp2_task", OVER_BLOCKS | OVER_PALLETS, {"on", "in"}),
])
def test_domain_parses_with_the_pddl_package(which, actions, relations, request, tmp_path):
    task = request.getfixturevalue(which)
    domain, problem = parse(task.domain_pddl, task.problem_pddl, tmp_path)
    assert {a.name for a in domain.actions} == actions
    assert {str(f.name) for f in domain.functions} >= {"amount", "capacity", "total-cost"}
    assert {p.name for p in domain.predicates} & {"on", "in", "at"} == relations
    assert {"color", "shape", "instance_of", "clear"} <= {p.name for p in domain.predicates}
    assert problem.domain_name == domain.name
    assert "(:metric minimize (total-cost))" in task.problem_pddl


def test_the_whole_model_parses_with_the_pddl_package(tmp_path):
    (tmp_path / "domain.pddl").write_text(domain_pddl())
    import pddl

    domain = pddl.parse_domain(tmp_path / "domain.pddl")
    assert {a.name for a in domain.actions} == ACTIONS
    assert {"named", "on", "in", "at"} <= {p.name for p in domain.predicates}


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


# --- PDDL that other planners read (Metric-FF, the paper's planner, and other PDDL 2.1 planners) ---

# PDDL 2.1's requirement names (Fox & Long 2003, section 2 and appendix), written out here so the
# check does not lean on the writer's own list.
PDDL21 = {":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
          ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
          ":conditional-effects", ":fluents", ":adl", ":durative-actions", ":duration-inequalities",
          ":continuous-effects"}
# The requirements Metric-FF 2.1 supports (its scan-ops_pddl.y, `supported()`; it stops at any other,
# e.g. :numeric-fluents). :action-costs is among them, and PDDL 3.1 parsers need it for total-cost.
METRIC_FF_REQUIREMENTS = {":strips", ":negation", ":equality", ":typing", ":conditional-effects",
                          ":negative-preconditions", ":disjunctive-preconditions", ":existential-preconditions",
                          ":universal-preconditions", ":quantified-preconditions", ":adl", ":fluents",
                          ":action-costs"}
# The sections Metric-FF's problem grammar (scan-fct_pddl.y: problem_defs) accepts; it has no
# (:requirements ...) in a problem, and it stops unless (:domain X) is the domain file's name.
METRIC_FF_PROBLEM_SECTIONS = {":domain", ":objects", ":init", ":goal", ":metric"}


def _requirements(text):
    import re

    m = re.search(r"\(:requirements([^)]*)\)", text)
    return set(m.group(1).split()) if m else set()


def _sections(text):
    """The top-level sections of a problem file: `(:name` one level inside `(define`."""
    depth, out, i = 0, [], 0
    while i < len(text):
        ch = text[i]
        if ch == "(":
            depth += 1
            if depth == 2 and text[i + 1] == ":":
                out.append(text[i + 1:].split(None, 1)[0].rstrip(")"))
        elif ch == ")":
            depth -= 1
        i += 1
    return out


def _features(domain_text, problem_text):
    """The PDDL 2.1 requirements the two texts use, read off the text itself."""
    both = domain_text + problem_text
    need = {":strips"}
    if " - " in both:
        need.add(":typing")
    if "(:functions" in domain_text or "(increase " in both:
        need.add(":fluents")
    if "(forall " in problem_text:
        need.add(":universal-preconditions")
    if "(exists " in problem_text:
        need.add(":existential-preconditions")
    if "(imply " in problem_text or "(or " in both:
        need.add(":disjunctive-preconditions")
    return need


@pytest.mark.parametrize("which", ["exp1_task", "exp2_task"])
def test_stored_files_use_pddl21_requirement_names_and_name_one_domain(which, request):
    import re

    task = request.getfixturevalue(which)
    stored_domain = task.domain_pddl  # what stage `domain` writes to domain.pddl (tasks/domain.py)
    declared = _requirements(stored_domain)
    assert declared - {":action-costs"} <= PDDL21, declared - PDDL21
    assert declared <= METRIC_FF_REQUIREMENTS, declared - METRIC_FF_REQUIREMENTS
    assert ":fluents" in declared and ":numeric-fluents" not in declared
    assert _features(stored_domain, task.problem_pddl) <= declared
    # the problem names the domain the domain file defines, and only has sections Metric-FF reads
    (defined,) = re.findall(r"\(define \(domain ([^)\s]+)\)", stored_domain)
    (named,) = re.findall(r"\(:domain ([^)\s]+)\)", task.problem_pddl)
    assert named == defined
    assert set(_sections(task.problem_pddl)) <= METRIC_FF_PROBLEM_SECTIONS, _sections(task.problem_pddl)
    # the domain is the whole model less what this problem has no object for (tasks/domain.py)
    whole = domain_pddl(task.params.costs)
    for item in (r"\(:action (\S+)", r"\n\s+\(([^\s)]+)[ )]"):
        assert set(re.findall(item, stored_domain)) < set(re.findall(item, whole))


def test_the_pddl_package_reads_the_stored_domain_with_the_problem(exp2_task, tmp_path):
    domain, problem = parse(exp2_task.domain_pddl, exp2_task.problem_pddl, tmp_path)
    assert problem.domain_name == domain.name == "knoxel"
    assert {str(r) for r in domain.requirements} >= {":fluents", ":universal-preconditions"}


def test_unified_planning_reads_and_plans_the_stored_files(exp1_task, exp2_task, tmp_path):
    """unified-planning's own PDDL reader on the files as stored; ENHSP plans experiment 1 from
    them (after UP's quantifier removal), and the project's plan of experiment 2 is valid
    against what the reader made of its files."""
    import unified_planning.shortcuts as ups
    from unified_planning.engines import CompilationKind, ValidationResultStatus
    from unified_planning.io import PDDLReader
    from unified_planning.plans import ActionInstance, SequentialPlan

    from knoxel.planning.planners import solve

    def read(task, name):
        (tmp_path / f"{name}-domain.pddl").write_text(task.domain_pddl)
        (tmp_path / f"{name}-problem.pddl").write_text(task.problem_pddl)
        return PDDLReader().parse_problem(str(tmp_path / f"{name}-domain.pddl"), str(tmp_path / f"{name}-problem.pddl"))

    p1 = read(exp1_task, "e1")
    with ups.Compiler(problem_kind=p1.kind, compilation_kind=CompilationKind.QUANTIFIERS_REMOVING) as qr:
        compiled = qr.compile(p1, CompilationKind.QUANTIFIERS_REMOVING)
    with ups.OneshotPlanner(name="enhsp") as planner:
        result = planner.solve(compiled.problem, timeout=120)
    assert result.plan is not None, result.status
    plan = result.plan.replace_action_instances(compiled.map_back_action_instance)
    with ups.PlanValidator(problem_kind=p1.kind) as validator:
        assert validator.validate(p1, plan).status == ValidationResultStatus.VALID

    p2 = read(exp2_task, "e2")
    ours = solve(exp2_task)
    actions = []
    for r in ours.itertuples():
        action = p2.action(r.action)
        actions.append(ActionInstance(action, [p2.object(a) for a in r.arguments]))
    with ups.PlanValidator(problem_kind=p2.kind) as validator:
        assert validator.validate(p2, SequentialPlan(actions)).status == ValidationResultStatus.VALID


# --- every declared type has an object (Metric-FF stops on an empty type) ---

SCENARIOS = sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))


def _expected_task(sc):
    """The task of a scenario's reproduction scene with the concepts it expects (the learner's
    result when it learns right; tests may read the expect block, the learner never does)."""
    from knoxel.planning.task import build_task

    rows = [(c.source, c.target, c.relation) for c in sc.reproduction.expect.concepts]
    return build_task(reproduction_scene(sc), concepts(*rows), sc.reproduction.robot.desk,
                      desk_origins=desk_origins(sc), name=sc.name)


def _empty_types(domain, problem) -> set[str]:
    """Declared types with no object of their own or of a type below them, read by the `pddl`
    package off the written files."""
    parent = dict(domain.types)
    inhabited: set[str] = set()
    for o in problem.objects:
        for t in o.type_tags:
            while t is not None and t not in inhabited:
                inhabited.add(t)
                t = parent.get(t)
    return set(parent) - inhabited


def _undeclared(domain) -> set[str]:
    """Types a predicate, function or action parameter uses that the domain does not declare."""
    used = [tag for p in [*domain.predicates, *domain.functions] for v in p.terms for tag in v.type_tags]
    used += [tag for a in domain.actions for v in a.parameters for tag in v.type_tags]
    return set(used) - set(domain.types) - {"object"}


@pytest.mark.parametrize("name", SCENARIOS)
def test_no_declared_type_is_empty_for_a_shipped_scenario(name, tmp_path):
    task = _expected_task(scenario(name))
    domain, problem = parse(task.domain_pddl, task.problem_pddl, tmp_path)
    assert _empty_types(domain, problem) == set()
    assert _undeclared(domain) == set()
    # what a scene has decides what is declared: a named place only with an `at` concept
    relations = {c.relation for c in scenario(name).reproduction.expect.concepts}
    assert ("place" in domain.types) == ("place_name" in domain.types) == ("at" in relations)
    assert ("pallet" in domain.types) == any(o.shape == "pallet" for o in scenario(name).reproduction.objects)


def test_no_declared_type_is_empty_for_the_generated_families(tmp_path):
    from knoxel.evaluation.generate import FAMILIES, generate_suite
    from knoxel.scenario import parse_scenario

    for i, doc in enumerate(generate_suite(list(FAMILIES), len(FAMILIES), seed=21)):
        task = _expected_task(parse_scenario(doc))
        (tmp_path / str(i)).mkdir()
        domain, problem = parse(task.domain_pddl, task.problem_pddl, tmp_path / str(i))
        assert _empty_types(domain, problem) == set(), doc["name"]
        assert _undeclared(domain) == set(), doc["name"]
