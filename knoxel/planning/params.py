"""Planning parameters: the single place of their defaults."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

PlannerName = Literal["fast-downward", "fast-downward-opt", "enhsp", "symk"]


class ActionCosts(BaseModel):
    """Action costs (total-cost units). Moving between desks costs more than handling (4.2)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    move: int = Field(10, ge=0, description="move between two workdesks")
    pick: int = Field(1, ge=0, description="pick an object (from the desk, a block, a pallet or a place)")
    place: int = Field(1, ge=0, description="put the held object on a block, into a pallet, on the desk or at a place")


class PlanningParams(BaseModel):
    """Which planner, how long it may take, and what the actions cost."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    planner: PlannerName = Field(
        "symk",
        description="engine: fast-downward (LAMA-first), fast-downward-opt (A*/LM-cut), enhsp (numeric, GBFS/hadd), symk (optimal symbolic search)",
    )
    timeout: float = Field(60.0, gt=0, description="wall-clock limit of one planner call (s)")
    optimal_budget: float = Field(
        4.0, ge=0,
        description="time an optimal planner gets to prove its plan optimal before the fallback planner takes over (s): CPU seconds of SymK's search (whole seconds, rounded up; its wall time is limited by timeout), wall seconds for fast-downward-opt; 0: fallback at once",
    )
    # Measured (docs/benchmarks.md, "the size rule"): SymK solved sorting and stacking tasks of
    # up to 528 ground actions within 14 CPU seconds and none of 700 or more within 40 s; above
    # about twice the largest it ever solved, its budget is time spent for nothing.
    optimal_size_limit: int = Field(
        1000, ge=0,
        description="largest task, in ground actions of its counting form (knoxel.planning.size), an optimal planner is tried on when there is a fallback; a larger one goes to the fallback at once",
    )
    fallback: PlannerName | Literal["none"] = Field(
        "fast-downward",
        description="satisficing planner used when an optimal planner does not finish within optimal_budget: first on a committed goal (each source given its target), then on the real goal; none: no fallback",
    )
    diagnosis_timeout: float = Field(
        20.0, gt=0, description="limit of each one-concept re-plan run to find the concept at fault (s)"
    )
    costs: ActionCosts = ActionCosts()
