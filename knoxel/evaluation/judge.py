"""EVALUATION ONLY: the judging rule of docs/scenarios.md ("How a run is judged").

A learned concept matches an expected one when the relation is the same, the source
properties are the same, and the target properties include the expected ones (a desk place
of an absolute-position concept matches within ``PLACE_TOLERANCE``). A run passes when the
learned and expected concepts match one to one, the goal holds by perception and by the
simulator's truth, and ``relations`` equals ``expect.relations`` where that is given.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from knoxel.scenario import Expect

PLACE_TOLERANCE = 0.01  # m


def _same(key: str, learned: Any, expected: Any) -> bool:
    if key == "place":
        return (isinstance(learned, Sequence) and not isinstance(learned, str) and len(learned) == 2
                and all(abs(float(a) - float(b)) <= PLACE_TOLERANCE for a, b in zip(learned, expected)))
    return learned == expected


def concept_matches(learned: Mapping[str, Any], expected: Mapping[str, Any]) -> bool:
    return (learned["relation"] == expected["relation"]
            and dict(learned["source"]) == dict(expected["source"])
            and all(k in learned["target"] and _same(k, learned["target"][k], v) for k, v in expected["target"].items()))


def one_to_one(learned: Sequence[Mapping[str, Any]], expected: Sequence[Mapping[str, Any]]) -> bool:
    """Learned and expected concepts match one to one: nothing missing, nothing extra."""
    if len(learned) != len(expected):
        return False
    free = set(range(len(learned)))

    def assign(i: int) -> bool:  # backtracking: a learned concept may fit several expected ones
        if i == len(expected):
            return True
        for j in sorted(free):
            if concept_matches(learned[j], expected[i]):
                free.discard(j)
                if assign(i + 1):
                    return True
                free.add(j)
        return False

    return assign(0)


def judge(concepts: Sequence[Mapping[str, Any]], outcome: Mapping[str, Any] | None, expect: Expect) -> dict[str, Any]:
    """The verdict of one run: each criterion and ``passed``."""
    expected = [c.model_dump() for c in expect.concepts]
    verdict = {
        "concepts_match": one_to_one(concepts, expected),
        "goal_satisfied": bool(outcome and outcome.get("goal_satisfied")),
        "goal_satisfied_truth": bool(outcome and outcome.get("goal_satisfied_truth")),
        "relations_match": expect.relations is None or bool(outcome and outcome.get("relations") == expect.relations),
    }
    verdict["passed"] = all(verdict.values())
    return verdict
