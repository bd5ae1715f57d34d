"""Hand-written plans and a real replanner for the executor tests."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from knoxel.planning import PlanningParams, build_task, solve
from knoxel.scenario import Scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

EXP1_CONCEPTS = (({"color": "yellow"}, {"color": "green"}, "on"), ({"color": "red"}, {"color": "yellow"}, "on"))
EXP2_CONCEPTS = (({"shape": "cube"}, {"instance_of": "bright_pallet"}, "in"),
                 ({"shape": "cylinder"}, {"instance_of": "dark_pallet"}, "in"))


def plan_table(steps: list[tuple[str, list[str]]]) -> pd.DataFrame:
    """A ``schemas.planning.Plan`` table of hand-written numeric-form steps."""
    return pd.DataFrame([dict(step=i, action=a, arguments=list(args), cost=10.0 if a == "move" else 1.0,
                              planner="hand", planning_time=0.0) for i, (a, args) in enumerate(steps)])


def concepts_table(rows) -> pd.DataFrame:
    """A ``schemas.learning.Concepts`` table from (source, target, relation) triples."""
    return pd.DataFrame([dict(concept_id=i, cluster_id=i, relation=rel, source=json.dumps(s), target=json.dumps(t),
                              words="") for i, (s, t, rel) in enumerate(rows)])


class RealReplanner:
    """``replan`` for the executor: the real planning layer on the perceived scene (SymK, optimal)."""

    def __init__(self, scenario: Scenario, concepts):
        self.concepts = concepts_table(concepts)
        self.origins = {d.id: tuple(d.xy) for d in scenario.desks}
        self.calls: list[tuple[pd.DataFrame, str, str | None]] = []

    def __call__(self, scene: pd.DataFrame, robot_desk: str, holding: str | None) -> pd.DataFrame:
        self.calls.append((scene, robot_desk, holding))
        assert holding is None  # the executor puts down what it holds before replanning
        task = build_task(scene, self.concepts, robot_desk, PlanningParams(planner="symk"), self.origins)
        return solve(task)


# Experiment 1 (robot at desk2): fetch the green prism, then stack yellow on green and red on yellow.
EXP1_PLAN = [
    ("move", ["desk2", "desk1"]),
    ("pick", ["green_prism_r", "desk1"]),
    ("move", ["desk1", "desk2"]),
    ("place-on-desk", ["green_prism_r", "desk2"]),
    ("pick", ["yellow_prism_r", "desk2"]),
    ("place-on", ["yellow_prism_r", "green_prism_r", "desk2"]),
    ("pick", ["red_prism_r", "desk2"]),
    ("place-on", ["red_prism_r", "yellow_prism_r", "desk2"]),
]


def exp2_plan() -> list[tuple[str, list[str]]]:
    """Experiment 2 (robot at desk1): three cubes and three cylinders fetched from desk2 one by
    one, then the cylinder and the cube of desk1: four of each in their pallets."""
    steps: list[tuple[str, list[str]]] = []
    fetch = [("cylinder_red_r", "dark_pallet_b"), ("cube_red_r", "bright_pallet_a"),
             ("cylinder_green_r", "dark_pallet_b"), ("cube_green_r", "bright_pallet_a"),
             ("cylinder_yellow_r", "dark_pallet_b"), ("cube_blue_r", "bright_pallet_a")]
    for obj, pallet in fetch:
        steps += [("move", ["desk1", "desk2"]), ("pick", [obj, "desk2"]), ("move", ["desk2", "desk1"]),
                  ("place-in", [obj, pallet, "desk1"])]
    steps += [("pick", ["cylinder_blue_r", "desk1"]), ("place-in", ["cylinder_blue_r", "dark_pallet_b", "desk1"]),
              ("pick", ["cube_yellow_r", "desk1"]), ("place-in", ["cube_yellow_r", "bright_pallet_a", "desk1"])]
    return steps
