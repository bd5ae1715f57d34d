"""The planning layer's one user-facing error."""

from __future__ import annotations

from knoxel.errors import StageError


class PlanningError(StageError):
    """No valid plan: a planner failed, timed out or proved the goal unsolvable.

    ``concepts`` are the ids of the concepts at fault: the ones whose goal alone cannot be
    planned, or all of them when each is plannable alone but not together.
    """

    def __init__(self, concepts: list[int], message: str):
        self.concepts = sorted(int(c) for c in concepts)
        ids = ", ".join(str(c) for c in self.concepts) or "none"
        super().__init__("plan", f"concept(s) {ids}: {message}")
        self.message = message
