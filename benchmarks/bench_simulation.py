"""Speed of the simulated demonstrations of a scenario (experiment 1 by default).

Run: ``python benchmarks/bench_simulation.py [SCENARIO.yaml]``. Prints sim seconds, wall
seconds and the realtime factor of ``simulate_demonstrations``, and the same number of bare
``stepSimulation`` calls in the same (settled) world, for the ratio of overhead over physics.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._table import print_table  # noqa: E402
from knoxel.scenario import load_scenario  # noqa: E402
from knoxel.sim import SimParams, build_demo_world, simulate_demonstrations  # noqa: E402


def measure(path: str | Path = ROOT / "scenarios" / "experiment1.yaml") -> dict:
    """sim seconds, wall seconds of the full demonstrations and of as many bare physics steps."""
    scenario = load_scenario(path)
    params = SimParams()
    t0 = time.perf_counter()
    record = simulate_demonstrations(scenario, params)
    wall = time.perf_counter() - t0
    sim = float(record.true_poses.groupby("demo")["time"].max().sum())
    steps = int(round(sim * params.physics_hz))

    world = build_demo_world(scenario, 0, params)
    try:
        t0 = time.perf_counter()
        world.step(steps)
        bare = time.perf_counter() - t0
    finally:
        world.close()
    return dict(scenario=scenario.name, physics_hz=params.physics_hz, steps=steps, sim=sim, wall=wall, bare=bare,
                realtime=sim / wall, bare_realtime=sim / bare, ratio=wall / bare)


def main(path: str = str(ROOT / "scenarios" / "experiment1.yaml")) -> None:
    m = measure(path)
    print(f"scenario: {m['scenario']}  physics: {m['physics_hz']:g} Hz, {m['steps']} steps")
    print_table(["run", "sim s", "wall s", "x realtime"], [
        ("demonstrations (full)", f"{m['sim']:.1f}", f"{m['wall']:.2f}", f"{m['realtime']:.1f}"),
        ("bare stepSimulation", f"{m['sim']:.1f}", f"{m['bare']:.2f}", f"{m['bare_realtime']:.1f}"),
    ])
    print(f"full / bare wall time: {m['ratio']:.2f}")


if __name__ == "__main__":
    main(*sys.argv[1:])
