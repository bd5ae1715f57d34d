"""The benchmark suite (``make bench``): one table of where the time goes.

    python benchmarks/run_all.py [--data-root DIR] [--planner-timeout 30] [--search-sizes 100 1000]
                                 [--search-budget 20] [--skip-runs]

* ``knoxel run`` of both paper scenarios, per stage (seconds from the data dir's run records,
  ``DATA/runs/*.json``), cold (fresh data dir) and warm (rerun, every stage cached), and the
  whole command's wall time. The command's fixed cost (interpreter, imports, Prefect's temporary
  server) is measured by ``knoxel run ... --until simulate`` with everything cached.
* One downstream stage alone: ``knoxel stage concepts ... --set learn.place_decimals=4``.
* The simulator: realtime factor of the demonstrations and of the learning robot's execution,
  each against bare ``stepSimulation`` of the same world over the same simulated time
  (``bench_simulation.py``).
* The projection search, pruned against exhaustive (``bench_projection_search.py``, small sizes).
* The planners against each other on the paper's scenes (``bench_planners.py``), and the
  default planning chain on 10-80 objects over 2-8 desks with the cost gap to the best known
  plan (``bench_planners.py --scaling``); its issue-13 figures also go to the last table,
  "issue 13 targets" (figure, measured, target, met).
* A warm ``knoxel run`` on the shared background Prefect server beside a bare
  ``python -c "import prefect"`` measured in the same run (``bench_warm.py``).
* ``knoxel show plan`` beside a bare ``python -c`` that reads the same Parquet file with pandas,
  alternated in the same run (``bench_show.py``; target: at most 2x).
* Manipulation over many seeds (``bench_manipulation.py``): towers, pallets, the paper's
  scenarios, steps achieved by the simulator's truth and ``demo_steps``' agreement with it,
  printed as a second table (``--manipulation-seeds``, default 50; ``--manipulation-jobs``).
* The measured camera (``bench_camera.py``): position error against the truth on the shipped
  scenarios' demonstrations, by object and visible fraction, and the render cost per frame
  beside a bare ``getCameraImage`` (``--camera-scenarios``; empty: leave it out).
* The grasp (``bench_grasp.py``): picks of a cube, a cylinder and a prism aimed 0-6 cm off, the
  success rate per offset beside its targets (``--grasp-trials``, default 20; ``0`` leaves it out).
* The concept families: ``--family-count`` (default 100) generated scenarios end to end, the
  pass rate per family and the cause of each failure (``bench_families.py``; ``0`` leaves it out).

Every number is one run (no repetitions): the point is the orders of magnitude.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks import (  # noqa: E402
    bench_camera, bench_families, bench_grasp, bench_manipulation, bench_planners, bench_projection_search,
    bench_show, bench_simulation, bench_warm,
)
from benchmarks._table import print_table  # noqa: E402

SCENARIOS = ("experiment1", "experiment2")
KNOXEL = str(ROOT / ".venv" / "bin" / "knoxel")


def machine() -> str:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    ram = "?"
    try:
        kb = int(next(line for line in Path("/proc/meminfo").read_text().splitlines()
                      if line.startswith("MemTotal")).split()[1])
        ram = f"{kb / 1024 ** 2:.1f} GiB"
    except (OSError, StopIteration, ValueError):
        pass
    cpus = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip() or "?"
    return (f"{cpus} CPUs (nproc), {model}, {ram} RAM, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}")


def knoxel(*args: str) -> float:
    """Run one knoxel command; its wall time (s). A failure stops the suite with its stderr."""
    t0 = time.perf_counter()
    r = subprocess.run([KNOXEL, *args], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"knoxel {' '.join(args)} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    return wall


def latest_stages(data: Path) -> dict[str, dict]:
    """Stage name -> its record in the newest run record of the data dir."""
    runs = sorted((data / "runs").glob("*.json"))
    record = json.loads(runs[-1].read_text())
    return {s["stage"]: s for s in record["stages"]}


def stage_seconds(s: dict | None) -> str:
    if s is None:
        return "-"
    return f"{float(s.get('seconds') or 0.0):.2f}"


def stage_cell(cold: dict, warm: dict, name: str) -> str:
    c, w = cold.get(name), warm.get(name)
    state = (w or {}).get("state")
    tag = "" if state in (None, "Cached") else f" ({state})"
    return f"{stage_seconds(c)} / {stage_seconds(w)}{tag}"


def pipeline_rows(data_root: Path) -> list[list[str]]:
    res = {}
    for name in SCENARIOS:
        sc = str(ROOT / "scenarios" / f"{name}.yaml")
        data = data_root / name
        if data.exists():
            shutil.rmtree(data)
        r = dict(cold_wall=knoxel("run", sc, "--data", str(data)))
        r["cold"] = latest_stages(data)
        r["warm_wall"] = knoxel("run", sc, "--data", str(data))
        r["warm"] = latest_stages(data)
        r["until_wall"] = knoxel("run", sc, "--data", str(data), "--until", "simulate")
        r["until"] = latest_stages(data)
        r["stage_wall"] = knoxel("stage", "concepts", sc, "--data", str(data), "--set", "learn.place_decimals=4")
        r["stage"] = latest_stages(data)
        res[name] = r
        print(f"  knoxel run {name}: cold {r['cold_wall']:.1f} s, warm {r['warm_wall']:.1f} s", file=sys.stderr, flush=True)
    order = list(res[SCENARIOS[0]]["cold"])
    for name in SCENARIOS[1:]:
        order += [s for s in res[name]["cold"] if s not in order]
    rows = [["knoxel run, per stage", s, *(stage_cell(res[n]["cold"], res[n]["warm"], s) for n in SCENARIOS),
             "s, cold / warm (run records)"] for s in order]
    sums = [sum(float(x.get("seconds") or 0) for x in res[n]["cold"].values()) for n in SCENARIOS]
    wsums = [sum(float(x.get("seconds") or 0) for x in res[n]["warm"].values()) for n in SCENARIOS]
    rows.append(["knoxel run", "sum of stages", *(f"{c:.2f} / {w:.2f}" for c, w in zip(sums, wsums)), "s, cold / warm"])
    rows.append(["knoxel run", "whole command (wall)",
                 *(f"{res[n]['cold_wall']:.1f} / {res[n]['warm_wall']:.1f}" for n in SCENARIOS), "s, cold / warm"])
    rows.append(["knoxel run", "fixed cost: `--until simulate`, cached",
                 *(f"{res[n]['until_wall']:.1f}" for n in SCENARIOS),
                 "s wall: interpreter, imports, the flow on the shared server"])
    rows.append(["knoxel stage", "concepts alone, learn.place_decimals=4",
                 *(f"{res[n]['stage_wall']:.1f} (stage {stage_seconds(res[n]['stage'].get('concepts'))})"
                   for n in SCENARIOS), "s wall (stage seconds)"])
    return rows


def simulation_rows(targets: list[list[str]] | None = None) -> list[list[str]]:
    """The robots of both paper scenarios beside bare stepSimulation; issue 13's figures into ``targets``."""
    ms = [bench_simulation.measure(ROOT / "scenarios" / f"{n}.yaml") for n in SCENARIOS]
    if targets is not None:
        targets += bench_simulation.target_rows(ms, bench_simulation.measure_make_demo())
    rows = []
    for what in ("demonstrations", "execution"):
        rs = [m[what] for m in ms]
        rows += [
            ["simulation", f"{what}: sim s / wall s", *(f"{r['sim']:.1f} / {r['wall']:.2f}" for r in rs), "s"],
            ["simulation", f"{what}: x realtime", *(f"{r['realtime']:.1f}" for r in rs), "x realtime"],
            ["simulation", f"{what}: bare stepSimulation, x realtime", *(f"{r['bare_realtime']:.1f}" for r in rs),
             f"x realtime, same sim time ({rs[0]['steps']} / {rs[1]['steps']} steps at 240 Hz), settled world"],
            ["simulation", f"{what}: full / bare wall time", *(f"{r['ratio']:.2f}" for r in rs),
             "robot, IK, recording over the physics, less what resting objects save"],
        ]
    return rows


def search_rows(sizes: list[int], budget: float) -> list[list[str]]:
    rows = bench_projection_search.run(sizes, budget, echo=False)
    out = []
    for i in range(0, len(rows), 2):
        p, e = rows[i], rows[i + 1]
        out.append(["projection search", f"synthetic m={p['m']}, regime {p['regime']}", "-", "-",
                    f"pruned {p['seconds']} s ({p['linkages']} linkages, {p['result']}) vs exhaustive "
                    f"{e['seconds']} s ({e['linkages']} linkages, {e['result']})"])
    return out


def planner_rows(timeout: float) -> list[list[str]]:
    per = {}
    for name in SCENARIOS:
        for r in bench_planners.run(name, *bench_planners.paper_scene(name), bench_planners.PLANNERS, timeout, echo=False):
            per.setdefault(r["planner"], {})[name] = r
    rows = []
    for planner, by in per.items():
        cell = lambda r: f"{r['time']} s, cost {r['cost']}, {r['length']} actions" if r["cost"] != "-" else r["time"]  # noqa: E731
        rows.append(["planners (paper scenes)", planner, *(cell(by[n]) for n in SCENARIOS),
                     f"planning time; timeout {timeout:g} s; formulas " + "/".join(by[n]["formulas"] for n in SCENARIOS)])
    return rows


def scaling_rows(scaling: list[dict]) -> list[list[str]]:
    out = []
    for r in scaling:
        out.append(["planning chain (default)", f"{r['objects']} objects, {r['desks']} desks", "-", "-",
                     f"{r['total']} s wall (build {r['build']} + plan and validate {r['wall']}), {r['ground']} ground actions, "
                     f"{r['planner']}, proven optimal {r['optimal']}, cost {r['cost']}, best known {r['best']}, gap {r['gap']}, "
                     f"lower bound {r['bound']}, load {r['load']}" + (f"; target {r['target']}" if r["target"] != "-" else "")])
    return out


def warm_rows(m: dict) -> list[list[str]]:
    return [[b, c, v, "-", u] for b, c, v, u in bench_warm.rows(m)]


def _show(data_root: Path | None) -> dict:
    """bench_show on the cold run's experiment1 data dir when there is one, else on a fresh one."""
    data = (data_root / "experiment1") if data_root is not None else None
    if data is not None and (data / "plan").is_dir():
        return bench_show.measure(data)
    tmp = Path(tempfile.mkdtemp(prefix="knoxel-show-"))
    try:
        return bench_show.measure(bench_show.make_data(tmp))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data-root", type=Path, default=None, help="where the fresh data dirs go (default: a temp dir)")
    ap.add_argument("--planner-timeout", type=float, default=30.0)
    ap.add_argument("--search-sizes", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--search-budget", type=float, default=20.0)
    ap.add_argument("--skip-runs", action="store_true", help="leave out the `knoxel run` timings")
    ap.add_argument("--manipulation-seeds", type=int, default=50, help="seeds per manipulation case (0: leave out)")
    ap.add_argument("--manipulation-jobs", type=int, default=1, help="worker processes for the manipulation cases")
    ap.add_argument("--camera-scenarios", default=bench_camera.ALL,
                    help="scenarios for the camera benchmark, comma separated ('': leave it out)")
    ap.add_argument("--grasp-trials", type=int, default=20, help="picks per shape and aim offset (0: leave out)")
    ap.add_argument("--family-count", type=int, default=100,
                    help="generated scenarios for the family benchmark (0: leave it out)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows: list[list[str]] = []
    targets: list[list[str]] = []  # issue 13's figures beside their targets: [figure, measured, target, met]
    if not args.skip_runs:
        root = args.data_root or Path(tempfile.mkdtemp(prefix="knoxel-bench-"))
        rows += pipeline_rows(root)
    print("  simulation ...", file=sys.stderr, flush=True)
    rows += simulation_rows(targets)
    print("  projection search ...", file=sys.stderr, flush=True)
    rows += search_rows(args.search_sizes, args.search_budget)
    print("  planners ...", file=sys.stderr, flush=True)
    rows += planner_rows(args.planner_timeout)
    print("  planning chain, 10-80 objects ...", file=sys.stderr, flush=True)
    scaling = bench_planners.scaling([10, 20, 40, 80], [2, 4, 8], min(args.planner_timeout, 10.0), echo=False)
    rows += scaling_rows(scaling)
    targets += bench_planners.target_rows(scaling)
    print("  warm run on the shared server ...", file=sys.stderr, flush=True)
    warm = bench_warm.measure()
    rows += warm_rows(warm)
    targets += bench_warm.target_rows(warm)
    print("  knoxel show beside a bare pandas read ...", file=sys.stderr, flush=True)
    shown = _show(None if args.skip_runs else root)
    rows += [[b, c, v, "-", u] for b, c, v, u in bench_show.rows(shown)]
    targets += bench_show.target_rows(shown)
    print(f"machine: {machine()}")
    print(f"suite wall time: {time.perf_counter() - t0:.0f} s\n")
    print_table(["benchmark", "case", *SCENARIOS, "unit / notes"], rows)
    print("\nissue 13 targets:\n")
    print_table(["figure", "measured", "target", "met"], targets)
    if args.manipulation_seeds > 0:
        print("  manipulation ...", file=sys.stderr, flush=True)
        results = bench_manipulation.run(args.manipulation_seeds, jobs=args.manipulation_jobs)
        print(f"\nmanipulation, {args.manipulation_seeds} seeds per case:\n")
        print_table(bench_manipulation.HEADERS, bench_manipulation.rows(results))
    if args.camera_scenarios:
        print("  measured camera ...", file=sys.stderr, flush=True)
        print("\nmeasured camera against the truth (bench_camera.py):")
        bench_camera.print_tables(bench_camera.run(args.camera_scenarios.split(","), [(320, 240)],
                                                   bench_camera.VisionParams().fps))
    if args.grasp_trials > 0:
        print("  grasp ...", file=sys.stderr, flush=True)
        offsets = [c / 100 for c in range(7)]
        grasp = bench_grasp.run(args.grasp_trials, offsets, 0, jobs=args.manipulation_jobs)
        print(f"\ngrasp, {args.grasp_trials} picks per shape and aim offset (random directions), "
              f"{grasp['seconds']:.0f} s:\n")
        print_table(bench_grasp.HEADERS, bench_grasp.rows(grasp))
        print("\n" + bench_grasp.curve(offsets, grasp["success_rate"]))
    if args.family_count > 0:
        print("  concept families ...", file=sys.stderr, flush=True)
        root = args.data_root or Path(tempfile.mkdtemp(prefix="knoxel-bench-"))
        fam_rows, summary = bench_families.run(args.family_count, 1, None, root / "families", echo=False)
        print(f"\nconcept families: {summary['runs']} generated scenarios end to end in {summary['seconds']:.0f} s")
        print_table(["family", "scenarios", "passed", "pass rate", "target met (>= 90 %, all >= 95 %)"], fam_rows)
        for fam, name, why in summary["failures"]:
            print(f"- {name} ({fam}): {why}")


if __name__ == "__main__":
    main()
