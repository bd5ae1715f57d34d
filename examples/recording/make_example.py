"""Make the example recording (frames.csv + objects.yaml) from a real simulated demonstration.

The example stands in for a real tracker's output: experiment 1's two demonstrations are
carried out by the simulated robot (pybullet), the simulated camera sees them with its noise
(eq. 2), and the result is written in the format `knoxel import` reads:

- ``frames.csv``: one row per camera frame and object (demo, frame, time, object_id, x, y, z;
  world frame, metres, seconds), positions rounded to 0.1 mm;
- ``objects.yaml``: the desks and, per demonstration, each object's known properties and its
  colour as the camera perceived it.

Run from the repository root::

    .venv/bin/python examples/recording/make_example.py [SCENARIO] [OUT_DIR]

(defaults: scenarios/experiment1.yaml and examples/recording). The output is deterministic
for a given scenario and code version.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from knoxel.scenario import load_scenario  # noqa: E402
from knoxel.sim.camera import observe  # noqa: E402
from knoxel.sim.demonstrate import simulate_demonstrations  # noqa: E402
from knoxel.sim.params import SimParams  # noqa: E402


def _size(row) -> float | list[float]:
    """One number where the shape's rule gives the extent (as in scenario files), else [x, y, z]."""
    ext = [float(row.size_x), float(row.size_y), float(row.size_z)]
    s = ext[0]
    rule = [s, s * math.sqrt(3) / 2, s] if row.shape == "prism" else [s, s, s]
    if row.shape != "pallet" and all(abs(a - b) < 1e-9 for a, b in zip(ext, rule)):
        return round(s, 4)
    return [round(v, 4) for v in ext]


def make(scenario_path: Path, out: Path) -> None:
    scenario = load_scenario(scenario_path)
    params = SimParams()
    record = simulate_demonstrations(scenario, params)
    frames = observe(record.true_poses, scenario.vision.sigma, scenario.seed, scenario.vision.drop_rate)
    frames = frames.round({"time": 4, "x": 4, "y": 4, "z": 4})
    out.mkdir(parents=True, exist_ok=True)
    frames.to_csv(out / "frames.csv", index=False)

    demos = []
    for demo, objs in record.objects.groupby("demo", sort=True):
        entries = []
        for o in objs.itertuples(index=False):
            e = {"id": o.object_id, "desk": o.desk, "shape": o.shape}
            if o.instance_of != o.object_id:
                e["class"] = o.instance_of
            e["size"] = _size(o)
            if o.shape == "pallet":
                e["capacity"] = int(o.capacity)
            e["rgb"] = [round(float(o.r), 3), round(float(o.g), 3), round(float(o.b), 3)]
            entries.append(e)
        demos.append({"objects": entries})
    doc = {
        "name": f"{scenario.name}-recording",
        "desk_height": params.desk_height,
        "desks": [{"id": d.id, "xy": list(d.xy), "size": list(d.size)} for d in scenario.desks],
        "demonstrations": demos,
    }
    header = (f"# Known object properties of the recording in frames.csv (made by make_example.py from\n"
              f"# {scenario_path.name}: the simulated robot's demonstrations, seen by the simulated camera).\n"
              f"# Format: docs/import.md. rgb is the colour as the camera perceives it.\n")
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120)
    (out / "objects.yaml").write_text(header + text)
    print(f"wrote {out / 'frames.csv'} ({len(frames)} rows) and {out / 'objects.yaml'}")


if __name__ == "__main__":
    scen = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "scenarios" / "experiment1.yaml"
    dest = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "examples" / "recording"
    make(scen, dest)
