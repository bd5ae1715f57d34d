"""Speed of the simulated robots: the demonstrations and the learning robot's execution.

Run: ``python benchmarks/bench_simulation.py [SCENARIO.yaml ...]`` (default: both paper
experiments). For each scenario it prints the simulated seconds, wall seconds and realtime
factor of ``simulate_demonstrations`` and of the learning robot executing the plan the
planner makes for the paper's concepts (``execute_plan``, the real replanner), each beside
the wall time of as many bare ``stepSimulation`` calls in the same settled world (every
object simulated, nothing skipped), measured in the same run: the ratio full / bare is the
overhead of the robot, IK and recording over the physics alone, less what the resting
objects save (``knoxel.sim.rest``). Beside wall time it gives CPU time, which a machine shared
with other jobs inflates less. ``--reference`` measures with ``SimParams(fast_rest=False)``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pybullet as p  # noqa: E402

from benchmarks._table import print_table  # noqa: E402
from knoxel.execution import execute_plan  # noqa: E402
from knoxel.scenario import load_scenario  # noqa: E402
from knoxel.sim import (  # noqa: E402
    Body, SimParams, build_demo_world, build_reproduction, derive_seed, perceive_scene, simulate_demonstrations,
)
from tests.execution.plans import EXP1_CONCEPTS, EXP2_CONCEPTS, RealReplanner  # noqa: E402

CONCEPTS = {"experiment1": EXP1_CONCEPTS, "experiment2": EXP2_CONCEPTS}  # what the learner learns from them
TARGETS = {"execution": 30.0, "demonstrations": 20.0}  # issue 13: x realtime, experiment 2
MAX_RATIO = 1.5  # issue 13: full / bare wall time
# issue 19: s wall, `make demo` after set-up, with the measured camera and the physical grasp (issue
# 13's 35 s was for the oracle camera and the welded grasp)
MAKE_DEMO = 45.0
KNOXEL = ROOT / ".venv" / "bin" / "knoxel"


class Clock:
    """Wall and CPU seconds of a block (CPU time: what the run would take on a core of its own)."""

    def __enter__(self) -> "Clock":
        self.w0, self.c0 = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc) -> None:
        self.wall, self.cpu = time.perf_counter() - self.w0, time.process_time() - self.c0


def bare_seconds(world, steps: int) -> Clock:
    """Wall and CPU seconds of ``steps`` bare ``stepSimulation`` calls of ``world`` (every body simulated)."""
    with Clock() as c:
        for _ in range(steps):
            p.stepSimulation(physicsClientId=world.client)
    return c


def _row(what: str, sim: float, run: Clock, bare: Clock, hz: float, modes=None) -> dict:
    return dict(what=what, sim=sim, wall=run.wall, bare=bare.wall, steps=int(round(sim * hz)),
                realtime=sim / run.wall, bare_realtime=sim / bare.wall, ratio=run.wall / bare.wall,
                cpu_realtime=sim / run.cpu, cpu_ratio=run.cpu / bare.cpu, modes=dict(modes or {}))


def measure_demonstrations(path: str | Path, params: SimParams) -> dict:
    """The demonstrations against bare physics in the settled world of demonstration 0."""
    scenario = load_scenario(path)
    with Clock() as run:
        record = simulate_demonstrations(scenario, params)
    sim = float(record.true_poses.groupby("demo")["time"].max().sum())
    with build_demo_world(scenario, 0, params) as world:
        bare = bare_seconds(world, int(round(sim * params.physics_hz)))
    return dict(_row("demonstrations", sim, run, bare, params.physics_hz), scenario=scenario.name)


def measure_execution(path: str | Path, params: SimParams) -> dict:
    """The learning robot executing the planner's plan for the paper's concepts, against bare
    physics in the settled reproduction world. The plan is made before the clock starts."""
    scenario = load_scenario(path)
    replan = RealReplanner(scenario, CONCEPTS[scenario.name])
    with build_reproduction(scenario, params) as world:
        scene = perceive_scene(world, scenario.vision.sigma, derive_seed(scenario.seed, "bench", "plan"))
        plan = replan(scene, scenario.reproduction.robot.desk, None)
        t_sim = world.time
        with Clock() as run:
            result = execute_plan(Body(world, world.robot), plan, replan, sigma=scenario.vision.sigma,
                                  seed=derive_seed(scenario.seed, "execute"), fps=scenario.vision.fps)
        sim = world.time - t_sim
        modes = {m.value: n for m, n in world.rest.counts.items()}
    if not result.completed:
        sys.exit(f"bench_simulation: {scenario.name}: execution did not complete: {result.failure}")
    with build_reproduction(scenario, params) as world:
        bare = bare_seconds(world, int(round(sim * params.physics_hz)))
    return dict(_row("execution", sim, run, bare, params.physics_hz, modes), scenario=scenario.name,
                plan_length=len(plan))


def _time_demo(*flags: str) -> float:
    data = Path(tempfile.mkdtemp(prefix="knoxel-demo-"))
    try:
        t0 = time.perf_counter()
        r = subprocess.run([str(KNOXEL), "demo", *(str(ROOT / "scenarios" / f"{n}.yaml") for n in CONCEPTS),
                            "--data", str(data), *flags], cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(data, ignore_errors=True)
    if r.returncode != 0:
        sys.exit(f"bench_simulation: knoxel demo {' '.join(flags)} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    return wall


def measure_make_demo() -> dict:
    """Wall seconds of what ``make demo`` runs (``knoxel demo`` of both paper experiments) into a fresh
    data dir, as right after set-up: no background server running (``cold``, the figure issue 13 asks
    for; the scenarios side by side, one process each), then the same one at a time (``--jobs 1``)
    with the server up, the reference of what running them side by side saves. A server that a
    command uses now, or the user's own (``PREFECT_API_URL``), is not stopped: ``server`` says so."""
    from knoxel.service.prefect_server import in_use

    if os.environ.get("PREFECT_API_URL"):
        server = "the user's server (PREFECT_API_URL)"
    elif in_use():
        server = "server running: in use by another command"
    else:
        subprocess.run([str(KNOXEL), "server", "stop"], cwd=ROOT, capture_output=True)
        server = "no server running"
    return {"cold": _time_demo(), "server": server, "one_at_a_time": _time_demo("--jobs", "1")}


def measure(path: str | Path = ROOT / "scenarios" / "experiment2.yaml", params: SimParams | None = None) -> dict:
    """Both robots of one scenario: {"demonstrations": ..., "execution": ...}."""
    params = params or SimParams()
    return {"demonstrations": measure_demonstrations(path, params), "execution": measure_execution(path, params)}


def rows(ms: list[dict]) -> list[list[str]]:
    out = []
    for m in ms:
        for what in ("demonstrations", "execution"):
            r = m[what]
            out.append([r["scenario"], what, f"{r['sim']:.1f}", f"{r['wall']:.2f}", f"{r['realtime']:.1f}",
                        f"{r['bare']:.2f}", f"{r['bare_realtime']:.1f}", f"{r['ratio']:.2f}",
                        f"{r['cpu_realtime']:.1f} / {r['cpu_ratio']:.2f}",
                        ", ".join(f"{k} {v}" for k, v in r["modes"].items()) or "-"])
    return out


HEADERS = ["scenario", "robot", "sim s", "wall s", "x realtime", "bare wall s", "bare x realtime", "full / bare",
           "by CPU time: x realtime / full / bare", "steps by kind (execution)"]


def target_rows(ms: list[dict], make_demo: dict | None = None) -> list[list[str]]:
    """Issue 13's figures of the robots (experiment 2) and of ``make demo``: [figure, measured, target, met]."""
    out = []
    if make_demo is not None:
        out.append([f"`make demo` (both paper experiments, fresh data dir, {make_demo['server']}), s wall",
                    f"{make_demo['cold']:.1f}", f"<= {MAKE_DEMO:g}", "yes" if make_demo["cold"] <= MAKE_DEMO else "no"])
        out.append(["  the same one scenario at a time (`--jobs 1`, server running), s wall",
                    f"{make_demo['one_at_a_time']:.1f}", "(reference)", "-"])
    for m in ms:
        if m["execution"]["scenario"] != "experiment2":
            continue
        for what, label in (("execution", "learning robot's execution"), ("demonstrations", "demonstrations")):
            r = m[what]
            out.append([f"experiment 2, {label}: x realtime (by CPU time: {r['cpu_realtime']:.1f})",
                        f"{r['realtime']:.1f}", f">= {TARGETS[what]:g}", "yes" if r["realtime"] >= TARGETS[what] else "no"])
            out.append([f"experiment 2, {label}: wall / bare stepSimulation", f"{r['ratio']:.2f}",
                        f"<= {MAX_RATIO:g}", "yes" if r["ratio"] <= MAX_RATIO else "no"])
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=[str(ROOT / "scenarios" / f"{n}.yaml")
                                                     for n in ("experiment1", "experiment2")])
    ap.add_argument("--reference", action="store_true", help="every step at full physics (SimParams.fast_rest=False)")
    ap.add_argument("--make-demo", action="store_true", help="also time `knoxel demo` of both paper experiments")
    args = ap.parse_args(argv)
    params = SimParams(fast_rest=not args.reference)
    demo = measure_make_demo() if args.make_demo else None
    ms = [measure(s, params) for s in args.scenarios]
    print(f"physics: {params.physics_hz:g} Hz, {params.solver_iterations} solver iterations, "
          f"fast_rest={params.fast_rest}")
    print_table(HEADERS, rows(ms))
    if target_rows(ms, demo):
        print()
        print_table(["figure", "measured", "target", "met"], target_rows(ms, demo))


if __name__ == "__main__":
    main()
