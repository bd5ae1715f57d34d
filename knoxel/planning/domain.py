"""The world model (paper section 4.2) as a unified-planning model, one writer for its PDDL.

Desks with blocks and pallets, one robot carrying one object at a time, capacities on every
target; built from the action table (``knoxel.planning.actions``) in a ``numeric`` form (the
written ``domain.pddl``) and a ``counting`` form for the planners without numeric fluents.
The model and its two forms: docs/design/planners.md.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Mapping

import unified_planning.shortcuts as ups
from unified_planning.model import Fluent, InstantaneousAction, Object, Type
from unified_planning.model.fnode import FNode

from knoxel.planning.actions import ACTIONS, BREAKING_ACTION, BY_NAME, FORMING_ACTION, PUT, TAKE, Action
from knoxel.planning.params import ActionCosts

ups.get_environment().credits_stream = None

# Concept JSON key -> (property predicate, type of its constants).
PROPERTIES: dict[str, tuple[str, str]] = {
    "color": ("color", "color_name"),
    "shape": ("shape", "shape_name"),
    "instance_of": ("instance_of", "class_name"),
    "place": ("named", "place_name"),  # a named place of a desk: (named ?y place_x100_ym50)
}
# Relation -> (source type, target type). Sources are what the robot can carry.
RELATIONS: dict[str, tuple[str, str]] = {
    "on": ("block", "block"),
    "in": ("block", "pallet"),
    "at": ("block", "place"),
}
PARAM_OF = {"pallet": "p", "place": "pl", "color_name": "c", "shape_name": "s", "class_name": "k", "place_name": "pn"}


@dataclass(frozen=True)
class WorldModel:
    """Types, fluents and actions of one form of the world model (immutable once built)."""

    numeric: bool
    costs: ActionCosts
    types: Mapping[str, Type]
    fluents: Mapping[str, Fluent]
    actions: Mapping[str, InstantaneousAction]
    # numeric action parameters per action (the counting form has two more, trailing)
    arity: Mapping[str, int] = field(default_factory=dict)

    def full(self, y: FNode | Object) -> FNode:
        """``amount(y) = capacity(y)`` in this form."""
        if self.numeric:
            return ups.Equals(self.fluents["amount"](y), self.fluents["capacity"](y))
        n = ups.Variable("n", self.types["count"])
        return ups.Exists(ups.And(self.fluents["amount-is"](y, n), self.fluents["capacity-is"](y, n)), n)

    def action_costs(self) -> dict[InstantaneousAction, FNode]:
        per_kind = {"move": self.costs.move, "pick": self.costs.pick, "place": self.costs.place}
        return {a: ups.Int(per_kind[BY_NAME[name].kind]) for name, a in self.actions.items()}


def _types(numeric: bool) -> dict[str, Type]:
    T: dict[str, Type] = {"desk": ups.UserType("desk"), "thing": ups.UserType("thing")}
    for sub in ("block", "pallet", "place"):
        T[sub] = ups.UserType(sub, T["thing"])
    for _, tname in PROPERTIES.values():
        T[tname] = ups.UserType(tname)
    if not numeric:
        T["count"] = ups.UserType("count")
    return T


def _fluents(T: Mapping[str, Type], numeric: bool) -> dict[str, Fluent]:
    F: dict[str, Fluent] = {}

    def fl(name: str, typ=None, **sig: str) -> None:
        F[name] = ups.Fluent(name, typ or ups.BoolType(), **{k: T[v] for k, v in sig.items()})

    fl("robot-at", d="desk")
    fl("hand-empty")
    fl("holding", o="block")
    fl("at-desk", t="thing", d="desk")
    fl("on-desk", o="block")  # stands directly on the desk top
    fl("clear", o="block")  # nothing on it, and it is not in a pallet
    # one parameter name per type, so the writer never renames them
    for rel, (s, t) in RELATIONS.items():
        fl(rel, o=s, **{PARAM_OF[t] if t != s else "b": t})
    for pred, tname in PROPERTIES.values():
        fl(pred, t="thing", **{PARAM_OF[tname]: tname})
    if numeric:
        fl("amount", ups.IntType(0, None), t="thing")
        fl("capacity", ups.IntType(0, None), t="thing")
    else:
        fl("amount-is", t="thing", n="count")
        fl("capacity-is", t="thing", n="count")
        fl("within", t="thing", n="count")
        fl("succ", n="count", m="count")
    return F


def _literal(a: InstantaneousAction, F: Mapping[str, Fluent], text: str) -> tuple[FNode, bool]:
    """(atom, value) of a literal ``"[not] fluent arg ..."`` or ``"!= a b"`` over ``a``'s parameters."""
    words = text.split()
    value = words[0] != "not"
    name, *args = words if value else words[1:]
    if name == "!=":
        return ups.Equals(*(a.parameter(x) for x in args)), False
    return F[name](*(a.parameter(x) for x in args)), value


def _capacity(a: InstantaneousAction, F: Mapping[str, Fluent], target: str, up: bool, numeric: bool) -> None:
    """Capacity rule on ``target``: precondition (forming only) and amount change."""
    t = a.parameter(target)
    if numeric:
        if up:
            a.add_precondition(ups.LT(F["amount"](t), F["capacity"](t)))
            a.add_increase_effect(F["amount"](t), 1)
        else:
            a.add_decrease_effect(F["amount"](t), 1)
        return
    n, m = a.parameter("n"), a.parameter("m")
    a.add_precondition(F["amount-is"](t, n))
    if up:
        a.add_precondition(F["succ"](n, m))
        a.add_precondition(F["within"](t, m))
    else:
        a.add_precondition(F["succ"](m, n))
    a.add_effect(F["amount-is"](t, n), False)
    a.add_effect(F["amount-is"](t, m), True)


def _action(spec: Action, T: Mapping[str, Type], F: Mapping[str, Fluent], numeric: bool) -> InstantaneousAction:
    """One entry of ``knoxel.planning.actions.ACTIONS`` as an action of this form."""
    params = dict(spec.params)
    if spec.counted and not numeric:
        params |= {"n": "count", "m": "count"}
    a = ups.InstantaneousAction(spec.name, **{k: T[v] for k, v in params.items()})
    prelude = {"pick": TAKE, "place": PUT}.get(spec.kind, {"pre": (), "eff": ()})
    for text in (*prelude["pre"], *spec.pre):
        atom, value = _literal(a, F, text)
        a.add_precondition(atom if value else ups.Not(atom))
    for text in (*prelude["eff"], *spec.eff):
        a.add_effect(*_literal(a, F, text))
    if spec.capacity is not None:
        _capacity(a, F, spec.capacity[0], spec.capacity[1] > 0, numeric)
    return a


def build_model(costs: ActionCosts | None = None, numeric: bool = True) -> WorldModel:
    """Build the world model; ``numeric=False`` gives the counting form (see module doc)."""
    T = _types(numeric)
    F = _fluents(T, numeric)
    A = {spec.name: _action(spec, T, F, numeric) for spec in ACTIONS}
    return WorldModel(numeric=numeric, costs=costs or ActionCosts(), types=T, fluents=F, actions=A,
                      arity={spec.name: spec.arity for spec in ACTIONS})


def count_object(i: int) -> str:
    """Name of the count object for the number ``i`` in the counting form."""
    return f"count-{i}"


def reserved_names() -> set[str]:
    """Names of the model's types, predicates, functions and actions (both forms), lower case."""
    names: set[str] = {"total-cost", "object", "number"}
    for numeric in (True, False):
        m = build_model(numeric=numeric)
        names |= set(m.types) | set(m.fluents) | set(m.actions)
    return {n.lower() for n in names}


def with_supertypes(model: WorldModel, names: Iterable[str]) -> set[str]:
    """The named types of ``model`` and every type above them."""
    out: set[str] = set()
    for n in names:
        t = model.types[n]
        while t is not None:
            out.add(t.name)
            t = t.father
    return out


def _over(signature, types: set[str] | None) -> bool:
    """Every parameter of the signature ranges over one of ``types`` (all, when None)."""
    return types is None or all(p.type.name in types for p in signature)


def new_problem(model: WorldModel, name: str, actions: Iterable[str] | None = None,
                types: Iterable[str] | None = None) -> ups.Problem:
    """An empty problem holding the model's fluents, actions (all, or those named) and the total-cost metric.

    ``types`` (default: all): the types the problem can use, with their supertypes
    (``with_supertypes``); a fluent or action with a parameter of another type is left out.
    Such a fluent never holds and such an action never applies (the type has no object), so the
    problem means the same; but its domain file then declares no type without an object, which
    Metric-FF refuses ("predicate named is declared to use unknown or empty type place_name").
    """
    types = None if types is None else set(types)
    problem = ups.Problem(name)
    for fname, f in model.fluents.items():
        if not _over(f.signature, types):
            continue
        if f.type.is_bool_type():
            problem.add_fluent(f, default_initial_value=False)
        else:
            problem.add_fluent(f, default_initial_value=1 if fname == "capacity" else 0)
    keep = set(model.actions if actions is None else actions)
    for a in model.actions.values():
        if a.name in keep and _over(a.parameters, types):
            problem.add_action(a)
    added = {a.name for a in problem.actions}
    costs = {a: c for a, c in model.action_costs().items() if a.name in added}
    problem.add_quality_metric(ups.MinimizeActionCosts(costs))
    return problem


def relevant_actions(model: WorldModel, goal_relations: Iterable[str], initial_relations: Iterable[str]) -> list[str]:
    """The actions a planner needs; leaving out the others keeps the optimal plan cost.

    Pick costs are the same for every pick action and place costs for every place action, and
    ``place-on-desk`` is always possible (the desk has room for everything). So:

    - a relation no goal mentions need not be formed: its forming action is dominated by
      ``place-on-desk`` (the target stays clear with a lower amount, which no precondition
      or goal minds);
    - a relation need not be broken unless it holds initially: forming it and breaking it
      later is dominated by ``place-on-desk`` and ``pick``, which pass through more permissive
      states and end in the same one.
    """
    goal_relations, initial_relations = set(goal_relations), set(initial_relations)
    drop = {act for rel, act in FORMING_ACTION.items() if rel not in goal_relations}
    drop |= {act for rel, act in BREAKING_ACTION.items() if rel not in initial_relations}
    return [a for a in model.actions if a not in drop]


# The name the domain file defines and every problem file names: one domain for all scenarios.
DOMAIN_NAME = "knoxel"

# PDDL 2.1 planners (Metric-FF, the paper's planner) know the requirement names of PDDL 2.1,
# not PDDL 3.1's: numeric fluents are `:fluents`. `:action-costs` (3.1) is kept although
# `total-cost` under `:fluents` is plain 2.1: PDDL 3.1 parsers (the `pddl` package) refuse a
# `total-cost` function without it, and Metric-FF 2.1 lists it among the requirements it
# supports. Every goal this project writes is formula 3 or 4 (forall, exists, imply), whatever
# the actions need, so the domain declares those too: it is written once for every problem.
PDDL21_NAMES = {":numeric-fluents": ":fluents"}
GOAL_REQUIREMENTS = (":disjunctive-preconditions", ":existential-preconditions", ":universal-preconditions")
PDDL21_REQUIREMENTS = (  # the order and names of Fox & Long (2003), PDDL 2.1's requirement list
    ":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
    ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
    ":conditional-effects", ":fluents", ":adl", ":durative-actions", ":duration-inequalities",
    ":continuous-effects",
)
KEPT_REQUIREMENTS = (":action-costs",)
_REQUIREMENTS = re.compile(r"\(:requirements([^)]*)\)")


def pddl21_requirements(names: Iterable[str]) -> list[str]:
    """unified-planning's requirement names as PDDL 2.1 names, plus the goals', in 2.1's order.

    A name with no PDDL 2.1 equivalent (other than ``:action-costs``) is a ValueError: the file
    would then use a feature a 2.1 planner cannot read, which must not pass silently.
    """
    out = set(GOAL_REQUIREMENTS)
    for n in names:
        n = PDDL21_NAMES.get(n, n)
        if n not in PDDL21_REQUIREMENTS + KEPT_REQUIREMENTS:
            raise ValueError(f"PDDL requirement {n} has no PDDL 2.1 name")
        out.add(n)
    return [n for n in PDDL21_REQUIREMENTS + KEPT_REQUIREMENTS if n in out]


def write_pddl(problem: ups.Problem):
    """The (domain, problem) PDDL texts of a problem, and the writer (for its name mapping).

    unified-planning's PDDLWriter writes both; then the domain is named ``DOMAIN_NAME`` and
    the problem's ``(:domain ...)`` names it (the writer would name it after the problem, so a
    problem written for one scenario would not name the stored domain), and the requirements
    are the PDDL 2.1 names (``pddl21_requirements``), declared in the domain only: the problem
    grammar of Metric-FF has no ``(:requirements ...)``, and by PDDL a problem's requirements
    are its domain's.
    """
    from unified_planning.io import PDDLWriter

    writer = PDDLWriter(problem)
    domain, text = writer.get_domain(), writer.get_problem()
    req = _REQUIREMENTS.search(domain)
    names = pddl21_requirements(req.group(1).split() if req else [])
    domain = _REQUIREMENTS.sub(lambda _: f"(:requirements {' '.join(names)})", domain, count=1)
    domain = re.sub(r"\(define \(domain [^)\s]+\)", f"(define (domain {DOMAIN_NAME})", domain, count=1)
    text = _REQUIREMENTS.sub("", text, count=1)
    text = re.sub(r"\(:domain [^)\s]+\)", f"(:domain {DOMAIN_NAME})", text, count=1)
    text = re.sub(r"\n[ \t]*\n", "\n", text)
    return domain, text, writer


def domain_pddl(costs: ActionCosts | None = None) -> str:
    """The numeric domain alone, as ``domain.pddl`` holds it for every problem of the project."""
    return write_pddl(new_problem(build_model(costs), DOMAIN_NAME))[0]
