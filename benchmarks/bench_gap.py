"""Where the optimum lies above the trip matching, and of what it is made.

For random instances (separated / two-bisector / overlap, as in
``bench_astar.py``) solved to proven optimality by A*, split ``OPT − TM``
(TM = :func:`lower_bounds.trip_matching_bound`) into the optimal
schedule's empty moves and its extra hand work (``pickups + dropoffs +
loaded moves − TM``, ≥ 0 by the trip matching's chain argument), and
print OPT ÷ TM and OPT ÷ the best registered bound. Unit costs.

    python benchmarks/bench_gap.py [--ns 6 8] [--count 21] [--time-limit 60]

A bound that charges the empty moves is what the exact search lacks:
on separated and two-bisector instances they are most of the gap.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench_astar import KINDS, instances

from lower_bounds import all_bounds
from solvers.registry import solve


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ns", type=int, nargs="+", default=[6, 8])
    ap.add_argument("--count", type=int, default=21)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    print("| n | family | proved | OPT − TM | empty moves | extra hand "
          "work | OPT ÷ TM | OPT ÷ best bound |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.ns:
        rows = []
        for i, inst in enumerate(instances(n, args.count, args.seed)):
            res = solve(inst, "astar", time_limit=args.time_limit,
                        clock="process")
            if res.status.value != "optimal" or not res.cost:
                continue
            b = all_bounds(inst)
            c = res.counters or {}
            tm = b["trip_matching"]
            hand = c["pickup"] + c["dropoff"] + c["move_loaded"]
            rows.append((KINDS[i % 3], res.cost, tm, hand - tm,
                         c["move_empty"], max(b.values())))
        for k in KINDS:
            rr = [x for x in rows if x[0] == k]
            if not rr:
                continue
            gap = sum(x[1] - x[2] for x in rr)
            emp = sum(x[4] for x in rr)
            extra = sum(x[3] for x in rr)
            share = f" ({emp / gap:.0%})" if gap > 0 else ""
            print(f"| {n} | {k} | {len(rr)} | {gap:.0f} | {emp}{share} "
                  f"| {extra:.0f} | "
                  f"{statistics.mean(x[1] / x[2] for x in rr):.3f} | "
                  f"{statistics.mean(x[1] / x[5] for x in rr):.3f} |",
                  flush=True)


if __name__ == "__main__":
    main()
