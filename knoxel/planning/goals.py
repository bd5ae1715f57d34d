"""Concepts as PDDL goals (paper section 4.10), with the formula chosen before planning.

Formula 3 (every source in relation with some target) or formula 4 (every target filled to its
capacity with sources), chosen by counting sources and places; a symmetric ``on`` where sources
and targets are the same objects. The method: docs/design/goals.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np
import pandas as pd
import unified_planning.shortcuts as ups
from unified_planning.model.fnode import FNode

from knoxel.planning.domain import PROPERTIES, RELATIONS, count_object
from knoxel.planning.problem import ProblemObjects, WorldState, place_constant
from knoxel.space.relations import AT_CONTEXT, ON


@dataclass(frozen=True)
class ConceptGoal:
    """One concept's goal: what it says, which formula applies, and the counts behind the choice."""

    concept_id: int
    relation: str
    source: Mapping[str, str]  # property key -> constant value (P_s)
    target: Mapping[str, str]  # property key -> constant value (P_t)
    formula: str  # F3 | F4
    symmetric: bool  # P_s and P_t indistinguishable: R read as R(x,y) or R(y,x)
    n_sources: int
    n_capacity: int
    sources: tuple[str, ...]  # names of the blocks satisfying P_s
    targets: tuple[str, ...]  # names of the targets satisfying P_t

    def constants(self) -> list[tuple[str, str]]:
        return [*self.source.items(), *self.target.items()]


# An ``at`` goal puts its object down on the desk top at a place; a demonstrated height (the
# source's bottom above the desk top) within this of 0 is "standing on the desk" (the tolerance
# of resting: the ``on`` prototype's semi-axis in gap_z).
AT_HEIGHT_TOLERANCE = float(1.0 / np.sqrt(ON.context.weights[ON.domain.dims.index("gap_z")]))


def _place_of(cid: int, target: Mapping) -> tuple[float, float]:
    if not {"place"} <= set(target) <= {"place", "height"}:
        raise ValueError(f"concept {cid}: an 'at' target is {{\"place\": [x, y], \"height\": h}}, got {target}")
    xy = target["place"]
    if not (isinstance(xy, (list, tuple)) and len(xy) == 2):
        raise ValueError(f"concept {cid}: an 'at' place is [x, y] (m), got {xy!r}")
    height = float(target.get("height", 0.0))
    if abs(height) > AT_HEIGHT_TOLERANCE:
        raise ValueError(f"concept {cid}: demonstrated {height:.3f} m above the desk top; a desk place holds an "
                         f"object standing on the desk top, so this 'at' goal could not keep that height")
    return float(xy[0]), float(xy[1])


def place_slots(concepts: pd.DataFrame) -> dict[str, tuple[float, float]]:
    """Place constant of every ``at`` concept's place -> the [x, y] of the slot it takes.

    A place is a region, not a point: an object set down there occupies the ``at`` context's
    ellipse around it (``knoxel.space.relations.AT_CONTEXT``, the same region by which the initial
    state says a block is "at" a place). Two places whose regions overlap are one slot (the
    first in concept order names it), so that a plan can never put two objects a few
    millimetres apart: the slot holds one object (capacity 1)."""
    axes = 1.0 / np.sqrt(np.asarray(AT_CONTEXT.weights, float))[[AT_CONTEXT.domain.dims.index(d) for d in ("dx", "dy")]]
    slots: list[tuple[float, float]] = []
    out: dict[str, tuple[float, float]] = {}
    for row in concepts.sort_values("concept_id").to_dict("records"):
        if row["relation"] != "at":
            continue
        target = json.loads(row["target"]) if isinstance(row["target"], str) else dict(row["target"])
        xy = _place_of(int(row["concept_id"]), target)
        # two regions of one unit (the ellipse) around their centres overlap within 2 units
        same = [s for s in slots if float(np.sqrt(np.sum(((np.subtract(xy, s)) / axes) ** 2))) <= 2.0]
        if not same:
            slots.append(xy)
        out.setdefault(place_constant(xy), same[0] if same else xy)
    return out


def parse_concept(row: Mapping, slots: Mapping[str, tuple[float, float]] | None = None
                  ) -> tuple[int, str, dict[str, str], dict[str, str]]:
    """(concept_id, relation, P_s, P_t) of one ``Concepts`` row; ``at`` targets become the
    constant of the slot their place takes (``slots``: ``place_slots`` of the whole table;
    without it each place is its own slot)."""
    cid, rel = int(row["concept_id"]), str(row["relation"])
    if rel not in RELATIONS:
        raise ValueError(f"concept {cid}: unknown relation {rel!r} (one of {sorted(RELATIONS)})")
    source = json.loads(row["source"]) if isinstance(row["source"], str) else dict(row["source"])
    target = json.loads(row["target"]) if isinstance(row["target"], str) else dict(row["target"])
    if rel == "at":
        const = place_constant(_place_of(cid, target))
        target = {"place": place_constant((slots or {}).get(const, _place_of(cid, target)))}
    for side, props in (("source", source), ("target", target)):
        for k, v in props.items():
            if k not in PROPERTIES or (k == "place") != (side == "target" and rel == "at"):
                raise ValueError(f"concept {cid}: {side} property {k!r} is not usable here")
            if not isinstance(v, str):
                raise ValueError(f"concept {cid}: {side} property {k!r} must be a constant name, got {v!r}")
    return cid, rel, {k: str(v) for k, v in source.items()}, {k: str(v) for k, v in target.items()}


def concept_places(concepts: pd.DataFrame) -> list[tuple[float, float]]:
    """The distinct desk slots [x, y] that the ``at`` concepts refer to (``place_slots``)."""
    return list(dict.fromkeys(place_slots(concepts).values()))


def choose_goal(cid: int, rel: str, source: Mapping[str, str], target: Mapping[str, str], state: WorldState) -> ConceptGoal:
    """Decide F3 / F4 (and the symmetric special case) for one concept in this state."""
    s_kind, t_kind = RELATIONS[rel]
    sources = [t for t in state.things if t.kind == s_kind and state.matches(t, source)]
    targets = [t for t in state.things if t.kind == t_kind and state.matches(t, target)]
    same = {t.name for t in sources} == {t.name for t in targets}
    symmetric = s_kind == t_kind and bool(sources) and (same or dict(source) == dict(target))
    n_src = len(sources)
    n_cap = len(targets) if symmetric else sum(t.capacity for t in targets)
    formula = "F3" if symmetric or n_src <= n_cap or n_cap == 0 else "F4"
    return ConceptGoal(cid, rel, dict(source), dict(target), formula, symmetric, n_src, n_cap,
                       tuple(t.name for t in sources), tuple(t.name for t in targets))


def choose_goals(concepts: pd.DataFrame, state: WorldState) -> list[ConceptGoal]:
    """One ``ConceptGoal`` per row of a ``Concepts`` table, in concept order."""
    slots = place_slots(concepts)
    return [choose_goal(*parse_concept(r, slots), state) for r in concepts.sort_values("concept_id").to_dict("records")]


def _props(po: ProblemObjects, props: Mapping[str, str], x) -> FNode:
    F = po.model.fluents
    return ups.And(*[F[PROPERTIES[k][0]](x, po.const(k, v)) for k, v in props.items()])


def quantified(goal: ConceptGoal, po: ProblemObjects) -> FNode:
    """The goal in the paper's quantified form (formula 3 or 4) over the model of ``po``."""
    F, T = po.model.fluents, po.model.types
    s_kind, t_kind = RELATIONS[goal.relation]
    R = F[goal.relation]
    x, y = ups.Variable("x", T[s_kind]), ups.Variable("y", T[t_kind])
    ps, pt = _props(po, goal.source, x), _props(po, goal.target, y)
    if goal.formula == "F3":
        rel = ups.Or(R(x, y), R(y, x)) if goal.symmetric else R(x, y)
        return ups.Forall(ups.Exists(ups.Implies(ps, ups.And(pt, rel)), y), x)
    return ups.Forall(ups.Implies(pt, ups.And(po.model.full(y), ups.Forall(ups.Implies(R(x, y), ps), x))), y)


def grounded(goal: ConceptGoal, po: ProblemObjects, state: WorldState) -> FNode:
    """The same goal expanded over the finite objects with the static properties evaluated.

    F3 becomes a conjunction over sources of a disjunction over targets; F4 a conjunction of
    ``amount = capacity`` (with the capacity as a number) and negated relations of the
    non-source objects. Equivalent to ``quantified`` in every state reachable from ``state``
    (properties never change); it can be FALSE (a source without any possible target).
    """
    F = po.model.fluents
    R = F[goal.relation]
    s_kind, _ = RELATIONS[goal.relation]
    o = po.obj
    if goal.formula == "F3":
        terms = []
        for xs in goal.sources:
            ys = [yt for yt in goal.targets if yt != xs]
            rels = [ups.Or(R(o(xs), o(yt)), R(o(yt), o(xs))) if goal.symmetric else R(o(xs), o(yt)) for yt in ys]
            terms.append(ups.Or(*rels))
        return ups.And(*terms).simplify()
    blocks = [t.name for t in state.things if t.kind == s_kind]
    terms = []
    for yt in goal.targets:
        cap = state.thing(yt).capacity
        if po.model.numeric:
            terms.append(ups.Equals(F["amount"](o(yt)), cap))
        else:
            terms.append(F["amount-is"](o(yt), o(count_object(cap))))
        terms += [ups.Not(R(o(xb), o(yt))) for xb in blocks if xb != yt and xb not in goal.sources]
    return ups.And(*terms).simplify()


def goals_table(goals: Iterable[ConceptGoal], texts: Mapping[int, str]) -> pd.DataFrame:
    """The ``schemas.planning.Goals`` table: formula, counts and the goal's PDDL text per concept."""
    rows = [dict(concept_id=g.concept_id, formula=g.formula, n_sources=g.n_sources,
                 n_capacity=g.n_capacity, goal_pddl=texts[g.concept_id]) for g in goals]
    return pd.DataFrame(rows, columns=["concept_id", "formula", "n_sources", "n_capacity", "goal_pddl"])

