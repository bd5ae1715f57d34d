"""Paper reproduction scenes as ``Scene`` tables (standing in for perception in these tests only).

Positions: desk xy + object xy; z: desk top (0.75 m) + half the object's height. Colours are
the scenario's RGB as if perceived without noise.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from knoxel.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[2]
DESK_TOP = 0.75


def scenario(name: str) -> Scenario:
    return load_scenario(ROOT / "scenarios" / f"{name}.yaml")


def reproduction_scene(sc: Scenario) -> pd.DataFrame:
    rows = []
    for o in sc.reproduction.objects:
        desk = sc.desk(o.desk)
        ex, ey, ez = o.extent
        rows.append(dict(
            object_id=o.id, desk=o.desk, shape=o.shape, instance_of=o.instance_of,
            size_x=ex, size_y=ey, size_z=ez, capacity=o.capacity,
            r=o.rgb[0], g=o.rgb[1], b=o.rgb[2],
            x=desk.xy[0] + o.xy[0], y=desk.xy[1] + o.xy[1], z=DESK_TOP + ez / 2,
        ))
    df = pd.DataFrame(rows)
    df["capacity"] = df["capacity"].astype("Int64")
    return df


def desk_origins(sc: Scenario) -> dict[str, tuple[float, float]]:
    return {d.id: (d.xy[0], d.xy[1]) for d in sc.desks}


def concepts(*rows: tuple[dict, dict, str]) -> pd.DataFrame:
    """A ``Concepts`` table from (source, target, relation) triples."""
    return pd.DataFrame([
        dict(concept_id=i, cluster_id=i, relation=rel, source=json.dumps(s), target=json.dumps(t), words="")
        for i, (s, t, rel) in enumerate(rows)
    ])


EXP1_CONCEPTS = (({"color": "yellow"}, {"color": "green"}, "on"), ({"color": "red"}, {"color": "yellow"}, "on"))
EXP2_CONCEPTS = (({"shape": "cube"}, {"instance_of": "bright_pallet"}, "in"),
                 ({"shape": "cylinder"}, {"instance_of": "dark_pallet"}, "in"))


def block(object_id: str, desk: str, x: float, y: float, rgb, z: float = DESK_TOP + 0.025, shape: str = "cube",
          size: float = 0.05, instance_of: str | None = None) -> dict:
    """A ``Scene`` row for a block-like object of edge ``size`` centred at (x, y, z) (world, m)."""
    return dict(object_id=object_id, desk=desk, shape=shape, instance_of=instance_of or object_id,
                size_x=size, size_y=size, size_z=size, capacity=None,
                r=rgb[0], g=rgb[1], b=rgb[2], x=x, y=y, z=z)


def pallet(object_id: str, desk: str, x: float, y: float, rgb, capacity: int, instance_of: str) -> dict:
    return dict(object_id=object_id, desk=desk, shape="pallet", instance_of=instance_of,
                size_x=0.30, size_y=0.22, size_z=0.05, capacity=capacity,
                r=rgb[0], g=rgb[1], b=rgb[2], x=x, y=y, z=DESK_TOP + 0.025)


def sorting_scene(n: int, desks: int) -> tuple[pd.DataFrame, dict[str, tuple[float, float]]]:
    """n cubes and cylinders (alternating) spread over ``desks`` desks 2.5 m apart, and a bright
    and a dark pallet of capacity n // 4 on desk1: experiment 2's concepts give formula 4."""
    origins = {f"desk{k + 1}": (2.5 * k, 0.0) for k in range(desks)}
    rows = [pallet("bright_pallet_a", "desk1", -0.3, 0.0, (0.92, 0.92, 0.88), n // 4, "bright_pallet"),
            pallet("dark_pallet_b", "desk1", 0.3, 0.0, (0.15, 0.15, 0.18), n // 4, "dark_pallet")]
    for i in range(n):
        shape, desk, slot = ("cube", "cylinder")[i % 2], i % desks, i // desks
        x = 2.5 * desk - 0.45 + 0.09 * (slot % 11)
        y = (0.28, 0.19, -0.19, -0.28)[slot // 11 % 4]  # rows clear of the pallets at y = 0
        rows.append(block(f"{shape}_{i}", f"desk{desk + 1}", x, y, (RED, GREEN, BLUE, YELLOW)[i % 4], shape=shape))
    return scene_of(rows), origins


def scene_of(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows)
    df["capacity"] = df["capacity"].astype("Int64")
    return df


RED, GREEN, BLUE, YELLOW = (0.85, 0.10, 0.10), (0.10, 0.70, 0.20), (0.10, 0.20, 0.85), (0.95, 0.85, 0.10)
ORANGE = (0.95, 0.45, 0.10)


def stacked_scene() -> pd.DataFrame:
    """A tower of three (a, b, c) and a pallet holding d on desk1, a lone block e on desk2."""
    return scene_of([
        block("a", "desk1", -0.30, 0.20, GREEN),
        block("b", "desk1", -0.30 + 0.004, 0.20 - 0.003, YELLOW, z=DESK_TOP + 0.075),  # on a
        block("c", "desk1", -0.30, 0.20 + 0.002, ORANGE, z=DESK_TOP + 0.125),  # on b
        pallet("p", "desk1", 0.20, 0.0, (0.92, 0.92, 0.88), capacity=4, instance_of="bright_pallet"),
        block("d", "desk1", 0.25, 0.05, BLUE, z=DESK_TOP + 0.030),  # in p
        block("e", "desk2", 2.5, 0.0, RED),
    ])

TWO_DESKS = {"desk1": (0.0, 0.0), "desk2": (2.5, 0.0)}


def replay(plan: pd.DataFrame, relations: set[tuple[str, str, str]]) -> set[tuple[str, str, str]]:
    """The on/in/at facts after a plan, from the initial ones (a plain reading of the actions)."""
    facts = set(relations)
    forms = {"place-on": "on", "place-in": "in", "place-at": "at"}
    breaks = {"unstack": "on", "pick-from-pallet": "in", "pick-from-place": "at"}
    for action, args in zip(plan["action"], plan["arguments"]):
        if action in forms:
            facts.add((forms[action], args[0], args[1]))
        elif action in breaks:
            facts.discard((breaks[action], args[0], args[1]))
    return facts
