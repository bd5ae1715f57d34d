"""How big a planning task is once grounded: the size rule that decides whether SymK is worth its budget.

``ground_actions`` counts the ground actions of the counting form from the state alone, without
a grounder; the count per action: docs/design/planners.md.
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
