"""Lower-bound quality and speed.

1. Quality: mean (min) LB/OPT per bound on random instances (tests/shapes,
   n = 2..5, all kinds), OPT from the brute force of tests/brute.py (an
   upper estimate of OPT within bbox+2; see its docstring), for the unit
   model and some weighted models.
2. Speed: seconds per call of each bound, and of tsp_paper, on the
   generators' families at n = 10 … 1000.
3. ``--marginal`` (only this section): the marginal bound against the
   best of the other bounds, both ÷ OPT (exact A*), on separated /
   bisectors / overlap instances n = 6, 8, and its time per call (with
   whether the search ended exactly or on its budget) at n = 10, 30,
   1000, and (without OPT) how often it beats the others at n = 10.

    python benchmarks/bench_bounds.py [--count 150] [--sizes 10 100 1000]
    python benchmarks/bench_bounds.py --marginal [--marginal-count 8]
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import brute
from shapes import random_instance

from instances import CostModel
from instances.generators import generate_one
from lower_bounds import BOUNDS, State, all_bounds, tsp_paper
from lower_bounds.marginal import BUDGET, marginal_optimum
from solvers.registry import solve

MODELS = {
    "unit": CostModel.unit(),
    "lambda=0.5": CostModel.lam(0.5),
    "pickup=3": CostModel.expensive_pickup(3),
}


def quality(count: int, seed: int) -> None:
    rng = random.Random(seed)
    kinds = ("separated", "bisectors", "overlap")
    insts = [random_instance(rng.randint(2, 5), rng, kinds[i % 3])
             for i in range(count)]
    for mname, cost in MODELS.items():
        ratios: dict[str, list[float]] = {k: [] for k in BOUNDS}
        ratios["max(trip_matching, count_far)"] = []
        ratios["max(all)"] = []
        t0 = time.perf_counter()
        for inst in insts:
            opt = brute.optimum(inst, cost=cost)
            if opt == 0:
                continue
            b = all_bounds(inst, None, cost)
            for k, v in b.items():
                ratios[k].append(v / opt)
            ratios["max(trip_matching, count_far)"].append(
                max(b["trip_matching"], b["count_far"]) / opt)
            ratios["max(all)"].append(max(b.values()) / opt)
        dt = time.perf_counter() - t0
        print(f"\nLB/OPT, {mname}, {len(insts)} instances n=2..5 "
              f"(brute force {dt:.1f} s)")
        print(f"  {'bound':32s} {'mean':>6s} {'min':>6s} {'=OPT':>6s}")
        for k, rs in ratios.items():
            tight = sum(r > 1 - 1e-9 for r in rs) / len(rs)
            print(f"  {k:32s} {statistics.mean(rs):6.3f} {min(rs):6.3f} "
                  f"{tight:6.1%}")


def speed(sizes: list[int], seed: int) -> None:
    print("\nseconds per call (one instance per family and size)")
    names = list(BOUNDS)
    print(f"  {'family':12s} {'n':>5s} "
          + " ".join(f"{k[:13]:>13s}" for k in names))
    for n in sizes:
        for fam in ("snakey", "overlapping"):
            inst = generate_one(fam, seed, 0, tiles=(n, n))
            row = []
            for k in names:
                f = BOUNDS[k]
                reps = 1 if n >= 500 else (3 if n >= 100 else 20)
                t0 = time.perf_counter()
                for _ in range(reps):
                    f(inst)
                row.append((time.perf_counter() - t0) / reps)
            print(f"  {fam:12s} {inst.n:5d} "
                  + " ".join(f"{t:13.5f}" for t in row))


def tsp_speed(sizes: list[int], seed: int, limit: float) -> None:
    print(f"\ntsp_paper (CP-SAT, 1 worker, limit {limit:g} s)")
    for n in sizes:
        inst = generate_one("snakey", seed, 0, tiles=(n, n))
        t0 = time.perf_counter()
        r = tsp_paper(inst, time_limit=limit)
        dt = time.perf_counter() - t0
        print(f"  n={inst.n:4d} value={r.value:8.0f} status={r.status:8s} "
              f"gap={r.gap} {dt:6.2f} s")


def marginal_quality(count: int, sizes: list[int], seed: int,
                     limit: float) -> None:
    """Mean / max of marginal ÷ OPT and best-other ÷ OPT, and how often
    the marginal bound is strictly larger."""
    print(f"\nmarginal vs best of the other bounds, ÷ OPT (exact A*, "
          f"limit {limit:g} s), {count} instances per kind and n")
    print(f"  {'kind':10s} {'n':>3s} {'#':>3s} {'marg mean':>9s} "
          f"{'max':>6s} {'other mean':>10s} {'max':>6s} {'m>other':>8s} "
          f"{'exact':>6s} {'t/call':>7s}")
    others = {k: f for k, f in BOUNDS.items() if k != "marginal"}
    for n in sizes:
        for kind in ("separated", "bisectors", "overlap"):
            rng = random.Random(seed * 1000 + n)
            rm, ro, better, exact, ts = [], [], 0, 0, []
            for _ in range(count):
                inst = random_instance(n, rng, kind)
                res = solve(inst, "astar", time_limit=limit)
                if res.status.value != "optimal":
                    continue
                s = State.initial(inst)
                t0 = time.perf_counter()
                v, ex, _ = marginal_optimum(s.tiles, s.robot, False,
                                            inst.target, CostModel.unit())
                ts.append(time.perf_counter() - t0)
                o = max(f(inst, None, None) or 0.0 for f in others.values())
                rm.append(v / res.cost)
                ro.append(o / res.cost)
                better += v > o + 1e-9
                exact += ex
            if not rm:
                continue
            print(f"  {kind:10s} {n:3d} {len(rm):3d} "
                  f"{statistics.mean(rm):9.3f} {max(rm):6.3f} "
                  f"{statistics.mean(ro):10.3f} {max(ro):6.3f} "
                  f"{better:4d}/{len(rm):<3d} {exact:3d}/{len(rm):<3d}"
                  f"{statistics.mean(ts):6.2f}s")


def marginal_vs_other(count: int, sizes: list[int], seed: int) -> None:
    """Without OPT (too slow at these sizes): how often the marginal bound
    beats the best other bound, and their ratio."""
    print("\nmarginal ÷ best other bound (no OPT), default budget")
    others = {k: f for k, f in BOUNDS.items() if k != "marginal"}
    for n in sizes:
        for kind in ("separated", "bisectors", "overlap"):
            rng = random.Random(seed * 7 + n)
            ratios, better, exact, ts = [], 0, 0, []
            for _ in range(count):
                inst = random_instance(n, rng, kind)
                s = State.initial(inst)
                t0 = time.perf_counter()
                v, ex, _ = marginal_optimum(s.tiles, s.robot, False,
                                            inst.target, CostModel.unit())
                ts.append(time.perf_counter() - t0)
                o = max(f(inst, None, None) or 0.0 for f in others.values())
                ratios.append(v / o)
                better += v > o + 1e-9
                exact += ex
            print(f"  {kind:10s} n={n:3d}: marg/other mean "
                  f"{statistics.mean(ratios):.3f} min {min(ratios):.3f} "
                  f"max {max(ratios):.3f}; marg > other {better}/{count}; "
                  f"exact {exact}/{count}; {statistics.mean(ts):.2f} s/call")


def marginal_speed(sizes: list[int], seed: int) -> None:
    print(f"\nmarginal: seconds per call at the root (budget {BUDGET} "
          f"expansions; above 16 tiles it declines)")
    rng = random.Random(seed)
    for n in sizes:
        for kind in ("separated", "bisectors"):
            inst = (random_instance(n, rng, kind) if n <= 40
                    else generate_one("snakey", seed, 0, tiles=(n, n)))
            t0 = time.perf_counter()
            v = BOUNDS["marginal"](inst, None, None)
            dt = time.perf_counter() - t0
            other = max(f(inst, None, None) or 0.0
                        for k, f in BOUNDS.items() if k != "marginal")
            print(f"  {inst.name:24s} n={inst.n:4d} value={v} "
                  f"other={other:g} {dt:7.3f} s")
            if n > 40:
                break


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sizes", type=int, nargs="+",
                    default=[10, 30, 100, 300, 1000])
    ap.add_argument("--tsp-sizes", type=int, nargs="+",
                    default=[10, 30, 60])
    ap.add_argument("--tsp-limit", type=float, default=10.0)
    ap.add_argument("--marginal", action="store_true",
                    help="only the marginal-bound section")
    ap.add_argument("--marginal-count", type=int, default=8)
    ap.add_argument("--marginal-sizes", type=int, nargs="+",
                    default=[6, 8])
    ap.add_argument("--astar-limit", type=float, default=30.0)
    args = ap.parse_args()
    if args.marginal:
        marginal_quality(args.marginal_count, args.marginal_sizes,
                         args.seed, args.astar_limit)
        marginal_vs_other(args.marginal_count, [10], args.seed)
        marginal_speed([10, 30, 1000], args.seed)
        return
    quality(args.count, args.seed)
    speed(args.sizes, args.seed)
    tsp_speed(args.tsp_sizes, args.seed, args.tsp_limit)


if __name__ == "__main__":
    main()
