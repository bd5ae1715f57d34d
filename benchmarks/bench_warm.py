"""A warm `knoxel run` against the shared background Prefect server, beside a bare `import prefect`.

    python benchmarks/bench_warm.py [--scenario experiment1] [--repeat 3]

In a fresh Prefect home and data dir (temporary; the user's PREFECT_API_URL is ignored here,
since the point is knoxel's own server): the bare baseline ``python -c "import prefect"``, the
first ``knoxel run`` (it starts the server), then warm reruns with nothing changed (every
stage Cached) and one stage alone with a changed parameter. Each figure is the median of
``--repeat`` runs, all measured in this one run of the benchmark. Targets (issue 13): warm run
<= 3x the bare import; one stage <= that plus the stage's own time (``target_rows``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / ".venv" / "bin"
TARGET_RATIO = 3.0
# learn.place_decimals (default 3, 0..6): a value not used before in the data dir each time, so
# the stage really runs; hence at most six repeats
STAGE_VALUES = (4, 5, 6, 2, 1, 0)


def _timed(cmd: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    return wall


def _stage_seconds(data: Path, stage: str) -> float:
    record = json.loads(sorted((data / "runs").glob("*.json"))[-1].read_text())
    return next(float(s.get("seconds") or 0.0) for s in record["stages"] if s["stage"] == stage)


def measure(scenario: str = "experiment1", repeat: int = 3) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="knoxel-warm-"))
    env = {k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"}
    env["PREFECT_HOME"] = str(tmp / "prefect")
    sc, data = str(ROOT / "scenarios" / f"{scenario}.yaml"), str(tmp / "data")
    knoxel = [str(BIN / "knoxel")]
    try:
        bare = statistics.median(_timed([str(BIN / "python"), "-c", "import prefect"], env) for _ in range(repeat))
        first = _timed([*knoxel, "run", sc, "--data", data], env)
        api = [str(BIN / "python"), "-c", f"import knoxel; knoxel.run({sc!r}, data={data!r})"]
        # side by side, a fresh process each: the command and the API in turn, so a change in the
        # machine's load falls on both alike
        cli_walls, api_walls = [], []
        for _ in range(repeat):
            cli_walls.append(_timed([*knoxel, "run", sc, "--data", data], env))
            api_walls.append(_timed(api, env))
        warm, api_warm = statistics.median(cli_walls), statistics.median(api_walls)
        stage_walls, stage_own = [], []
        for value in STAGE_VALUES[:repeat]:
            stage_walls.append(_timed([*knoxel, "stage", "concepts", sc, "--data", data,
                                       "--set", f"learn.place_decimals={value}"], env))
            stage_own.append(_stage_seconds(Path(data), "concepts"))
        bare_again = statistics.median(_timed([str(BIN / "python"), "-c", "import prefect"], env) for _ in range(repeat))
    finally:
        subprocess.run([*knoxel, "server", "stop"], cwd=ROOT, env=env, capture_output=True)
    bare = min(bare, bare_again)  # the quieter of the two baselines, measured before and after
    stage_wall = statistics.median(stage_walls)
    own = statistics.median(stage_own)
    return dict(bare=bare, first=first, warm=warm, ratio=warm / bare, api_warm=api_warm, stage_wall=stage_wall, stage_own=own,
                stage_ratio=(stage_wall - own) / bare, load=os.getloadavg()[0])


def rows(m: dict, scenario: str = "experiment1") -> list[list[str]]:
    return [
        ["warm run (shared server)", "bare `python -c \"import prefect\"`", f"{m['bare']:.2f}", "s wall, the baseline (same run)"],
        ["warm run (shared server)", f"first `knoxel run {scenario}` (starts the server)", f"{m['first']:.1f}", "s wall, cold data dir"],
        ["warm run (shared server)", f"`knoxel run {scenario}`, nothing changed",
         f"{m['warm']:.2f} = {m['ratio']:.1f}x bare", f"target <= {TARGET_RATIO:g}x bare import"],
        ["warm run (shared server)", f"`knoxel.run({scenario!r})` from Python, nothing changed",
         f"{m['api_warm']:.2f} = {m['api_warm'] / m['warm']:.2f}x the command", "target <= the command line (issue 22)"],
        ["warm run (shared server)", "`knoxel stage concepts`, a parameter changed",
         f"{m['stage_wall']:.2f} (stage {m['stage_own']:.2f}) = {m['stage_ratio']:.1f}x bare + stage",
         f"target <= {TARGET_RATIO:g}x bare + the stage's own time"],
        ["warm run (shared server)", "1-min load average at the end", f"{m['load']:.1f}", "on nproc cores"],
    ]


def target_rows(m: dict) -> list[list[str]]:
    """Issue 13's figures of this benchmark: [figure, measured, target, met]."""
    limit = TARGET_RATIO * m["bare"]
    stage_limit = limit + m["stage_own"]
    return [
        ["warm `knoxel run experiment1`, every stage Cached (wall)",
         f"{m['warm']:.2f} s = {m['ratio']:.1f}x bare `import prefect` ({m['bare']:.2f} s, same run)",
         f"<= {TARGET_RATIO:g}x bare = {limit:.2f} s", "yes" if m["warm"] <= limit else "no"],
        ["warm `knoxel.run(\"experiment1\")` from Python (wall)",
         f"{m['api_warm']:.2f} s = {m['api_warm'] / m['warm']:.2f}x the command line",
         "<= the command line", "yes" if m["api_warm"] <= m["warm"] else "no"],
        ["`knoxel stage concepts` alone, a parameter changed (wall)",
         f"{m['stage_wall']:.2f} s (stage's own {m['stage_own']:.2f} s) = {m['stage_ratio']:.1f}x bare + stage",
         f"<= {TARGET_RATIO:g}x bare + stage = {stage_limit:.2f} s", "yes" if m["stage_wall"] <= stage_limit else "no"],
    ]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="experiment1")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    if not 1 <= args.repeat <= len(STAGE_VALUES):
        ap.error(f"--repeat: 1 to {len(STAGE_VALUES)} (one unused parameter value per stage run)")
    sys.path.insert(0, str(ROOT))
    from benchmarks._table import print_table

    m = measure(args.scenario, args.repeat)
    print_table(["benchmark", "case", "figure", "unit / target"], rows(m, args.scenario))
    print("\nissue 13 targets:\n")
    print_table(["figure", "measured", "target", "met"], target_rows(m))


if __name__ == "__main__":
    main()
