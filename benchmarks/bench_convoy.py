"""The convoy planner alone (solvers/convoy.py) on the bundled sets and at
n = 1,000: cost ÷ the cheapest paper algorithm (the stored paper best of
``docs/best_known``), ÷ the stored best-known cost, the share of crawl
hops among its trips, seconds.

    python benchmarks/bench_convoy.py [--first 20] [--sets boxy,bisector]
        [--restarts 1] [--large]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from experiments.best_known import (
    DEFAULT_DIR,
    _bundled,
    read_entries,
    set_path,
)
from instances.generators import generate_one
from solvers.neighbourhoods import to_trips
from solvers.registry import solve

SETS = ("boxy", "snakey", "overlapping", "bisector")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--first", type=int, default=20)
    ap.add_argument("--sets", default=",".join(SETS))
    ap.add_argument("--restarts", type=int, default=1)
    ap.add_argument("--large", action="store_true",
                    help="also generated bisector and boxy, n = 1,000 "
                         "(against GLC)")
    a = ap.parse_args()
    print("| set | solved | ÷ paper best (mean) | worst | ÷ best-known "
          "| hops ÷ trips | s per instance |")
    print("|---|---|---|---|---|---|---|")
    for s in a.sets.split(","):
        entries = read_entries(set_path(DEFAULT_DIR, s))
        vp, vb, hop, secs = [], [], [], []
        for ix, inst in enumerate(_bundled(s)[:a.first]):
            t = time.perf_counter()
            r = solve(inst, "convoy", restarts=a.restarts)
            secs.append(time.perf_counter() - t)
            if r.cost is None:
                continue
            e = entries[ix]
            vp.append(r.cost / e["meta"]["paper_best"])
            vb.append(r.cost / e["weighted_cost"])
            tr = to_trips(r.schedule)
            hop.append(sum(1 for x in tr if not x.empty and len(x.loaded)
                           == 1) / len(tr))
        print(f"| {s} | {len(vp)}/{a.first} | {statistics.mean(vp):.3f} | "
              f"{max(vp):.3f} | {statistics.mean(vb):.3f} | "
              f"{statistics.mean(hop):.2f} | {statistics.mean(secs):.2f} |",
              flush=True)
    if a.large:
        for fam in ("bisector", "boxy"):
            inst = generate_one(fam, 1, 0, tiles=(1000, 1000))
            t = time.perf_counter()
            r = solve(inst, "convoy", restarts=a.restarts)
            dt = time.perf_counter() - t
            g = solve(inst, "glc")
            print(f"generated {fam} n = {inst.n}: convoy {r.cost} "
                  f"({dt:.1f} s), GLC {g.cost}, ratio "
                  f"{(r.cost or float('nan')) / g.cost:.3f}", flush=True)


if __name__ == "__main__":
    main()
