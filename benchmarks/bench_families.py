"""The family benchmark: generated scenarios of every concept family, end to end, judged.

    python benchmarks/bench_families.py [--count 100] [--seed 1] [--families a,b] [--data DIR]

``knoxel generate`` writes COUNT scenarios (families taken in turn) into DATA/suite, ``knoxel
sweep DATA/suite --seeds 1`` runs each through the whole chain (real simulator, planners,
Prefect) and judges it by the rule of docs/scenarios.md; this prints the pass rate per family beside the
targets (95 % overall, 90 % in every family) and the cause of each failure: the stage that
failed, or which criterion of the judging rule did not hold, with what was learned.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._table import print_table  # noqa: E402

KNOXEL = str(ROOT / ".venv" / "bin" / "knoxel")
TARGET_OVERALL, TARGET_FAMILY = 0.95, 0.90


def cause(row, expected: list[dict]) -> str:
    """One line: why a run failed."""
    if row["error"]:
        return row["error"]
    if not row["concepts_match"]:
        learned = [c.get("words") or c for c in json.loads(row["concepts"])]
        want = [f"{c['relation']} {c['source']} -> {c['target']}" for c in expected]
        return f"concepts: learned {learned}; expected {want}" + _demonstration_note(row["data_dir"])
    missing = [k for k in ("goal_satisfied", "goal_satisfied_truth", "relations_match") if not row[k]]
    return "not " + ", ".join(missing) + _execution_note(row["data_dir"])


def _demonstration_note(data_dir: str) -> str:
    """Demonstration steps the simulated demonstrator did not bring about (e.g. a tower fell)."""
    from knoxel.store import Store

    try:
        store = Store(data_dir)
        steps = store.load(store.current("demo_steps"))
    except Exception:  # noqa: BLE001 - no record: nothing to add
        return ""
    bad = steps[~steps["succeeded"].astype(bool)]
    return "".join(f"; demonstration {int(r.demo)} step {int(r.step)} ({r.action} {r.source_id} onto/in/at "
                   f"{r.target_id}) did not succeed in the simulator" for r in bad.itertuples())


def _execution_note(data_dir: str) -> str:
    """What the learning robot last saw go wrong (the execution log's note), if anything."""
    from knoxel.store import Store

    try:
        store = Store(data_dir)
        log = store.load(store.current("execution_log"))
    except Exception:  # noqa: BLE001 - no log: nothing to add
        return ""
    bad = log[~log["observed"].astype(bool)]
    return f"; execution: {bad.iloc[-1]['note'][:300]}" if len(bad) else ""


def run(count: int, seed: int, families: str | None, data: Path, echo: bool = True) -> tuple[list[list[str]], dict]:
    """Generate, sweep, tabulate. Returns the table rows and a summary."""
    suite = data / "suite"
    gen = [KNOXEL, "generate", "--out", str(suite), "--count", str(count), "--seed", str(seed)]
    if families:
        gen += ["--families", families]
    subprocess.run(gen, check=True, capture_output=not echo)
    t0 = time.perf_counter()
    # --min-pass 0: a failed scenario is what this benchmark counts, not a reason to stop before the table
    sweep = subprocess.run([KNOXEL, "sweep", str(suite), "--seeds", "1", "--data", str(data / "runs"), "--min-pass", "0"],
                           capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if sweep.returncode != 0:
        raise SystemExit(f"knoxel sweep failed: {sweep.stderr.strip()}")
    rows, summary = summarize([data])
    summary["seconds"] = seconds
    return rows, summary


def summarize(datas: list[Path]) -> tuple[list[list[str]], dict]:
    """The table of one or more finished benchmark data dirs (each with suite/ and runs/)."""
    import pandas as pd

    from knoxel.scenario import load_scenario
    from knoxel.store import Store

    frames, specs = [], {}
    for data in datas:
        suite = {str(p.resolve()): load_scenario(p) for p in sorted((Path(data) / "suite").glob("*.yaml"))}
        specs.update(suite)
        store = Store(Path(data) / "runs")
        try:
            frames.append(store.load(store.current("sweep")))
        except Exception:  # noqa: BLE001 - a sweep still running: judge the runs that have finished
            frames.append(pd.DataFrame(_finished_runs(Path(data) / "runs", suite)))
    df = pd.concat(frames, ignore_index=True)
    by_family: dict[str, list] = {}
    failures = []
    for r in df.to_dict("records"):
        sc = specs[str(Path(r["scenario_path"]).resolve())]
        by_family.setdefault(sc.family, []).append(r)
        if not r["passed"]:
            failures.append((sc.family, sc.name, cause(r, [c.model_dump() for c in sc.reproduction.expect.concepts])))
    from knoxel.evaluation.generate import FAMILIES

    rows = []
    for fam, rs in sorted(by_family.items(), key=lambda kv: list(FAMILIES).index(kv[0]) if kv[0] in FAMILIES else 99):
        n, ok = len(rs), sum(bool(r["passed"]) for r in rs)
        rows.append([fam, str(n), str(ok), f"{100 * ok / n:.0f} %", "yes" if ok / n >= TARGET_FAMILY else "no"])
    n = len(df)
    ok = int(df["passed"].sum())
    rows.append(["all", str(n), str(ok), f"{100 * ok / max(n, 1):.0f} %", "yes" if ok / max(n, 1) >= TARGET_OVERALL else "no"])
    return rows, {"failures": failures, "seconds": float(df["seconds"].sum()), "runs": n}


def _finished_runs(runs: Path, suite: dict) -> list[dict]:
    """Sweep-like rows of the runs of a suite that wrote an outcome (a sweep not finished)."""
    from knoxel.report import views
    from knoxel.evaluation.judge import judge
    from knoxel.store import Store

    rows = []
    for path, sc in suite.items():
        data = runs / sc.name / "seed-1"
        try:
            store = Store(data)
            outcome = store.load(store.current("outcome"))
            learned = views.concepts(store, store.current("concepts")).records
        except Exception:  # noqa: BLE001 - not finished (or failed before the outcome): left out
            continue
        verdict = judge(learned, outcome, sc.reproduction.expect)
        rows.append({"scenario": sc.name, "scenario_path": path, "data_dir": str(data), "error": "",
                     "concepts": json.dumps(learned), "seconds": 0.0, **verdict})
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=100, help="how many generated scenarios (default 100)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--families", default=None, help="comma list (default: every family)")
    ap.add_argument("--data", type=Path, default=None, help="where suite and runs go (default: a temp dir)")
    ap.add_argument("--summarize", type=Path, nargs="+", default=None,
                    help="only tabulate these finished data dirs together (e.g. suites of several seeds)")
    args = ap.parse_args(argv)
    if args.summarize:
        rows, summary = summarize(args.summarize)
        print(f"{summary['runs']} generated scenarios from {len(args.summarize)} suite(s), "
              f"{summary['seconds']:.0f} s of runs")
    else:
        data = args.data or Path(tempfile.mkdtemp(prefix="knoxel-families-"))
        rows, summary = run(args.count, args.seed, args.families, data)
        print(f"{summary['runs']} generated scenarios (seed {args.seed}), end to end in {summary['seconds']:.0f} s; "
              f"data: {data}")
    print_table(["family", "scenarios", "passed", "pass rate", f"target met (>= {TARGET_FAMILY:.0%}, all >= {TARGET_OVERALL:.0%})"], rows)
    for fam, name, why in summary["failures"]:
        print(f"- {name} ({fam}): {why}")


if __name__ == "__main__":
    main()
