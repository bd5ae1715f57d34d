"""Robustness under camera noise, slower cameras and dropped frames (a benchmark, not a test).

    python benchmarks/bench_noise.py [--seeds 1-10] [--full-seeds 1-3] [--full-sigmas 0.005,0.01]
                                     [--no-full] [--plot docs/noise_plot.png] [--cache DIR]
                                     [--set keyframes.FIELD=VALUE ...]

Learning pass rate of both paper scenarios over seeds 1..10 at
* sigma 0, 0.0033, 0.005, 0.0075, 0.01 m (30 fps),
* 30, 15, 10 fps (sigma 0.0033),
* 10 % of the frames lost at random (``drop_rate=0.1``, 30 fps, sigma 0.0033),
* the measured camera (``vision.model`` "rendered", its defaults: positions from rendered depth
  images, ``knoxel.sim.recorded_camera``); every other row is the paper's eq. (2) ("eq2").

"Learning pass" is the concept part of the judging rule of docs/scenarios.md (learned and expected
concepts match one to one), on the pipeline's own pure chain: simulate -> observe ->
extract_keyframes -> build_knoxels -> learn (as ``tests/learn/test_learn_seeds_sim.py``).
The physics does not depend on sigma or the drop rate, so each (scenario, seed, fps) is
simulated once and its true poses reused for every camera setting; simulations are kept in
``--cache`` (default ``data/bench/noise``, git-ignored) so a rerun only redoes the camera and
learning. For every case the diagnostics say why a run failed: OMUs found vs demonstration
steps, key frame time after the true rest time, key frame position error of the source against
the truth, and the estimated camera noise (``knoxel.perception.keyframes.estimate_noise``).

The full chain (``knoxel run``: plan, execute, outcome; the whole judging rule) runs for a
small subset (``--full-seeds`` x ``--full-sigmas``), one data dir per (scenario, seed) so a
second sigma reruns the camera and everything after it, not the physics.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._table import print_table  # noqa: E402
from knoxel.evaluation.judge import judge, one_to_one  # noqa: E402
from knoxel.perception.keyframes import KeyframeParams, estimate_noise, extract_keyframes  # noqa: E402
from knoxel.perception.knoxels import build_knoxels, desk_origins  # noqa: E402
from knoxel.learn import learn  # noqa: E402
from knoxel.scenario import load_scenario  # noqa: E402
from knoxel.sim import SimParams, observe, simulate_demonstrations  # noqa: E402
from knoxel.sim.recorded_camera import film_demonstrations  # noqa: E402
from knoxel.sim.vision_params import VisionParams  # noqa: E402

SCENARIOS = ("experiment1", "experiment2")
SIGMAS = (0.0, 0.0033, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03)
FPSS = (30.0, 15.0, 10.0)
PAPER_SIGMA = 0.0033
DROP = 0.1
ONLY_SIGMA = False  # --sigmas given: only that sweep


def seeds_of(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def conditions() -> list[dict]:
    """The sweep: (fps, sigma, drop_rate), each with the sweep it belongs to."""
    out = [dict(sweep="sigma", model="eq2", fps=30.0, sigma=s, drop_rate=0.0) for s in SIGMAS]
    # the measured camera: sigma does not apply (its noise is per depth pixel, VisionParams)
    out += [dict(sweep="model", model="rendered", fps=30.0, sigma=0.0, drop_rate=0.0)]
    if ONLY_SIGMA:
        return out
    out += [dict(sweep="fps", model="eq2", fps=f, sigma=PAPER_SIGMA, drop_rate=0.0) for f in FPSS]
    out += [dict(sweep="drop", model="eq2", fps=30.0, sigma=PAPER_SIGMA, drop_rate=DROP)]
    return out


def unique_conditions() -> list[dict]:
    """Each camera setting once (the paper's setting belongs to all three sweeps)."""
    seen, out = set(), []
    for c in conditions():
        key = (c["model"], c["fps"], c["sigma"], c["drop_rate"])
        if key not in seen:
            seen.add(key)
            out.append({k: v for k, v in c.items() if k != "sweep"})
    return out


def scenario_for(name: str, seed: int, fps: float = 30.0, sigma: float = PAPER_SIGMA, drop: float = 0.0):
    base = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    vision = base.vision.model_copy(update={"fps": fps, "sigma": sigma, "drop_rate": drop})
    return base.model_copy(update={"seed": seed, "vision": vision})


def simulated(name: str, seed: int, fps: float, cache: Path):
    """(true_poses, objects, demo_steps, body_states) of one (scenario, seed, fps), simulated once."""
    d = cache / f"{name}-seed{seed}-fps{fps:g}"
    files = [d / f"{k}.parquet" for k in ("true_poses", "objects", "demo_steps", "body_states")]
    if all(f.exists() for f in files):
        return tuple(pd.read_parquet(f) for f in files)
    rec = simulate_demonstrations(scenario_for(name, seed, fps))
    d.mkdir(parents=True, exist_ok=True)
    tables = (rec.true_poses, rec.objects, rec.demo_steps, rec.body_states)
    for f, df in zip(files, tables):
        tmp = f.with_suffix(".tmp")
        df.to_parquet(tmp)
        tmp.replace(f)
    return tables


def concept_dicts(concepts: pd.DataFrame) -> list[dict]:
    return [{"relation": r.relation, "source": json.loads(r.source), "target": json.loads(r.target)}
            for r in concepts.itertuples()]


def diagnose(omus, keyframes, true_poses, steps) -> dict:
    """OMUs vs steps, key frame lag behind the true rest, source position error at key frames."""
    out = dict(omus=len(omus), steps=len(steps), kf_lag=np.nan, kf_err=np.nan)
    if len(omus) != len(steps):
        return out
    lags, errs = [], []
    tp = true_poses.set_index(["demo", "object_id"])
    for (demo, o), s in zip(omus.sort_values(["demo", "omu"]).groupby("demo"), steps.sort_values(["demo", "step"]).groupby("demo")):
        for om, st in zip(o.itertuples(), s[1].itertuples()):
            lags.append(om.key_time - st.t_rest)
            k = keyframes[(keyframes.demo == demo) & (keyframes.keyframe == om.omu) & keyframes.is_source].iloc[0]
            truth = tp.loc[(demo, k.object_id)]
            truth = truth.iloc[int(np.argmin(np.abs(truth["time"].to_numpy() - k.time)))]
            errs.append(float(np.linalg.norm([k.x - truth.x, k.y - truth.y, k.z - truth.z])))
    out.update(kf_lag=float(np.max(np.abs(lags))), kf_err=float(np.max(errs)))
    return out


def learn_case(name: str, seed: int, cond: dict, cache: Path, kp: KeyframeParams) -> dict:
    base = scenario_for(name, seed, cond["fps"], cond["sigma"], cond["drop_rate"])
    true_poses, objects, steps, states = simulated(name, seed, cond["fps"], cache)
    t0 = time.perf_counter()
    if cond["model"] == "rendered":
        frames = film_demonstrations(base, states, SimParams(), VisionParams(), seed)
    else:
        frames = observe(true_poses, cond["sigma"], seed, cond["drop_rate"])
    noise = estimate_noise(frames, kp)
    omus, keyframes = extract_keyframes(frames, kp)
    row = dict(scenario=name, seed=seed, **cond, noise_est=noise)
    try:
        knoxels = build_knoxels(keyframes, objects, desk_origins(base.desks, SimParams().desk_height))
        learned = concept_dicts(learn(knoxels).concepts)
    except Exception as e:  # noqa: BLE001 - a benchmark reports every failure as a row
        learned = [{"error": f"{type(e).__name__}: {e}"}]
    expected = [c.model_dump() for c in base.reproduction.expect.concepts]
    row.update(passed=bool(learned and "error" not in learned[0] and one_to_one(learned, expected)),
               learned=json.dumps(learned), seconds=time.perf_counter() - t0,
               **diagnose(omus, keyframes, true_poses, steps))
    return row


# ------------------------------------------------------------------------------ the full chain
def knoxel(*args: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([str(ROOT / ".venv" / "bin" / "knoxel"), *args], cwd=ROOT, capture_output=True, text=True,
                          env=env)


def full_case(name: str, seed: int, sigma: float, work: Path, sets: list[str]) -> dict:
    sc_file = work / f"{name}-seed{seed}-sigma{sigma:g}.yaml"
    raw = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    raw["seed"] = seed
    raw.setdefault("vision", {})["sigma"] = sigma
    sc_file.write_text(yaml.safe_dump(raw, sort_keys=False))
    data = work / f"data-{name}-seed{seed}"  # shared by the sigmas of one seed: the physics is cached
    t0 = time.perf_counter()
    extra = [a for s in [*sets, "vision.model=eq2"] for a in ("--set", s)]  # a sigma is eq. (2)'s
    r = knoxel("run", str(sc_file), "--data", str(data), *extra)
    wall = time.perf_counter() - t0
    row = dict(scenario=name, seed=seed, sigma=sigma, exit=r.returncode, wall=wall)
    if r.returncode != 0:
        row.update(passed=False, concepts_match=False, goal_satisfied=False, goal_satisfied_truth=False,
                   relations_match=False, error=(r.stderr.strip().splitlines() or [""])[-1])
        return row
    concepts = json.loads(knoxel("show", "concepts", "--data", str(data), "--json").stdout)
    outcome = json.loads(knoxel("show", "outcome", "--data", str(data), "--json").stdout)
    verdict = judge(concepts, outcome, load_scenario(sc_file).reproduction.expect)
    row.update(**verdict, planner=outcome.get("planner"), plan_length=outcome.get("plan_length"))
    return row


# ------------------------------------------------------------------------------ report
def summary(rows: pd.DataFrame) -> list[list[str]]:
    table = []
    for c in conditions():
        sel = rows[(rows.model == c["model"]) & (rows.fps == c["fps"]) & (rows.sigma == c["sigma"])
                   & (rows.drop_rate == c["drop_rate"])]
        line = [c["sweep"], c["model"], f"{c['sigma']:g}" if c["model"] == "eq2" else "-", f"{c['fps']:g}"
                if c["model"] == "eq2" else f"{VisionParams().fps:g}", f"{c['drop_rate']:g}"]
        for name in SCENARIOS:
            s = sel[sel.scenario == name]
            fails = ",".join(str(v) for v in s[~s.passed].seed) or "-"
            line += [f"{int(s.passed.sum())}/{len(s)}", fails,
                     f"{(s.omus == s.steps).sum()}/{len(s)}",
                     f"{np.nanmax(s.kf_err) * 1000:.1f}" if s.kf_err.notna().any() else "-"]
        line.append(f"{sel.noise_est.median() * 1000:.2f}")
        table.append(line)
    return table


HEADERS = ["sweep", "camera", "sigma (m)", "fps", "drop", "E1 learn pass", "E1 failing seeds", "E1 OMUs = steps",
           "E1 max src err (mm)", "E2 learn pass", "E2 failing seeds", "E2 OMUs = steps", "E2 max src err (mm)",
           "est. sigma (mm, median)"]


def plot(rows: pd.DataFrame, path: Path, title: str, compare: pd.DataFrame | None = None,
         compare_label: str = "fixed paper parameters") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for name, marker, off in zip(SCENARIOS, ("o", "s"), (1.5, -1.5)):  # offset so equal curves stay visible
        r = rows[rows.scenario == name]
        r = r[r.model == "eq2"] if "model" in r else r
        s = r[(r.fps == 30) & (r.drop_rate == 0)].groupby("sigma").passed.mean()
        a.plot(s.index * 1000, s.values * 100 + off, marker=marker, label=f"{name}, noise-adaptive (default)")
        f = r[(r.sigma == PAPER_SIGMA) & (r.drop_rate == 0)].groupby("fps").passed.mean()
        b.plot(f.index, f.values * 100 + off, marker=marker, label=name)
        d = r[r.drop_rate == DROP].passed.mean()
        b.scatter([30], [d * 100 + off], marker="x", s=80, label=f"{name}, 10 % frames dropped")
        if compare is not None:
            c = compare[(compare.scenario == name) & (compare.fps == 30) & (compare.drop_rate == 0)]
            c = c.groupby("sigma").passed.mean()
            a.plot(c.index * 1000, c.values * 100 + off, marker=marker, ls="--", alpha=0.6, label=f"{name}, {compare_label}")
    a.axvline(PAPER_SIGMA * 1000, color="grey", ls=":", lw=1)
    a.set(xlabel="camera noise sigma per axis (mm), 30 fps", ylabel="learning pass rate (%)", ylim=(-5, 105),
          title="pass rate vs noise")
    b.set(xlabel="camera frame rate (fps), sigma 3.3 mm", ylabel="learning pass rate (%)", ylim=(-5, 105),
          title="pass rate vs frame rate", xticks=list(FPSS))
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1-10")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--full-seeds", default="1-3")
    ap.add_argument("--full-sigmas", default="0.005,0.01")
    ap.add_argument("--no-full", action="store_true", help="skip the full-chain subset")
    ap.add_argument("--only-full", action="store_true", help="only the full-chain subset")
    ap.add_argument("--cache", type=Path, default=ROOT / "data" / "bench" / "noise")
    ap.add_argument("--plot", type=Path, default=None, help="write the figure here (e.g. docs/noise_plot.png)")
    ap.add_argument("--compare", type=Path, nargs="+", default=None,
                    help="CSV(s) of an earlier sweep (--out), drawn dashed in the sigma panel")
    ap.add_argument("--replot", type=Path, default=None, help="only redraw --plot from this CSV (--out of a sweep)")
    ap.add_argument("--out", type=Path, default=None, help="write every case as CSV here")
    ap.add_argument("--sigmas", default=None, help="comma-separated sigmas (m): only the sigma sweep, at 30 fps, "
                    "and the measured camera")
    ap.add_argument("--set", dest="sets", action="append", default=[],
                    help="keyframes.FIELD=VALUE, applied to the learning sweep and to the full runs")
    args = ap.parse_args(argv)
    names = args.scenarios.split(",")
    if args.sigmas:
        global SIGMAS, ONLY_SIGMA
        SIGMAS, ONLY_SIGMA = tuple(float(v) for v in args.sigmas.split(",")), True
    kp_over = {}
    for s in args.sets:
        k, _, v = s.partition("=")
        section, _, field = k.partition(".")
        if section != "keyframes":
            ap.error(f"--set {s}: only keyframes.* here")
        kp_over[field] = yaml.safe_load(v)
    kp = KeyframeParams(**kp_over)
    title = f"knoxel learning pass rate over seeds {args.seeds} (concepts match one to one; curves offset by +-1.5 %)"
    compare = pd.concat([pd.read_csv(f) for f in args.compare]) if args.compare else None
    if args.replot:
        plot(pd.read_csv(args.replot), args.plot, title, compare)
        return

    if not args.only_full:
        rows = []
        t0 = time.perf_counter()
        for name in names:
            for seed in seeds_of(args.seeds):
                for cond in unique_conditions():
                    r = learn_case(name, seed, cond, args.cache, kp)
                    rows.append(r)
                    print(f"{name} seed {seed:>2} {cond['model']:8s} fps {cond['fps']:>4g} sigma {cond['sigma']:<6g} drop {cond['drop_rate']:<3g} "
                          f"{'pass' if r['passed'] else 'FAIL'}  omus {r['omus']}/{r['steps']}  "
                          f"src err {r['kf_err'] * 1000:5.1f} mm  est sigma {r['noise_est'] * 1000:.2f} mm"
                          + ("" if r["passed"] else f"  learned {r['learned']}"), flush=True)
        df = pd.DataFrame(rows)
        if args.out:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            df.to_csv(args.out, index=False)
        print(f"\nlearning sweep: {len(df)} cases in {time.perf_counter() - t0:.0f} s "
              f"(keyframes params: {kp_over or 'defaults'})\n")
        print_table(HEADERS, summary(df))
        if args.plot:
            plot(df, args.plot, title, compare)
            print(f"\nplot: {args.plot}")

    if not args.no_full:
        work = Path(tempfile.mkdtemp(prefix="knoxel-bench-noise-"))
        full = []
        for name in names:
            for seed in seeds_of(args.full_seeds):
                for sigma in (float(s) for s in args.full_sigmas.split(",")):
                    r = full_case(name, seed, sigma, work, args.sets)
                    full.append(r)
                    print(f"full chain {name} seed {seed} sigma {sigma:g}: {'pass' if r['passed'] else 'FAIL'} "
                          f"({r['wall']:.0f} s) {r.get('error', '')}", flush=True)
        print("\nfull chain (`knoxel run`, whole judging rule):\n")
        print_table(["scenario", "seed", "sigma (m)", "concepts", "goal (perceived)", "goal (truth)", "relations",
                     "passed", "planner", "plan length", "wall (s)"],
                    [[r["scenario"], r["seed"], f"{r['sigma']:g}", *("yes" if r[k] else "no" for k in
                      ("concepts_match", "goal_satisfied", "goal_satisfied_truth", "relations_match", "passed")),
                      r.get("planner", "-"), r.get("plan_length", "-"), f"{r['wall']:.0f}"] for r in full])
        print(f"\n(data dirs in {work})")


if __name__ == "__main__":
    main()
