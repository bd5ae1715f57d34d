"""Realistic synthetic knoxel tables for the learner's tests and benchmark.

A tiny kinematic world: objects rest on a desk (top at ``DESK_TOP`` m), steps put one object
on another, into a pallet at a spot, or at a desk place; after each step there is a key
frame at which every object's position is observed with Gaussian noise. The knoxels of a key
frame are (moved object, every other object of the desk) plus (moved object, desk origin),
with relation columns from ``knoxel.space.relations.relation_features`` and colour constants from
``knoxel.perception.colour.ground_colour``, as the real pipeline makes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from knoxel.perception.colour import ground_colour
from knoxel.space.relations import relation_features
from knoxel.schemas.knoxels import ORIGIN, Knoxels

DESK_TOP = 0.75
PALLET = (0.30, 0.22, 0.05)
PALLET_FLOOR = 0.01
SIZE = 0.05


@dataclass
class Obj:
    id: str
    shape: str
    rgb: tuple[float, float, float]
    xy: tuple[float, float]
    cls: str | None = None
    extent: tuple[float, float, float] = (SIZE, SIZE, SIZE)

    @property
    def instance_of(self) -> str:
        return self.cls or self.id


@dataclass
class Demo:
    objects: list[Obj]
    steps: list[tuple]  # ("stack", a, b) | ("put", a, pallet, (ox, oy)) | ("move", a, (x, y))
    desk: str = "desk1"
    desk_xy: tuple[float, float] = (0.0, 0.0)
    positions: dict = field(default_factory=dict)


def _run(demo: Demo) -> list[tuple[str, dict[str, np.ndarray]]]:
    """Exact key frames: (source id, {object id: centre}) after each step."""
    ext = {o.id: np.array(o.extent) for o in demo.objects}
    pos = {o.id: np.array([demo.desk_xy[0] + o.xy[0], demo.desk_xy[1] + o.xy[1], DESK_TOP + o.extent[2] / 2])
           for o in demo.objects}
    frames = []
    for step in demo.steps:
        kind, a = step[0], step[1]
        if kind == "stack":
            b = step[2]
            pos[a] = np.array([pos[b][0], pos[b][1], pos[b][2] + ext[b][2] / 2 + ext[a][2] / 2])
        elif kind == "put":
            p, (ox, oy) = step[2], step[3]
            bottom = pos[p][2] - ext[p][2] / 2
            pos[a] = np.array([pos[p][0] + ox, pos[p][1] + oy, bottom + PALLET_FLOOR + ext[a][2] / 2])
        elif kind == "move":
            x, y = step[2]
            pos[a] = np.array([demo.desk_xy[0] + x, demo.desk_xy[1] + y, DESK_TOP + ext[a][2] / 2])
        else:
            raise ValueError(kind)
        frames.append((a, {k: v.copy() for k, v in pos.items()}))
    return frames


def knoxels_of(demos: list[Demo], noise: float = 0.0015, seed: int = 0) -> pd.DataFrame:
    """The knoxel table of these demonstrations (validated against ``Knoxels``)."""
    rng = np.random.default_rng(seed)
    rows = []
    for d, demo in enumerate(demos):
        objs = {o.id: o for o in demo.objects}
        colour = dict(zip(objs, ground_colour(np.array([o.rgb for o in demo.objects]))))
        origin = np.array([demo.desk_xy[0], demo.desk_xy[1], DESK_TOP])
        for k, (src, pos) in enumerate(_run(demo)):
            seen = {i: p + rng.normal(0.0, noise, 3) for i, p in pos.items()}
            s = objs[src]
            targets = [(t, seen[t], np.array(objs[t].extent), "object") for t in objs if t != src]
            targets.append((f"origin:{demo.desk}", origin, np.zeros(3), ORIGIN))
            for tid, tpos, text, kind in targets:
                f = relation_features(seen[src], np.array(s.extent), tpos, text)
                if kind == ORIGIN:
                    tprops = (ORIGIN, ORIGIN, ORIGIN)
                else:
                    t = objs[tid]
                    tprops = (colour[tid], t.shape, t.instance_of)
                rows.append({
                    "knoxel_id": len(rows), "demo": d, "keyframe": k, "source_id": src, "target_id": tid,
                    "target_kind": kind, "src_color": colour[src], "src_shape": s.shape,
                    "src_instance_of": s.instance_of, "tgt_color": tprops[0], "tgt_shape": tprops[1],
                    "tgt_instance_of": tprops[2], **{n: float(v) for n, v in f.items()},
                })
    return Knoxels.validate(pd.DataFrame(rows))


GREEN, YELLOW, RED, ORANGE, BLUE = (0.10, 0.70, 0.20), (0.95, 0.85, 0.10), (0.85, 0.10, 0.10), (0.95, 0.45, 0.10), (0.10, 0.20, 0.85)


def experiment1_demos() -> list[Demo]:
    """Traffic lights, twice, with different shapes (scenarios/experiment1.yaml)."""
    d1 = Demo([
        Obj("green_cube_1", "cube", GREEN, (-0.20, 0.10)), Obj("yellow_cube_1", "cube", YELLOW, (0.00, -0.15)),
        Obj("red_cube_1", "cube", RED, (0.20, 0.10)), Obj("blue_cube_1", "cube", BLUE, (0.25, -0.20)),
    ], [("stack", "yellow_cube_1", "green_cube_1"), ("stack", "red_cube_1", "yellow_cube_1")])
    d2 = Demo([
        Obj("green_cylinder_2", "cylinder", (0.20, 0.65, 0.15), (0.15, -0.10)),
        Obj("yellow_prism_2", "prism", (0.90, 0.80, 0.20), (-0.20, -0.10)),
        Obj("orange_cylinder_2", "cylinder", ORANGE, (-0.05, 0.18)),
        Obj("blue_prism_2", "prism", (0.15, 0.25, 0.80), (0.25, 0.20)),
    ], [("stack", "yellow_prism_2", "green_cylinder_2"), ("stack", "orange_cylinder_2", "yellow_prism_2")])
    return [d1, d2]


def experiment2_demos() -> list[Demo]:
    """Cubes into the bright pallet, cylinders into the dark one, alternating, at different spots."""
    objs = [
        Obj("bright_pallet_a", "pallet", (0.92, 0.92, 0.88), (-0.25, 0.00), "bright_pallet", PALLET),
        Obj("dark_pallet_b", "pallet", (0.15, 0.15, 0.18), (0.25, 0.00), "dark_pallet", PALLET),
        Obj("cube_red", "cube", RED, (-0.15, 0.25)), Obj("cube_blue", "cube", BLUE, (0.00, -0.26)),
        Obj("cube_green", "cube", GREEN, (0.15, 0.25)), Obj("cylinder_yellow", "cylinder", YELLOW, (-0.15, -0.26)),
        Obj("cylinder_red", "cylinder", RED, (0.00, 0.25)), Obj("cylinder_green", "cylinder", GREEN, (0.15, -0.26)),
    ]
    spots = [(-0.08, -0.05), (0.00, 0.05), (0.08, -0.05)]
    steps = []
    for i, (cube, cyl) in enumerate([("cube_red", "cylinder_yellow"), ("cube_blue", "cylinder_red"), ("cube_green", "cylinder_green")]):
        steps.append(("put", cube, "bright_pallet_a", spots[i]))
        steps.append(("put", cyl, "dark_pallet_b", spots[(i + 1) % 3]))
    return [Demo(objs, steps)]


def origin_demos(distractor: bool = True) -> list[Demo]:
    """Two demos that each move a blue cube to the same desk place (0.25, 0.20); optionally
    a distractor: another object moved once to a random place."""
    demos = []
    for d in (1, 2):
        objs = [Obj(f"blue_cube_{d}", "cube", BLUE, (-0.20, -0.15)), Obj(f"red_prism_{d}", "prism", RED, (0.0, 0.1)),
                Obj(f"green_cylinder_{d}", "cylinder", GREEN, (-0.25, 0.2))]
        steps = [("move", f"blue_cube_{d}", (0.25, 0.20))]
        if distractor and d == 1:
            steps.append(("move", "red_prism_1", (-0.07, -0.21)))
        demos.append(Demo(objs, steps))
    return demos


def random_demos(n_knoxels: int, seed: int = 0) -> list[Demo]:
    """Many traffic-light-like demos with random colours/shapes/layouts, ~n_knoxels knoxels
    (each demo: 4-6 objects, 2-3 steps of stacking and moving; knoxels = steps * objects)."""
    rng = np.random.default_rng(seed)
    colours = [GREEN, YELLOW, RED, BLUE, ORANGE]
    shapes = ["cube", "cylinder", "prism"]
    demos, total, d = [], 0, 0
    while total < n_knoxels:
        n_obj = int(rng.integers(4, 7))
        xy = rng.uniform(-0.3, 0.3, size=(n_obj, 2))
        objs = [Obj(f"o{d}_{i}", str(rng.choice(shapes)), colours[int(rng.integers(len(colours)))], (float(x), float(y)))
                for i, (x, y) in enumerate(xy)]
        ids = [o.id for o in objs]
        steps = [("stack", ids[1], ids[0]), ("stack", ids[2], ids[1])]
        if rng.random() < 0.5:
            steps.append(("move", ids[3], (float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.3, 0.3)))))
        demos.append(Demo(objs, steps))
        total += len(steps) * n_obj
        d += 1
    return demos
