"""Point 6 of issue 14: the outcome checked independently, F3 and F4 on small scenes.

The expected relations and goal values are computed here with a few lines of geometry from
the objects' centres and extents (not with ``knoxel.space.relations``, ``judge`` or the planning
code) and compared with ``knoxel.evaluation.outcome.outcome`` on the exact poses (its "truth" side)
and on the same scene seen with a little camera noise (its "perceived" side).
"""

from __future__ import annotations


import numpy as np
import pandas as pd
import pytest

from knoxel.evaluation.outcome import outcome
from knoxel.planning.params import PlanningParams
from tests.planning.scenes import DESK_TOP, GREEN, RED, YELLOW, block, concepts, pallet, scene_of

DESKS = {"desk1": (0.0, 0.0), "desk2": (2.5, 0.0)}
CUBE = 0.05
STACKED = DESK_TOP + 1.5 * CUBE  # centre of a cube standing on a cube standing on the desk


# ------------------------------------------------------------------ the test's own geometry
def on(a, b) -> bool:
    """a rests on top of block b: a's centre over b's top face, a's bottom at b's top (1 cm)."""
    return (b.shape != "pallet" and abs(a.x - b.x) <= b.size_x / 2 and abs(a.y - b.y) <= b.size_y / 2
            and abs((a.z - a.size_z / 2) - (b.z + b.size_z / 2)) <= 0.01)


def inside(a, p) -> bool:
    """a's centre lies within pallet p's box."""
    return (p.shape == "pallet" and abs(a.x - p.x) <= p.size_x / 2 and abs(a.y - p.y) <= p.size_y / 2
            and abs(a.z - p.z) <= p.size_z / 2)


def relations(scene: pd.DataFrame, kind: str) -> set[tuple[str, str, str]]:
    test = on if kind == "on" else inside
    rows = list(scene.itertuples())
    return {(kind, a.object_id, b.object_id) for a in rows for b in rows if a is not b and a.shape != "pallet"
            and test(a, b)}


def f3(rel: set, sources: set[str], targets: set[str]) -> bool:
    return all(any((s, t) in {(x, y) for _, x, y in rel} for t in targets) for s in sources)


def f4(rel: set, sources: set[str], targets: set[str], capacity: dict[str, int]) -> bool:
    pairs = {(x, y) for _, x, y in rel}
    return all(sum(1 for x, y in pairs if y == t) == capacity[t] and all(x in sources for x, y in pairs if y == t)
               for t in targets)


# ------------------------------------------------------------------ running the product
def _judge(scene: pd.DataFrame, concept_rows, formulas: list[str], seed: int = 3) -> dict:
    cons = concepts(*concept_rows)
    goals = pd.DataFrame({"concept_id": range(len(formulas)), "formula": formulas, "n_sources": 0,
                          "n_capacity": 0, "goal_pddl": ""})
    plan = pd.DataFrame({"step": pd.Series(dtype=int), "action": pd.Series(dtype=str),
                         "arguments": pd.Series(dtype=object), "cost": pd.Series(dtype=float),
                         "planner": pd.Series(dtype=str), "planning_time": pd.Series(dtype=float)})
    log = pd.DataFrame({"attempt": pd.Series(dtype=int), "t_end": pd.Series(dtype=float)})
    seen = scene.copy()
    noise = np.random.default_rng(seed).normal(0.0, 0.0015, size=(len(seen), 3))
    seen[["x", "y", "z"]] = seen[["x", "y", "z"]].to_numpy() + noise
    return outcome(seen, scene, cons, goals, plan, log, "desk1", PlanningParams(), DESKS)


def _tower(yellow_stacked: bool) -> pd.DataFrame:
    rows = [block("green_1", "desk1", 0.10, 0.00, GREEN), block("green_2", "desk1", 0.25, 0.10, GREEN),
            block("yellow_1", "desk1", 0.10, 0.00, YELLOW, z=STACKED),
            block("red_1", "desk2", 2.40, 0.05, RED)]
    rows.append(block("yellow_2", "desk1", 0.25, 0.10, YELLOW, z=STACKED) if yellow_stacked
                else block("yellow_2", "desk1", -0.15, -0.10, YELLOW))
    return scene_of(rows)


YELLOW_ON_GREEN = ({"color": "yellow"}, {"color": "green"}, "on")
RED_ON_YELLOW = ({"color": "red"}, {"color": "yellow"}, "on")


@pytest.mark.parametrize("stacked", [True, False])
def test_f3_on_a_small_tower_scene(stacked):
    scene = _tower(stacked)
    record = _judge(scene, [YELLOW_ON_GREEN, RED_ON_YELLOW], ["F3", "F3"])
    expected_rel = relations(scene, "on")
    assert {tuple(r) for r in record["relations_seen"]} == expected_rel
    assert record["relations_truth"] == record["relations"] == len(expected_rel)
    yellow_ok = f3(expected_rel, {"yellow_1", "yellow_2"}, {"green_1", "green_2"})
    red_ok = f3(expected_rel, {"red_1"}, {"yellow_1", "yellow_2"})
    assert yellow_ok == stacked and not red_ok  # the scene was built so; the geometry agrees
    by_id = {c["concept_id"]: c for c in record["concepts"]}
    assert (by_id[0]["satisfied"], by_id[0]["satisfied_truth"]) == (yellow_ok, yellow_ok)
    assert (by_id[1]["satisfied"], by_id[1]["satisfied_truth"]) == (red_ok, red_ok)
    assert record["goal_satisfied"] is record["goal_satisfied_truth"] is (yellow_ok and red_ok)


def _pallet_scene(contents: list[str]) -> pd.DataFrame:
    """A bright pallet (capacity 2) at (0.1, 0) on desk1; ``contents`` are cube/cylinder ids put in it."""
    rows = [pallet("bright_1", "desk1", 0.10, 0.00, (0.9, 0.9, 0.9), 2, "bright_pallet")]
    spots = iter([(0.04, 0.0), (0.16, 0.0)])
    outside = iter([(-0.20, 0.15), (-0.20, -0.15), (0.35, 0.15), (0.35, -0.15)])
    for oid in ("cube_1", "cube_2", "cube_3", "cylinder_1"):
        shape = oid.split("_")[0]
        if oid in contents:
            x, y = next(spots)
            z = DESK_TOP + 0.005 + CUBE / 2  # on the pallet's floor
        else:
            x, y = next(outside)
            z = DESK_TOP + CUBE / 2
        rows.append(block(oid, "desk1", x, y, RED, z=z, shape=shape, instance_of=shape))
    return scene_of(rows)


CUBES_IN_BRIGHT = ({"shape": "cube"}, {"instance_of": "bright_pallet"}, "in")


@pytest.mark.parametrize("contents", [["cube_1", "cube_2"], ["cube_1"], ["cube_1", "cylinder_1"], []])
def test_f4_and_f3_on_a_small_pallet_scene(contents):
    scene = _pallet_scene(contents)
    expected_rel = relations(scene, "in")
    assert {x for _, x, _ in expected_rel} == set(contents)  # the geometry sees what was built
    cubes = {"cube_1", "cube_2", "cube_3"}
    for formula, expected in (("F4", f4(expected_rel, cubes, {"bright_1"}, {"bright_1": 2})),
                              ("F3", f3(expected_rel, cubes, {"bright_1"}))):
        record = _judge(scene, [CUBES_IN_BRIGHT], [formula])
        assert {tuple(r) for r in record["relations_seen"]} == expected_rel
        assert record["relations_truth"] == len(expected_rel)
        c = record["concepts"][0]
        assert c["formula"] == formula
        assert (c["satisfied"], c["satisfied_truth"]) == (expected, expected), (formula, contents)
    # only two cubes in the pallet fill it with sources: F4 holds exactly then; F3 never (three cubes, two places)
    assert f4(expected_rel, cubes, {"bright_1"}, {"bright_1": 2}) == (contents == ["cube_1", "cube_2"])
