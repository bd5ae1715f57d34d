"""Speed of the simulated demonstrations of experiment 1.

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

from knoxel.scenario import load_scenario  # noqa: E402
from knoxel.sim import SimParams, build_demo_world, simulate_demonstrations  # noqa: E402


def main(path: str = str(ROOT / "scenarios" / "experiment1.yaml")) -> None:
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

    rows = [
        ("demonstrations (full)", sim, wall),
        ("bare stepSimulation", sim, bare),
    ]
    print(f"scenario: {scenario.name}  physics: {params.physics_hz:g} Hz, {steps} steps")
    print(f"{'run':<24}{'sim s':>9}{'wall s':>9}{'x realtime':>12}")
    for name, s, w in rows:
        print(f"{name:<24}{s:>9.1f}{w:>9.2f}{s / w:>12.1f}")
    print(f"full / bare wall time: {wall / bare:.2f}")


if __name__ == "__main__":
    main(*sys.argv[1:])
