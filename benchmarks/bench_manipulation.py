"""Manipulation that holds up: demonstrations over many seeds, judged by the simulator's truth.

Run: ``python benchmarks/bench_manipulation.py [--seeds 50] [--jobs 1] [--cases tower4 tower5 pallet1 ...]``.

Cases (each over seeds 1..N): four- and five-level towers of random cubes, cylinders and prisms
of 4.5-5.5 cm (``knoxel.sim.trials.tower_trial``), pallets of capacity 1 to 8 filled with as many
random objects (``pallet_trial``), and the paper's two scenarios with their seed replaced.

For every demonstration step the benchmark judges from the recorded true poses, with its own
geometry (face centroids, the pallet's inner walls, the goal spot), whether the step's relation
holds a second after the step came to rest and at the end of the demonstration. It prints

* steps physically achieved (by that judgement, at the end): target >= 99 %;
* agreement of ``demo_steps`` (``succeeded``, ``held_at_end``) with that judgement: target every case;
* the bare baseline, measured in the same run: the share of demonstrations whose *first*
  attempt succeeded (what the demonstrator achieved before it learnt to notice and re-record),
  and the attempts per demonstration.

A demonstration that fails in every attempt (``DemonstrationFailed``) counts all its steps as
not achieved; it records no ``demo_steps`` (the run stops), so agreement is over recorded steps.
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
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._table import print_table  # noqa: E402

TARGET_ACHIEVED = 0.99
CASES = ("tower4", "tower5", *(f"pallet{c}" for c in range(1, 9)), "experiment1", "experiment2")
XY_TOL, Z_TOL = 0.02, 0.006  # m: the simulator's own tolerances for on/in/at, restated here
WALL = 0.01  # m: pallet wall and floor thickness (SimParams.pallet_wall)


def scenario_for(case: str, seed: int):
    from knoxel.scenario import load_scenario
    from knoxel.sim.trials import pallet_trial, tower_trial

    if case.startswith("tower"):
        return tower_trial(seed, int(case[5:]))
    if case.startswith("pallet"):
        return pallet_trial(seed, int(case[6:]))
    return load_scenario(ROOT / "scenarios" / f"{case}.yaml").model_copy(update={"seed": seed})


def _support_xy(pose: pd.Series, obj: pd.Series) -> np.ndarray:
    """Top-face centroid: a prism's triangle centroid lies size_y / 6 off its bbox centre (body -y)."""
    xy = np.array([pose.x, pose.y], float)
    if obj["shape"] != "prism":
        return xy
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return xy + np.array([s * obj.size_y / 6, -c * obj.size_y / 6])


def holds(step: pd.Series, poses: pd.DataFrame, objs: pd.DataFrame, goal_xy, desk_top: float) -> bool:
    """The step's relation in one frame of true poses, by independent geometry."""
    a, o = poses.loc[step.source_id], objs.loc[step.source_id]
    bottom = a.z - o.size_z / 2
    if step.action == "stack":
        b, ob = poses.loc[step.target_id], objs.loc[step.target_id]
        return bool(np.linalg.norm(_support_xy(a, o) - _support_xy(b, ob)) <= XY_TOL
                    and abs(bottom - (b.z + ob.size_z / 2)) <= Z_TOL)
    if step.action == "put":
        b, ob = poses.loc[step.target_id], objs.loc[step.target_id]
        c, s = math.cos(b.yaw), math.sin(b.yaw)
        dx, dy = a.x - b.x, a.y - b.y
        u, v = c * dx + s * dy, -s * dx + c * dy
        r = min(o.size_x, o.size_y) / 2
        return bool(abs(u) + r <= ob.size_x / 2 - WALL + 0.003 and abs(v) + r <= ob.size_y / 2 - WALL + 0.003
                    and abs(bottom - (b.z - ob.size_z / 2 + WALL)) <= Z_TOL)
    return bool(math.dist((a.x, a.y), goal_xy) <= XY_TOL and abs(bottom - desk_top) <= Z_TOL)


def judge(scenario, case: str, seed: int) -> dict:
    """Simulate one scenario's demonstrations and judge every step by the true poses."""
    from knoxel.scenario import Move
    from knoxel.sim import SimParams, simulate_demonstration
    from knoxel.sim.demonstrate import DemonstrationFailed

    params = SimParams()
    out = dict(case=case, seed=seed, steps=0, achieved=0, recorded=0, agree=0, demos=0, first_ok=0, attempts=0, failed=[])
    for i, demo in enumerate(scenario.demonstrations):
        out["demos"] += 1
        out["steps"] += len(demo.steps)
        try:
            rec = simulate_demonstration(scenario, i, params)
        except DemonstrationFailed as e:
            out["attempts"] += e.attempts
            out["failed"].append(f"{case} seed {seed}: {e.line()}")
            continue
        ds = rec.demo_steps.reset_index(drop=True)
        out["recorded"] += len(ds)
        att = int(ds.attempts.max())
        out["attempts"] += att
        out["first_ok"] += att == 1
        objs = rec.objects.set_index("object_id")
        tp = rec.true_poses
        times = np.sort(tp.time.unique())
        desk = scenario.desk(demo.desk)
        end = tp[tp.time == times[-1]].set_index("object_id")
        for k, step in ds.iterrows():
            spec = demo.steps[k]
            goal = (desk.xy[0] + spec.to[0], desk.xy[1] + spec.to[1]) if isinstance(spec, Move) else None
            t_check = times[min(np.searchsorted(times, step.t_rest + 1.0), len(times) - 1)]
            then = tp[tp.time == t_check].set_index("object_id")
            at_rest = holds(step, then, objs, goal, params.desk_height)
            at_end = holds(step, end, objs, goal, params.desk_height)
            out["achieved"] += at_end
            out["agree"] += (bool(step.succeeded) == at_rest) and (bool(step.held_at_end) == at_end)
    return out


def _one(job: tuple[str, int]) -> dict:
    case, seed = job
    return judge(scenario_for(case, seed), case, seed)


def run(seeds: int, cases=CASES, jobs: int = 1, echo: bool = True, log: Path | None = None,
        first_seed: int = 1) -> list[dict]:
    """Every case over seeds ``first_seed``..``seeds`` (seed-major, so a cut-short run covers every
    case); ``log``: a JSON-lines file each result is appended to as it comes."""
    work = [(c, s) for s in range(first_seed, seeds + 1) for c in cases]
    t0 = time.perf_counter()
    results = []
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            for r in pool.map(_one, work):
                results.append(r)
                _log(log, r)
                if echo:
                    print(f"  {r['case']} seed {r['seed']}: {r['achieved']}/{r['steps']} steps", file=sys.stderr, flush=True)
    else:
        for w in work:
            r = _one(w)
            results.append(r)
            _log(log, r)
            if echo:
                print(f"  {r['case']} seed {r['seed']}: {r['achieved']}/{r['steps']} steps", file=sys.stderr, flush=True)
    if echo:
        print(f"  {len(work)} scenarios in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return results


def _log(path: Path | None, r: dict) -> None:
    if path is not None:
        with open(path, "a") as f:
            f.write(json.dumps(r) + "\n")


def rows(results: list[dict]) -> list[list[str]]:
    df = pd.DataFrame(results)
    out = []
    for case, g in df.groupby("case", sort=False):
        steps, ach, agree, recorded = int(g.steps.sum()), int(g.achieved.sum()), int(g.agree.sum()), int(g.recorded.sum())
        demos = int(g.demos.sum())
        out.append([case, str(g.seed.nunique()), f"{ach}/{steps} ({100 * ach / steps:.1f} %)",
                    "yes" if ach >= TARGET_ACHIEVED * steps else "NO",
                    f"{agree}/{recorded}" + ("" if agree == recorded else " NO"),
                    f"{int(g.first_ok.sum())}/{demos}", f"{g.attempts.sum() / demos:.2f}",
                    str(sum(len(f) for f in g.failed))])
    return out


HEADERS = ["case", "seeds", "steps achieved (truth, end)", ">= 99 %", "demo_steps agrees (recorded steps)",
           "baseline: 1st attempt ok", "attempts / demo", "demos failed"]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50, help="seeds 1..N per case (default 50)")
    ap.add_argument("--first-seed", type=int, default=1,
                    help="start at this seed (to extend an earlier log; tabulate both with --from-log)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    ap.add_argument("--log", type=Path, default=None, help="append each result to this JSON-lines file")
    ap.add_argument("--from-log", type=Path, nargs="+", default=None, help="only tabulate the results of such a file")
    args = ap.parse_args(argv)
    if args.from_log is not None:
        results = [json.loads(line) for f in args.from_log for line in f.read_text().splitlines() if line.strip()]
        print(f"{len({r['seed'] for r in results})} seeds; per case: "
              + ", ".join(f"{c} {sum(r['case'] == c for r in results)}" for c in dict.fromkeys(r['case'] for r in results)))
    else:
        results = run(args.seeds, args.cases, args.jobs, log=args.log, first_seed=args.first_seed)
    print_table(HEADERS, rows(results))
    for r in results:
        for line in r["failed"]:
            print(line)


if __name__ == "__main__":
    main()
