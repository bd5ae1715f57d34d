"""`knoxel show ARTIFACT` beside a bare `python -c` that reads the same Parquet file with pandas.

    python benchmarks/bench_show.py [--data DIR] [--artifact plan] [--repeat 7] [--json]

Without ``--data`` it makes a data dir first (``knoxel run experiment1 --until plan`` in a
temporary folder, about 15 s). Then, alternating so that both see the same machine load, it
times ``knoxel show ARTIFACT --data DIR`` and ``python -c "import pandas;
print(pandas.read_parquet(FILE))"`` on the Parquet file of the version ``show`` prints, each
``--repeat`` times, and reports the medians and their ratio beside the target (issue 22:
``show`` at most 2x the bare read).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / ".venv" / "bin"
TARGET_RATIO = 2.0


def _timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    return wall


def parquet_file(data: Path, artifact: str) -> Path:
    """The Parquet file of the version `knoxel show` prints (the latest run's)."""
    sys.path.insert(0, str(ROOT))
    from knoxel.store import Store

    store = Store(data)
    path = store.file(store.current(artifact))
    if path.suffix != ".parquet":
        sys.exit(f"{artifact} in {data}: {path.name} is no Parquet file; pick a table artifact")
    return path


def make_data(tmp: Path) -> Path:
    data = tmp / "data"
    _timed([str(BIN / "knoxel"), "run", "scenarios/experiment1.yaml", "--data", str(data), "--until", "plan"])
    return data


def measure(data: Path, artifact: str = "plan", repeat: int = 7) -> dict:
    path = parquet_file(data, artifact)
    show = [str(BIN / "knoxel"), "show", artifact, "--data", str(data)]
    bare = [str(BIN / "python"), "-c", f"import pandas; print(pandas.read_parquet({str(path)!r}))"]
    _timed(show), _timed(bare)  # one of each unmeasured: the file and the modules in the page cache
    shows, bares = [], []
    for _ in range(repeat):
        shows.append(_timed(show))
        bares.append(_timed(bare))
    s, b = statistics.median(shows), statistics.median(bares)
    return {"artifact": artifact, "show_s": s, "bare_s": b, "ratio": s / b, "target_ratio": TARGET_RATIO,
            "met": s <= TARGET_RATIO * b, "repeat": repeat, "load": os.getloadavg()[0]}


def rows(m: dict) -> list[list[str]]:
    a = m["artifact"]
    return [
        ["show", f"bare `python -c \"import pandas; print(pandas.read_parquet(...))\"` on {a}", f"{m['bare_s']:.2f}",
         f"s wall, median of {m['repeat']} (same run)"],
        ["show", f"`knoxel show {a} --data D`", f"{m['show_s']:.2f} = {m['ratio']:.1f}x bare",
         f"target <= {m['target_ratio']:g}x bare: {'met' if m['met'] else 'NOT met'}"],
        ["show", "1-min load average at the end", f"{m['load']:.1f}", "on nproc cores"],
    ]


def target_rows(m: dict) -> list[list[str]]:
    """Issue 22's figure of this benchmark: [figure, measured, target, met]."""
    return [[f"`knoxel show {m['artifact']}` (wall)",
             f"{m['show_s']:.2f} s = {m['ratio']:.1f}x bare pandas read ({m['bare_s']:.2f} s, same run)",
             f"<= {m['target_ratio']:g}x bare = {m['target_ratio'] * m['bare_s']:.2f} s", "yes" if m["met"] else "no"]]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=None, help="a data dir with the artifact (default: make one)")
    ap.add_argument("--artifact", default="plan")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = ap.parse_args(argv)
    tmp = None
    try:
        if args.data is None:
            tmp = Path(tempfile.mkdtemp(prefix="knoxel-show-"))
            args.data = make_data(tmp)
        m = measure(args.data, args.artifact, args.repeat)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        print(json.dumps(m))
        return
    sys.path.insert(0, str(ROOT))
    from benchmarks._table import print_table

    print_table(["benchmark", "case", "figure", "unit / target"], rows(m))
    print("\nissue 22 targets:\n")
    print_table(["figure", "measured", "target", "met"], target_rows(m))


if __name__ == "__main__":
    main()
