"""The judging rule of docs/scenarios.md for the learner's tests: knoxel.evaluation.judge on concept tables."""

from __future__ import annotations

import json

import pandas as pd

from knoxel.evaluation.judge import one_to_one as _one_to_one


def as_dicts(concepts: pd.DataFrame) -> list[dict]:
    return [{"relation": r.relation, "source": json.loads(r.source), "target": json.loads(r.target)}
            for r in concepts.itertuples()]


def one_to_one(concepts: pd.DataFrame, expected: list[dict]) -> bool:
    """Learned and expected concepts match one to one (nothing missing, nothing extra)."""
    return _one_to_one(as_dicts(concepts), expected)
