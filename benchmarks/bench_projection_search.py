"""Benchmark: pruned vs exhaustive projection search (knoxel.learn.projections).

Run: ``python benchmarks/bench_projection_search.py [--budget SECONDS] [--sizes 100 1000 5000]``

Synthetic knoxel tables of about m knoxels (n = 3 properties per object): many traffic-light
like demonstrations with random colours, shapes and layouts (``tests/learn/synthetic.py``).
Two regimes: ``stop`` is the real search (it stops at the first level with a concept),
``all`` evaluates all 136 projections (the worst case: no concept anywhere). For every run
the table gives wall time, linkage computations and the pairwise distances they ran over.
The exhaustive search is given a time budget per run; when it runs out, the row says how
many projections it got through and the time is a lower bound (">").
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._table import print_table  # noqa: E402
from knoxel.learn import LearnParams  # noqa: E402
from knoxel.learn import projections as P  # noqa: E402
from tests.learn.synthetic import knoxels_of, random_demos  # noqa: E402


class _OutOfBudget(Exception):
    pass


def _budgeted(budget: float):
    class Budgeted(P._ExhaustiveEvaluator):
        done = 0

        def __init__(self, domains, params):
            super().__init__(domains, params)
            self.deadline = time.perf_counter() + budget

        def __call__(self, proj):
            if time.perf_counter() > self.deadline:
                raise _OutOfBudget
            out = super().__call__(proj)
            Budgeted.done += 1
            Budgeted.last = self
            return out

    return Budgeted


HEADERS = ["m", "regime", "search", "seconds", "projections", "linkages", "pairs", "result"]


def run(sizes: list[int], budget: float, echo: bool = True) -> list[dict]:
    """Pruned and exhaustive search per size and regime; one dict per run (HEADERS' keys)."""
    params = LearnParams()
    rows: list[dict] = []

    def emit(**row) -> None:
        rows.append(row)
        if echo:
            print(" | ".join(str(v) for v in row.values()), flush=True)

    if echo:
        print(" | ".join(HEADERS))
    for m in sizes:
        k = knoxels_of(random_demos(m, seed=m), seed=m)
        for stop in (True, False):
            regime = "stop" if stop else "all"
            t0 = time.perf_counter()
            r = P.search_projections(k, params, stop=stop)
            dt = time.perf_counter() - t0
            result = f"level {r.level}, {len(r.clusters)} clusters" if stop else f"{len(r.clusters)} clusters"
            emit(m=len(k), regime=regime, search="pruned", seconds=f"{dt:.3f}", projections=len(r.projections),
                 linkages=r.n_clusterings, pairs=f"{r.n_pairs:,}", result=result)
            make = _budgeted(budget)
            make.done = 0
            t0 = time.perf_counter()
            try:
                e = P._search(k, params, make, stop)
                dt = time.perf_counter() - t0
                same = ([(c.projection_id, c.knoxel_ids) for c in e.clusters]
                        == [(c.projection_id, c.knoxel_ids) for c in r.clusters])
                emit(m=len(k), regime=regime, search="exhaustive", seconds=f"{dt:.3f}", projections=len(e.projections),
                     linkages=e.n_clusterings, pairs=f"{e.n_pairs:,}", result="identical" if same else "DIFFERENT")
            except _OutOfBudget:
                dt = time.perf_counter() - t0
                last = make.last
                emit(m=len(k), regime=regime, search="exhaustive", seconds=f">{dt:.1f}", projections=make.done,
                     linkages=last.n_clusterings, pairs=f"{last.n_pairs:,}", result=f"budget of {budget:g} s spent")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 5000])
    ap.add_argument("--budget", type=float, default=60.0, help="time budget of one exhaustive run (s)")
    args = ap.parse_args()
    rows = run(args.sizes, args.budget)
    print()
    print_table(HEADERS, [list(r.values()) for r in rows])


if __name__ == "__main__":
    main()
