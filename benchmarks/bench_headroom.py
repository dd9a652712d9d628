"""How much cheaper than the paper's algorithms can a schedule be at all?

On random instances (separated / two-bisector / overlap, as in
``bench_astar.py``) solved to proven optimality by A*, the optimum ÷ the
cheapest of CH2C, MWPMexpand (with its GLC fallback) and GLC ("paper
best"), per n and family: the mean, the least, and how many instances
have an optimum at most 0.75 of the paper best (the target of issue 13,
which no planner can beat on an instance where the optimum does not).
Unit costs; instances A* does not prove within ``--time-limit`` are
counted but left out of the ratios. With ``--portfolio S``, also
``portfolio`` for S seconds (process time) *without* its whole-instance
exact A* step (``exact_max_n=0``), as it runs above 12 tiles: its cost ÷
the paper best and ÷ the optimum show how much of the headroom the local
search reaches on its own.

    python benchmarks/bench_headroom.py [--ns 6 8 10] [--count 24]
        [--time-limit 60] [--portfolio 10]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench_astar import KINDS, instances

from instances.result import Result
from solvers.registry import solve

PAPER = (("ch2c", {}), ("mwpm", {"fallback": "glc"}), ("glc", {}))


def cheapest(inst, runs=PAPER) -> Result | None:
    """The cheapest run with a (verified) schedule among ``runs``
    (``(algorithm, params)`` pairs), or ``None``."""
    done = [r for r in (solve(inst, a, **p) for a, p in runs)
            if r.cost is not None and r.schedule is not None]
    return min(done, key=lambda r: r.cost, default=None)


def paper_best(inst) -> float | None:
    best = cheapest(inst)
    return None if best is None else best.cost


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ns", type=int, nargs="+", default=[6, 8, 10])
    ap.add_argument("--count", type=int, default=24)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--portfolio", type=float, default=None, metavar="S")
    args = ap.parse_args(argv)
    pf = args.portfolio is not None
    print("| n | family | proved | opt ÷ paper best: mean | least | "
          "≤ 0.75 |" + (" portfolio ÷ paper best | portfolio ÷ opt |"
                        if pf else ""))
    print("|---|---|---|---|---|---|" + ("---|---|" if pf else ""))
    for n in args.ns:
        rows: list[tuple[str, tuple[float, float, float] | None]] = []
        for i, inst in enumerate(instances(n, args.count, args.seed)):
            res = solve(inst, "astar", time_limit=args.time_limit,
                        clock="process")
            pb = paper_best(inst)
            ok = res.status.value == "optimal" and res.cost and pb
            pc = float("nan")
            if ok and pf:
                pc = solve(inst, "portfolio", time_limit=args.portfolio,
                           clock="process", exact_max_n=0).cost
            rows.append((KINDS[i % 3],
                         (res.cost, pb, pc) if ok else None))
        for fam in (*KINDS, "all"):
            rr = [r for k, r in rows if fam in ("all", k)]
            q = [r for r in rr if r is not None]
            if not q:
                print(f"| {n} | {fam} | 0/{len(rr)} | – | – | – |"
                      + (" – | – |" if pf else ""))
                continue
            ratio = [o / p for o, p, _ in q]
            extra = ""
            if pf:
                extra = (f" {statistics.mean(c / p for _, p, c in q):.3f} |"
                         f" {statistics.mean(c / o for o, _, c in q):.3f} |")
            print(f"| {n} | {fam} | {len(q)}/{len(rr)} | "
                  f"{statistics.mean(ratio):.3f} | {min(ratio):.3f} | "
                  f"{sum(x <= 0.75 for x in ratio)} |" + extra, flush=True)


if __name__ == "__main__":
    main()
