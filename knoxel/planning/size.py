"""How big a planning task is once grounded: the size rule that decides whether SymK is worth its budget.

SymK's symbolic search represents sets of states as BDDs over the ground task; its cost grows
with the ground actions much faster than LAMA's greedy search. ``ground_actions`` counts the
ground actions of the counting form that SymK is handed (the pruned action set of
``domain.relevant_actions``), from the state alone, without running a grounder:

=================================== ==============================================
action                              ground instances
=================================== ==============================================
move                                desks x (desks - 1)
pick, place-on-desk                 blocks x desks
place-on                            blocks x blocks x desks (a block holds one; the
                                    model does not rule out a block on itself and
                                    a grounder keeps it)
place-in                            blocks x (sum of the pallets' capacities): a
                                    pallet never moves, so its desk is fixed, and
                                    each count step n -> n+1 is one instance
place-at                            blocks x places (a place's desk is fixed)
unstack, pick-from-pallet,          as its forming action, times desks where the
pick-from-place                     target's desk is fixed; when the relation is
                                    never formed, only the initial facts can be
                                    broken: each at every desk and count step
=================================== ==============================================

These are the instances Fast Downward's reachability analysis keeps on the sorting and
stacking tasks of this project (``tests/planning/test_size.py`` compares them with its
grounder); where a relation reachable in a relaxed sense is not reachable really, the count is
an upper estimate. It is a pure function of the task: no grounder runs before the decision.
"""

from __future__ import annotations

from knoxel.planning.domain import BREAKING_ACTION, FORMING_ACTION
from knoxel.planning.task import PlanningTask


def ground_actions(task: PlanningTask, concepts: list[int] | None = None) -> int:
    """The number of ground actions of the task's pruned counting form (see the module doc)."""
    state = task.state
    kept = set(task.kept_actions(task.model, concepts))
    desks = len(state.desks)
    blocks = sum(1 for t in state.things if t.kind == "block")
    pallet_steps = sum(t.capacity for t in state.things if t.kind == "pallet")
    places = sum(1 for t in state.things if t.kind == "place")
    steps = {"on": blocks, "in": pallet_steps, "at": places}  # count steps over all targets of a relation
    per_action = {
        "move": desks * (desks - 1),
        "pick": blocks * desks,
        "place-on-desk": blocks * desks,
        "place-on": blocks * blocks * desks,
        "place-in": blocks * pallet_steps,
        "place-at": blocks * places,
    }
    for rel, breaking in BREAKING_ACTION.items():
        if FORMING_ACTION[rel] in kept:
            per_action[breaking] = blocks * desks * steps[rel]
        else:
            per_action[breaking] = desks * sum(state.amount(y) for r, _, y in state.relations if r == rel)
    missing = set(task.model.actions) - set(per_action)
    if missing:
        raise ValueError(f"no ground-size rule for actions {sorted(missing)}")
    return sum(n for name, n in per_action.items() if name in kept)
