"""Goals and plans (paper section 4.10)."""

from pandera.typing import Series

from knoxel.schemas._base import Table, col


class Goals(Table):
    """Per concept, the goal formula chosen before planning and its PDDL text."""

    concept_id: Series[int] = col("concept id", ge=0)
    formula: Series[str] = col("F3 (eq. 3) or F4 (eq. 4, with capacity)", isin=["F3", "F4"])
    n_sources: Series[int] = col("objects in the scene that satisfy P_s", ge=0)
    n_capacity: Series[int] = col("total free places on objects that satisfy P_t", ge=0)
    goal_pddl: Series[str] = col("the goal as written in problem.pddl (the paper's quantified form)")


class Plan(Table):
    """A validated plan, one row per action."""

    step: Series[int] = col("0-based position in the plan", ge=0)
    action: Series[str] = col("PDDL action name")
    arguments: Series[object] = col("list of PDDL object names")
    cost: Series[float] = col("the action's cost (total-cost increase)", ge=0)
    planner: Series[str] = col("the unified-planning engine that found the plan")
    planning_time: Series[float] = col("planner wall time for the whole plan (s); the same on every row", ge=0)
