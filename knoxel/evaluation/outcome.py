"""Does the learned goal hold after execution? Judged on a scene (perceived, or true).

The goal is each concept's formula as chosen before planning (the ``goals`` table), grounded
over the scene's objects by the same code that wrote the planner's goal, and evaluated in the
state that the scene gives (``knoxel.planning``: relations from ``knoxel.space.relations``) with
unified-planning's simulator. No second definition of F3/F4 exists.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, Sequence

import pandas as pd
import unified_planning.shortcuts as ups

from knoxel.planning.params import PlanningParams
from knoxel.planning.task import PlanningTask, build_task


def _task(scene: pd.DataFrame, concepts: pd.DataFrame, goals: pd.DataFrame, robot_desk: str,
          params: PlanningParams, desk_origins: Mapping[str, Sequence[float]]) -> PlanningTask:
    task = build_task(scene, concepts, robot_desk, params, desk_origins=desk_origins, name="outcome")
    formulas = {int(r.concept_id): r.formula for r in goals.itertuples()}
    chosen = tuple(dataclasses.replace(g, formula=formulas.get(g.concept_id, g.formula)) for g in task.goals)
    return dataclasses.replace(task, goals=chosen)


def goal_status(task: PlanningTask) -> dict[int, bool]:
    """Per concept: does its (grounded) goal hold in the task's initial state?"""
    status = {}
    for cid in task.concept_ids:
        problem, _ = task.variant(numeric=True, ground=True, concepts=[cid], prune=False)
        with ups.SequentialSimulator(problem=problem) as sim:
            status[cid] = bool(sim.is_goal(sim.get_initial_state()))
    return status


def judge_scene(scene: pd.DataFrame, concepts: pd.DataFrame, goals: pd.DataFrame, robot_desk: str,
                params: PlanningParams, desk_origins: Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """Goal status per concept and the relations of the learned kinds, in one scene."""
    task = _task(scene, concepts, goals, robot_desk, params, desk_origins)
    kinds = set(concepts["relation"])
    relations = sorted((r, x, y) for r, x, y in task.state.relations if r in kinds)
    status = goal_status(task)
    return {"concepts": status, "goal": all(status.values()) if status else False, "relations": relations}


def outcome(final_scene: pd.DataFrame, final_truth: pd.DataFrame, concepts: pd.DataFrame, goals: pd.DataFrame,
            plan: pd.DataFrame, log: pd.DataFrame, robot_desk: str, params: PlanningParams,
            desk_origins: Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """The outcome record (`knoxel show outcome --json`, docs/scenarios.md "What a run shows")."""
    seen = judge_scene(final_scene, concepts, goals, robot_desk, params, desk_origins)
    true = judge_scene(final_truth, concepts, goals, robot_desk, params, desk_origins)
    formulas = {int(r.concept_id): r.formula for r in goals.itertuples()}
    return {
        "goal_satisfied": seen["goal"],
        "goal_satisfied_truth": true["goal"],
        "relations": len(seen["relations"]),
        "relations_truth": len(true["relations"]),
        "plan_length": int(len(plan)),
        "plan_cost": float(plan["cost"].sum()),
        "planner": str(plan["planner"].iloc[0]) if len(plan) else None,
        "optimal": bool(plan["optimal"].iloc[0]) if len(plan) and "optimal" in plan else None,
        "planning_time": float(plan["planning_time"].iloc[0]) if len(plan) else 0.0,
        "executed_steps": int(len(log)),
        "replans": int(log["attempt"].max()) if len(log) else 0,
        "execution_time": float(log["t_end"].max()) if len(log) else 0.0,
        "concepts": [
            {"concept_id": cid, "formula": formulas.get(cid), "satisfied": seen["concepts"].get(cid),
             "satisfied_truth": true["concepts"].get(cid)}
            for cid in sorted(seen["concepts"])
        ],
        "relations_seen": [list(r) for r in seen["relations"]],
    }
