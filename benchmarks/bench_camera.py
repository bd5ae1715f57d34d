"""The measured camera against the simulator's truth, and what its frames cost (a benchmark).

    python benchmarks/bench_camera.py [--scenarios experiment1,experiment2,...] [--sizes 320x240,160x120]
                                      [--fps 5] [--json]

For every shipped scenario (``scenarios/*.yaml``, or ``--scenarios``) the demonstrations are
simulated once; each is then filmed as the ``camera`` stage films it (the recorded states
re-rendered at ``--fps`` by every desk camera, ``knoxel.sim.desk_cameras``), at each image
size. Every object of every frame is compared with the truth of that state: the centre of its
top face (a prism's triangle centroid, ``World.face_centre``) and its centre height. The error
is the 3-D distance (m). Reported: median and 95th percentile per object and by visible
fraction of the top face (the camera perceives an object from ``vision.min_visible`` on; the
target, a median of at most 5 mm, is over objects at least half visible), the frames in which
some object of the scene was not perceived, and the cost: camera wall time per frame (every
desk camera, the render cache, the measurement), renders per frame (what the cache saves),
and a bare ``getCameraImage`` of one desk camera of the same size in the same run.

``--json`` prints ``{"median_error_m", "p95_error_m", "frames_missing_objects", "render_ms",
"bare_render_ms"}`` for the first size only.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._table import print_table  # noqa: E402
from knoxel.scenario import load_scenario  # noqa: E402
from knoxel.sim import SimParams, simulate_demonstrations  # noqa: E402
from knoxel.sim._quiet import pybullet as p  # noqa: E402
from knoxel.sim.desk_cameras import DeskCameras  # noqa: E402
from knoxel.sim.recorded_camera import rebuild, render_step  # noqa: E402
from knoxel.sim.vision import measure_view  # noqa: E402
from knoxel.sim.vision_params import VisionParams  # noqa: E402

ALL = ",".join(sorted(f.stem for f in (ROOT / "scenarios").glob("*.yaml")))
BINS = [(0.0, 0.25), (0.25, 0.5), (0.5, 0.8), (0.8, 1.01)]


def _detections(cams: DeskCameras, rng) -> pd.DataFrame:
    """Every object's best view this frame, perceived or not (visible below min_visible kept)."""
    views = [measure_view(images, view, cams.known, cams.params, rng) for view, images in cams.shots()]
    views = [v for v in views if len(v)]
    if not views:
        return pd.DataFrame(columns=["object_id", "x", "y", "z", "visible", "pixels"])
    return pd.concat(views).sort_values(["visible", "pixels"], ascending=False).drop_duplicates("object_id")


def _bare_ms(world, cams: DeskCameras, n: int = 10) -> float:
    view = next(iter(cams.views.values()))
    t0 = time.perf_counter()
    for _ in range(n):
        p.getCameraImage(view.width, view.height, view.view.T.ravel().tolist(), view.proj.T.ravel().tolist(),
                         renderer=p.ER_TINY_RENDERER, lightDirection=[0.4, -0.6, 1.0], physicsClientId=world.client)
    return (time.perf_counter() - t0) / n * 1000


def film(scenario, demo: int, states: pd.DataFrame, vision: VisionParams, seed: int) -> tuple[list[dict], dict]:
    """Per (frame, object) rows of error and visibility, and the cost of the demonstration's camera."""
    rng = np.random.default_rng(seed)
    step = render_step(states, vision.fps)
    rows, wall, frames, bare = [], 0.0, 0, []
    with rebuild(scenario, demo, SimParams()) as world:
        cams = DeskCameras(world, vision)
        for frame, fs in states[states["frame"] % step == 0].groupby("frame", sort=True):
            world.set_body_states(fs)
            t0 = time.perf_counter()
            seen = _detections(cams, rng).set_index("object_id")
            wall += time.perf_counter() - t0
            frames += 1
            for oid in world.objects:
                tx, ty = world.face_centre(oid)
                tz = world.pose(oid).z
                vis = float(seen.loc[oid, "visible"]) if oid in seen.index else 0.0
                err = (float(np.linalg.norm(seen.loc[oid, ["x", "y", "z"]].to_numpy(float) - [tx, ty, tz]))
                       if oid in seen.index else np.nan)
                rows.append(dict(scenario=scenario.name, demo=demo, frame=int(frame), object_id=oid, visible=vis,
                                 perceived=vis >= vision.min_visible, error=err))
            if frames % 50 == 1:
                bare.append(_bare_ms(world, cams, 3))
    return rows, dict(frames=frames, wall=wall, renders=cams.renders, bare=bare)


def summarise(rows: pd.DataFrame, costs: list[dict]) -> dict:
    half = rows[rows.perceived & (rows.visible >= 0.5)]
    missing = rows.groupby(["scenario", "demo", "frame"])["perceived"].all()
    frames = sum(c["frames"] for c in costs)
    bare = [b for c in costs for b in c["bare"]]
    return {"median_error_m": float(half.error.median()), "p95_error_m": float(half.error.quantile(0.95)),
            "frames_missing_objects": int((~missing).sum()), "frames": int(frames),
            "render_ms": 1000 * sum(c["wall"] for c in costs) / max(frames, 1),
            "renders_per_frame": sum(c["renders"] for c in costs) / max(frames, 1),
            "bare_render_ms": float(np.median(bare)) if bare else float("nan")}


def run(names: list[str], sizes: list[tuple[int, int]], fps: float) -> list[tuple[str, pd.DataFrame, dict]]:
    scenarios = [load_scenario(ROOT / "scenarios" / f"{n}.yaml") for n in names]
    records = []
    for sc in scenarios:
        t0 = time.perf_counter()
        records.append((sc, simulate_demonstrations(sc, SimParams())))
        print(f"  simulated {sc.name} in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    out = []
    for w, h in sizes:
        vision = VisionParams(width=w, height=h, fps=fps)
        rows, costs = [], []
        for sc, rec in records:
            for demo, states in rec.body_states.groupby("demo", sort=True):
                r, c = film(sc, int(demo), states, vision, sc.seed)
                rows += r
                costs.append(c)
        table = pd.DataFrame(rows)
        out.append((f"{w}x{h}", table, summarise(table, costs)))
    return out


def _q(s: pd.Series) -> str:
    s = s.dropna()
    return f"{1000 * s.median():.1f} / {1000 * s.quantile(0.95):.1f}" if len(s) else "-"


def print_tables(results) -> None:
    for size, table, summary in results:
        print(f"\n### {size} at {summary['frames']} frames\n")
        seen = table[table.perceived]
        rows = [[f"{o} ({s})", _q(g[g.perceived].error), int(g.perceived.sum()), int((~g.perceived).sum())]
                for (s, o), g in table.groupby(["scenario", "object_id"])]
        print_table(["object (scenario)", "error median / p95 (mm)", "frames perceived", "frames not perceived"], rows)
        print()
        bins = [[f"{lo:.2f}-{min(hi, 1):.2f}", _q(seen[(seen.visible >= lo) & (seen.visible < hi)].error),
                 int(((table.visible >= lo) & (table.visible < hi)).sum())] for lo, hi in BINS]
        print_table(["visible fraction of the top", "error median / p95 (mm)", "object frames"], bins)
        print()
        print_table(["figure", "value"], [
            ["median error, perceived and at least half visible (mm)", f"{1000 * summary['median_error_m']:.2f}"],
            ["95th percentile, same objects (mm)", f"{1000 * summary['p95_error_m']:.2f}"],
            ["frames with some object not perceived", f"{summary['frames_missing_objects']} of {summary['frames']}"],
            ["camera per frame: every desk camera, cache, measurement (ms)", f"{summary['render_ms']:.1f}"],
            ["renders per frame (the cache re-renders a camera only when its view changed)",
             f"{summary['renders_per_frame']:.2f}"],
            ["bare getCameraImage, one desk camera, same size (ms)", f"{summary['bare_render_ms']:.1f}"],
        ])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenarios", default=ALL)
    ap.add_argument("--sizes", default=f"{VisionParams().width}x{VisionParams().height}",
                    help="image sizes WxH, comma separated")
    ap.add_argument("--fps", type=float, default=VisionParams().fps)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    sizes = [tuple(int(v) for v in s.split("x")) for s in a.sizes.split(",")]
    results = run(a.scenarios.split(","), sizes, a.fps)
    if a.json:
        s = results[0][2]
        print(json.dumps({k: s[k] for k in ("median_error_m", "p95_error_m", "frames_missing_objects", "render_ms",
                                            "bare_render_ms")}))
    else:
        print_tables(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
