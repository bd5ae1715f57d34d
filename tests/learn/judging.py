"""The judging rule of SCENARIOS.md, for the learner's tests."""

from __future__ import annotations

import json

import pandas as pd


def matches(learned: dict, expected: dict) -> bool:
    """Same relation, same source properties, target properties include the expected ones."""
    return (learned["relation"] == expected["relation"] and learned["source"] == expected["source"]
            and all(learned["target"].get(k) == v for k, v in expected["target"].items()))


def as_dicts(concepts: pd.DataFrame) -> list[dict]:
    return [{"relation": r.relation, "source": json.loads(r.source), "target": json.loads(r.target)}
            for r in concepts.itertuples()]


def one_to_one(concepts: pd.DataFrame, expected: list[dict]) -> bool:
    """Learned and expected concepts match one to one (nothing missing, nothing extra)."""
    learned = as_dicts(concepts)
    if len(learned) != len(expected):
        return False
    free = list(range(len(learned)))

    def assign(i: int) -> bool:  # tiny backtracking matcher
        if i == len(expected):
            return True
        for j in list(free):
            if matches(learned[j], expected[i]):
                free.remove(j)
                if assign(i + 1):
                    return True
                free.append(j)
        return False

    return assign(0)
