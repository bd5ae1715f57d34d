"""Planning time and plan cost per planner: the paper's scenes and generated sorting problems.

    python benchmarks/bench_planners.py [--timeout 30] [--planners symk,fast-downward,...]
    python benchmarks/bench_planners.py --scaling [--objects 10,20,40,80] [--desks 2,4,8]

``--scaling``: the default planning chain (``PlanningParams()``: SymK within its optimal budget
unless the task is above the size limit, else LAMA) on every objects x desks scene: the time to
build the task from the scene table (perceived state, goals, PDDL) and the time to plan and
validate, their sum beside the target (a validated plan within 10 s at 80 objects and 8 desks),
the task's ground actions, the planner whose plan it is, whether it is proven optimal, and its
cost against the best plan known for the scene: the cheapest of the default's and of each single
planner given ``--timeout`` seconds. The 1-min load average is printed beside each row: the
machine is shared, and the CPU seconds say how much of the wall time was waiting for a core.

Generated problems: N objects (half cubes, half cylinders, random colours) spread over D desks,
a bright and a dark pallet of capacity N/4 each on the first desk, the concepts of experiment 2
(cubes into the bright pallet, cylinders into the dark one), so formula 4 applies; the robot
starts at the first desk. Every run has the same wall-clock limit; a run that exceeds it is
shown as "timeout". Every plan shown was validated against the numeric, quantified problem.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._table import print_table  # noqa: E402
from knoxel.planning.errors import PlanningError  # noqa: E402
from knoxel.planning.params import PlanningParams  # noqa: E402
from knoxel.planning.planners import PLANNERS, solve  # noqa: E402
from knoxel.planning.size import ground_actions  # noqa: E402
from knoxel.planning.task import build_task  # noqa: E402
from knoxel.scenario import load_scenario  # noqa: E402

DESK_TOP = 0.75
COLOURS = [(0.85, 0.10, 0.10), (0.10, 0.70, 0.20), (0.10, 0.20, 0.85), (0.95, 0.85, 0.10)]
SORT_CONCEPTS = [({"shape": "cube"}, {"instance_of": "bright_pallet"}, "in"),
                 ({"shape": "cylinder"}, {"instance_of": "dark_pallet"}, "in")]
PAPER_CONCEPTS = {
    "experiment1": [({"color": "yellow"}, {"color": "green"}, "on"), ({"color": "red"}, {"color": "yellow"}, "on")],
    "experiment2": SORT_CONCEPTS,
}


def concepts(rows) -> pd.DataFrame:
    import json

    return pd.DataFrame([dict(concept_id=i, cluster_id=i, relation=r, source=json.dumps(s), target=json.dumps(t), words="")
                         for i, (s, t, r) in enumerate(rows)])


def paper_scene(name: str):
    sc = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    rows = []
    for o in sc.reproduction.objects:
        d = sc.desk(o.desk)
        ex, ey, ez = o.extent
        rows.append(dict(object_id=o.id, desk=o.desk, shape=o.shape, instance_of=o.instance_of, size_x=ex, size_y=ey,
                         size_z=ez, capacity=o.capacity, r=o.rgb[0], g=o.rgb[1], b=o.rgb[2],
                         x=d.xy[0] + o.xy[0], y=d.xy[1] + o.xy[1], z=DESK_TOP + ez / 2))
    df = pd.DataFrame(rows)
    df["capacity"] = df["capacity"].astype("Int64")
    return df, sc.reproduction.robot.desk, {d.id: tuple(d.xy) for d in sc.desks}, concepts(PAPER_CONCEPTS[name])


def sorting_scene(n: int, desks: int, seed: int = 0):
    rng = random.Random(seed)
    origins = {f"desk{k + 1}": (2.5 * k, 0.0) for k in range(desks)}
    rows = []
    for name, x, rgb, cls in (("bright_pallet_a", -0.3, (0.92, 0.92, 0.88), "bright_pallet"),
                              ("dark_pallet_b", 0.3, (0.15, 0.15, 0.18), "dark_pallet")):
        rows.append(dict(object_id=name, desk="desk1", shape="pallet", instance_of=cls, size_x=0.3, size_y=0.22,
                         size_z=0.05, capacity=n // 4, r=rgb[0], g=rgb[1], b=rgb[2], x=x, y=0.0, z=DESK_TOP + 0.025))
    for i in range(n):
        desk = f"desk{i % desks + 1}"
        slot = i // desks
        shape = "cube" if i % 2 == 0 else "cylinder"
        rgb = rng.choice(COLOURS)
        ox, oy = origins[desk]
        x = ox - 0.45 + 0.09 * (slot % 11)
        y = oy + (0.28, 0.19, -0.19, -0.28)[slot // 11 % 4]  # rows clear of the pallets at y = 0
        rows.append(dict(object_id=f"{shape}_{i}", desk=desk, shape=shape, instance_of=f"{shape}_{i}", size_x=0.05,
                         size_y=0.05, size_z=0.05, capacity=None, r=rgb[0], g=rgb[1], b=rgb[2], x=x, y=y, z=DESK_TOP + 0.025))
    df = pd.DataFrame(rows)
    df["capacity"] = df["capacity"].astype("Int64")
    return df, "desk1", origins, concepts(SORT_CONCEPTS)


HEADERS = ["problem", "formulas", "planner", "planning time (s)", "cost", "length", "wall incl. validation (s)"]


def run(label: str, scene, robot, origins, cs, planners, timeout: float, echo: bool = True) -> list[dict]:
    task = build_task(scene, cs, robot, desk_origins=origins)
    out = []
    for planner in planners:
        params = PlanningParams(planner=planner, timeout=timeout, diagnosis_timeout=0.5, fallback="none")
        start = time.perf_counter()
        try:
            plan = solve(task, params)
            row = dict(time=f"{plan.planning_time.iloc[0]:.2f}", cost=f"{plan.cost.sum():g}", length=len(plan))
        except PlanningError as e:
            row = dict(time="timeout" if "timed out" in e.message else "failed", cost="-", length="-")
        row = dict(problem=label, formulas="/".join(task.goals_table.formula), planner=planner, **row,
                   wall=f"{time.perf_counter() - start:.1f}")
        if echo:
            print(" | ".join(str(v) for v in row.values()), flush=True)
        out.append(row)
    return out


TARGET_SECONDS = 10.0  # a validated plan at 80 objects and 8 desks (issue 13)
SCALING_HEADERS = ["objects", "desks", "ground actions", "build s", "plan + validate s (cpu)", "total s", "planner",
                   "proven optimal", "cost", "best known", "gap", "lower bound", "target", "load"]


def sorting_lower_bound(scene: pd.DataFrame, costs=None) -> float:
    """A cost no plan of a ``sorting_scene`` can beat, computed from the scene alone.

    Both pallets and the robot are on desk1 and the hand holds one object: every object put
    into a pallet costs a pick and a place, and every one fetched from another desk a trip
    there and back (two moves). The cheapest choice fetches only what desk1 cannot supply.
    """
    costs = costs or PlanningParams().costs
    total = 0.0
    for instance, shape in (("bright_pallet", "cube"), ("dark_pallet", "cylinder")):
        cap = int(scene.loc[scene.instance_of == instance, "capacity"].iloc[0])
        local = int(((scene["shape"] == shape) & (scene["desk"] == "desk1")).sum())
        total += cap * (costs.pick + costs.place) + 2 * costs.move * max(0, cap - local)
    return total


def _cpu() -> float:
    """CPU seconds of this process and its finished children (the planners): on a shared
    machine the wall time is this plus the time spent waiting for a core."""
    import resource

    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _cost(task, params) -> tuple[float | None, float, pd.DataFrame | None, float]:
    start, cpu = time.perf_counter(), _cpu()
    try:
        plan = solve(task, params)
    except PlanningError:
        return None, time.perf_counter() - start, None, _cpu() - cpu
    return float(plan.cost.sum()), time.perf_counter() - start, plan, _cpu() - cpu


def scaling(objects: list[int], desks: list[int], timeout: float, echo: bool = True) -> list[dict]:
    """One row per scene: the default chain against the best plan any planner found."""
    out = []
    for n in objects:
        for d in desks:
            scene, robot, origins, cs = sorting_scene(n, d)
            start = time.perf_counter()
            task = build_task(scene, cs, robot, desk_origins=origins)
            build = time.perf_counter() - start
            cost, wall, plan, cpu = _cost(task, PlanningParams())
            total = build + wall
            known = {"default": cost}
            for planner in PLANNERS:
                known[planner] = _cost(task, PlanningParams(planner=planner, timeout=timeout, fallback="none",
                                                            diagnosis_timeout=0.001))[0]
            found = {k: v for k, v in known.items() if v is not None}
            best = min(found.values()) if found else None
            by = ",".join(k for k, v in found.items() if v == best)
            gap = "-" if cost is None or not best else f"{100 * (cost - best) / best:.0f}%"
            bound = sorting_lower_bound(scene)
            target = "-" if (n, d) != (80, 8) else ("met" if cost is not None and total <= TARGET_SECONDS else "MISSED") + \
                f" (<= {TARGET_SECONDS:g} s)"
            row = dict(objects=n, desks=d, ground=ground_actions(task), build=f"{build:.1f}", wall=f"{wall:.1f} (cpu {cpu:.1f})",
                       total=f"{total:.1f}", planner=plan.planner.iloc[0] if plan is not None else "failed",
                       optimal=str(bool(plan.optimal.iloc[0])) if plan is not None else "-",
                       cost=f"{cost:g}" if cost is not None else "-", best=f"{best:g} ({by})" if best else "-",
                       gap=gap, bound=f"{bound:g}" + (f" (cost +{100 * (cost - bound) / bound:.0f}%)" if cost is not None else ""),
                       target=target, load=f"{os.getloadavg()[0]:.1f}")
            if echo:
                print(" | ".join(str(v) for v in row.values()), flush=True)
            out.append(row)
    return out


def paper_default_chain() -> dict[str, pd.DataFrame]:
    """The default chain's plan on each paper scene (they must stay SymK's, proven optimal)."""
    out = {}
    for name in PAPER_CONCEPTS:
        scene, robot, origins, cs = paper_scene(name)
        out[name] = solve(build_task(scene, cs, robot, desk_origins=origins), PlanningParams())
    return out


def target_rows(scaling_rows: list[dict], paper: dict[str, pd.DataFrame] | None = None) -> list[list[str]]:
    """Issue 13's planning figures as ``[figure, measured, target, "yes"/"no"]``.

    ``scaling_rows``: ``scaling(...)``'s rows (must include 80 objects over 8 desks);
    ``paper``: ``paper_default_chain()`` (measured here when not given).
    """
    paper = paper if paper is not None else paper_default_chain()
    out = []
    big = next((r for r in scaling_rows if (r["objects"], r["desks"]) == (80, 8)), None)
    if big is None:
        out.append(["planning: validated plan, 80 objects over 8 desks", "not measured", f"<= {TARGET_SECONDS:g} s", "no"])
    else:
        ok = big["planner"] != "failed" and float(big["total"]) <= TARGET_SECONDS
        out.append(["planning: validated plan, 80 objects over 8 desks (build + plan + validate, wall)",
                    f"{big['total']} s ({big['planner']}, load {big['load']})", f"<= {TARGET_SECONDS:g} s",
                    "yes" if ok else "no"])
        out.append(["planning: cost gap to the best known plan, 80 objects over 8 desks",
                    f"{big['gap']} (cost {big['cost']}, best {big['best']}, lower bound {big['bound']})", "printed",
                    "yes" if big["gap"] != "-" else "no"])
    solved = sum(1 for r in scaling_rows if r["planner"] != "failed")
    ns, ds = sorted({r["objects"] for r in scaling_rows}), sorted({r["desks"] for r in scaling_rows})
    sizes = f"{','.join(map(str, ns))} objects over {','.join(map(str, ds))} desks"
    out.append([f"planning: validated plan at {sizes}", f"{solved}/{len(scaling_rows)} scenes",
                f"{len(scaling_rows)}/{len(scaling_rows)}", "yes" if solved == len(scaling_rows) else "no"])
    for name, plan in paper.items():
        planner, optimal = plan.planner.iloc[0], bool(plan.optimal.iloc[0])
        out.append([f"planning: {name}, default chain", f"{planner}, proven optimal {optimal}, cost {plan.cost.sum():g}, "
                    f"{plan.planning_time.iloc[0]:.1f} s", "symk, proven optimal",
                    "yes" if planner == "symk" and optimal else "no"])
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=30.0, help="wall-clock limit per planner run (s)")
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--sizes", default="20x2,40x4,80x8", help="objects x desks, comma-separated")
    ap.add_argument("--scaling", action="store_true", help="the default chain on objects x desks scenes")
    ap.add_argument("--objects", default="10,20,40,80")
    ap.add_argument("--desks", default="2,4,8")
    args = ap.parse_args(argv)
    if args.scaling:
        print(" | ".join(SCALING_HEADERS))
        rows = scaling([int(v) for v in args.objects.split(",")], [int(v) for v in args.desks.split(",")], args.timeout)
        print()
        print_table(SCALING_HEADERS, [list(r.values()) for r in rows])
        print("\nissue 13 targets:\n")
        print_table(["figure", "measured", "target", "met"], target_rows(rows))
        return
    planners = args.planners.split(",")
    rows = []
    print(" | ".join(HEADERS))
    for name in ("experiment1", "experiment2"):
        rows += run(name, *paper_scene(name), planners, args.timeout)
    for size in args.sizes.split(","):
        n, d = (int(v) for v in size.split("x"))
        rows += run(f"sort-{n}obj-{d}desks", *sorting_scene(n, d), planners, args.timeout)
    print()
    print_table(HEADERS, [list(r.values()) for r in rows])


if __name__ == "__main__":
    main()
