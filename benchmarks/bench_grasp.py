"""A grasp that can miss: pick success against the aim's offset from the object, in the real simulator.

Run: ``python benchmarks/bench_grasp.py [--trials 20] [--offsets-cm 0 1 2 3 4 5 6] [--seed 0] [--jobs 1] [--json]``.

For each shape (cube, cylinder, prism, 5 cm) one world with one desk, the object at the desk
centre and the real ``Robot`` at a working pose. Every trial aims the demonstrator's pick
(the hand turned to the object's faces) ``offset`` beside the object's true centre, in a
direction drawn uniformly at random from a seeded generator (one per shape and offset), then
resets the object to its place. A pick succeeds when the gripper holds the object (from its
pads' contacts, ``knoxel.sim.gripper``) and the simulator's true pose shows it lifted by half of
``SimParams.lift_min`` or more: this is evaluation, so the lift is judged by the truth.

Targets (issue 19): at most 1 cm off, at least 99 % succeed; the curve falls to 0 where the
object lies outside the closing fingers (from ``FAR`` = 6 cm on, in any direction). ``--json`` prints
``{"offsets_m": [...], "success_rate": [...], "trials": N}`` (success over all shapes).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._table import print_table  # noqa: E402

SHAPES = ("cube", "cylinder", "prism")
SIZE = 0.05  # m: the paper's objects
TARGET_NEAR, NEAR = 0.99, 0.01  # at most 1 cm off, at least 99 % succeed
# From here on the curve must be 0. Across the fingers the pads (2 cm wide) miss a 5 cm object
# 3.5 cm off; along them a finger opened to 4 cm lands on an object up to 6.5 cm off and, pushing
# it, can bring it between the pads: at 5 cm, 3 of 60 picks still held (measured, 2026-12-20)
FAR = 0.06


def shape_trials(shape: str, offsets: list[float], trials: int, seed: int) -> list[int]:
    """Successful picks per offset for one shape, in one world."""
    from knoxel.sim._quiet import pybullet as p
    from knoxel.scenario import Desk, SceneObject
    from knoxel.sim import Robot, World, derive_seed

    with World([Desk(id="d1", xy=[0.0, 0.0])]) as w:
        o = w.add_object(SceneObject(id="o", shape=shape, size=SIZE, rgb=[0.5, 0.5, 0.5], xy=[0.0, 0.0]), "d1")
        home = [0.0, 0.0, w.desk_top + o.half_height]
        w.settle(max_time=1.0)
        robot = Robot(w, "d1")
        wins = []
        for off in offsets:
            rng = np.random.default_rng(derive_seed(seed, "grasp", shape, round(off * 1000)))
            n = 0
            for _ in range(trials):
                a = rng.uniform(0.0, 2 * math.pi)
                z0 = w.pose("o").z
                robot.aim_offset = np.array([off * math.cos(a), off * math.sin(a)])
                robot.pick("o")
                n += int(robot.holding == "o" and w.pose("o").z - z0 >= w.params.lift_min / 2)
                robot.open_hand()
                p.resetBasePositionAndOrientation(o.body, home, [0, 0, 0, 1], physicsClientId=w.client)
                p.resetBaseVelocity(o.body, [0, 0, 0], [0, 0, 0], physicsClientId=w.client)
                w.rest.forget()  # put back from outside the physics, at rest on the desk
            wins.append(n)
            print(f"  {shape} {off * 100:.0f} cm: {n}/{trials}", file=sys.stderr, flush=True)
        return wins


def run(trials: int, offsets: list[float], seed: int, jobs: int = 1) -> dict:
    t0 = time.perf_counter()
    with ProcessPoolExecutor(jobs) as pool:
        per = dict(zip(SHAPES, pool.map(shape_trials, SHAPES, *zip(*[(offsets, trials, seed)] * len(SHAPES)))))
    total = [sum(per[s][i] for s in SHAPES) for i in range(len(offsets))]
    return dict(offsets_m=offsets, success_rate=[t / (trials * len(SHAPES)) for t in total], trials=trials,
                per_shape={s: [n / trials for n in per[s]] for s in SHAPES}, seconds=time.perf_counter() - t0)


HEADERS = ["aim offset", *SHAPES, "all shapes", "target", "met"]


def rows(r: dict) -> list[list[str]]:
    """The table: success per shape and over all shapes at each offset, beside the targets."""
    out = []
    for i, off in enumerate(r["offsets_m"]):
        rate = r["success_rate"][i]
        if off <= NEAR + 1e-9:
            target, met = f">= {TARGET_NEAR:.0%}", "yes" if rate >= TARGET_NEAR else "NO"
        elif off >= FAR - 1e-9:
            target, met = "0 % (outside the fingers)", "yes" if rate == 0 else "NO"
        else:
            target, met = "falls", "-"
        out.append([f"{off * 100:.0f} cm", *(f"{r['per_shape'][s][i]:.0%}" for s in SHAPES),
                    f"{r['success_rate'][i]:.1%}", target, met])
    return out


def curve(offsets: list[float], rates: list[float], width: int = 40) -> str:
    """An ASCII bar per offset."""
    return "\n".join(f"{o * 100:4.0f} cm |{'#' * round(r * width):<{width}}| {r * 100:5.1f} %"
                     for o, r in zip(offsets, rates))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20, help="picks per shape and offset")
    ap.add_argument("--offsets-cm", type=float, nargs="+", default=[0, 1, 2, 3, 4, 5, 6])
    ap.add_argument("--seed", type=int, default=0, help="seed of the aim directions")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (one shape each)")
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    args = ap.parse_args(argv)
    offsets = [c / 100 for c in args.offsets_cm]
    r = run(args.trials, offsets, args.seed, args.jobs)
    if args.json:
        print(json.dumps({k: r[k] for k in ("offsets_m", "success_rate", "trials")}))
        return
    print(f"grasp: {args.trials} picks per shape and offset, random aim directions, {r['seconds']:.0f} s\n")
    print_table(HEADERS, rows(r))
    print("\n" + curve(offsets, r["success_rate"]))


if __name__ == "__main__":
    main()
