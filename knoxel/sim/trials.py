"""Random manipulation trials: towers of mixed shapes and pallets of a given capacity.

Scenarios drawn from a seed, for the manipulation benchmark and the simulator's tests: the
family the robots must handle, not one hand-made file. Each object is a cube, cylinder or
prism of 4.5 to 5.5 cm, scattered on one desk clear of the others.
"""

from __future__ import annotations

import math

import numpy as np

from knoxel.scenario import DEFAULT_DESK_SIZE, Scenario, parse_scenario

SHAPES = ("cube", "cylinder", "prism")
SIZE_RANGE = (0.045, 0.055)  # edge / diameter of the trial objects (m)
DESK_XY = (0.0, 0.0)
SPACING = 0.11  # least distance between two scattered object centres (m)
PALLET_CELL = 0.075  # inner cell edge of a trial pallet per slot (m): a 5.5 cm object and 1 cm of play each side


def _scatter(rng: np.random.Generator, n: int, keep_out: list[tuple[float, float, float]] = ()) -> list[list[float]]:
    """``n`` desk-relative xy, ``SPACING`` apart, clear of the (x, y, radius) discs ``keep_out``."""
    hx, hy = DEFAULT_DESK_SIZE[0] / 2 - 0.06, DEFAULT_DESK_SIZE[1] / 2 - 0.06
    out: list[list[float]] = []
    for _ in range(10000):
        if len(out) == n:
            return out
        c = [float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy))]
        if all(math.dist(c, q) >= SPACING for q in out) and all(math.dist(c, k[:2]) >= k[2] for k in keep_out):
            out.append([round(c[0], 3), round(c[1], 3)])
    raise ValueError(f"cannot scatter {n} objects on one desk")


def _blocks(rng: np.random.Generator, n: int, prefix: str, shapes=SHAPES) -> list[dict]:
    rows = []
    for k in range(n):
        shape = str(rng.choice(shapes))
        rgb = [round(float(v), 2) for v in rng.uniform(0.1, 0.9, 3)]
        rows.append(dict(id=f"{prefix}{k}_{shape}", shape=shape, size=round(float(rng.uniform(*SIZE_RANGE)), 4),
                         rgb=rgb, yaw=round(float(rng.uniform(-math.pi, math.pi)), 3)))
    return rows


def _scenario(name: str, seed: int, objects: list[dict], steps: list[dict]) -> Scenario:
    rep = [dict(o, desk="desk1") for o in objects]
    return parse_scenario(dict(
        name=name, seed=seed, desks=[dict(id="desk1", xy=list(DESK_XY))],
        demonstrations=[dict(desk="desk1", objects=objects, steps=steps)],
        reproduction=dict(robot=dict(desk="desk1"), objects=rep)), f"<{name}>")


def tower_trial(seed: int, levels: int) -> Scenario:
    """A demonstration stacking ``levels`` objects of random shapes into one tower."""
    rng = np.random.default_rng([seed, levels, 11])
    objects = _blocks(rng, levels, "b")
    for o, xy in zip(objects, _scatter(rng, levels)):
        o["xy"] = xy
    steps = [dict(stack=objects[k]["id"], onto=objects[k - 1]["id"]) for k in range(1, levels)]
    return _scenario(f"tower{levels}-s{seed}", seed, objects, steps)


def pallet_size(capacity: int) -> list[float]:
    """Outer extent of a trial pallet for ``capacity`` objects: the most square grid of cells."""
    nc = math.ceil(math.sqrt(capacity))
    nr = math.ceil(capacity / nc)
    return [round(nc * PALLET_CELL + 0.02, 3), round(nr * PALLET_CELL + 0.02, 3), 0.05]


def pallet_trial(seed: int, capacity: int) -> Scenario:
    """A demonstration putting ``capacity`` objects of random shapes into one pallet."""
    rng = np.random.default_rng([seed, capacity, 12])
    size = pallet_size(capacity)
    pallet = dict(id="pallet", shape="pallet", size=size, rgb=[0.9, 0.9, 0.85], capacity=capacity, xy=[0.0, 0.0])
    objects = _blocks(rng, capacity, "o")
    keep = [(0.0, 0.0, math.hypot(size[0], size[1]) / 2 + 0.05)]
    for o, xy in zip(objects, _scatter(rng, capacity, keep)):
        o["xy"] = xy
    steps = [{"put": o["id"], "in": "pallet"} for o in objects]
    return _scenario(f"pallet{capacity}-s{seed}", seed, [pallet, *objects], steps)
