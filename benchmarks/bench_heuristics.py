"""Speed and quality figures for GLC and MWPMexpand (and optionally RRT*).

Prints (unit costs; every schedule verified through solvers.registry):

1. time, makespan and pickups of GLC and MWPMexpand on separated blob
   (tests.shapes.random_polyomino) and snake (instances.generators.snakey)
   shapes, target 2 rows below the start, n = 100 and 1000 (``--big``:
   GLC also at 10,000);
2. MWPMexpand failure rates (literal and scan) on 200 random instances per
   kind of tests.shapes.random_instance (n = 2..30), by reason;
3. (``--rrt``) RRT* against GLC on small random instances;
4. per bundled set (instances/data/*.jsonl): solve rate, mean cost, mean
   pickups and total seconds per algorithm (``--per-set`` instances each).

Usage::

    python benchmarks/bench_heuristics.py [--big] [--per-set 250]
        [--profile] [--skip-sets] [--rrt]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import random
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from shapes import random_instance, random_polyomino, shift

from instances import Instance
from instances.cost import CostModel
from instances.generators import snakey
from instances.result import Status
from solvers.registry import solve

OK = (Status.FEASIBLE, Status.OPTIMAL)


def separated(n: int, shape: str, seed: int, gap: int = 2) -> Instance:
    rng = random.Random(seed)
    if shape == "blob":
        s, t = random_polyomino(n, rng), random_polyomino(n, rng)
    else:
        s, t = set(snakey(n, rng)), set(snakey(n, rng))
    dy = min(y for _, y in s) - max(y for _, y in t) - gap
    return Instance(frozenset(s), frozenset(shift(t, 0, dy)),
                    name=f"sep-{shape}-{n}-{seed}")


def scaling(big: bool) -> None:
    print("== scaling: separated shapes, gap 2 (unit costs) ==")
    print(f"{'alg':5} {'shape':6} {'n':>6} {'status':9} {'wall s':>8} "
          f"{'cpu s':>7} {'makespan':>9} {'pickups':>8}  note")
    solve(separated(30, "blob", seed=0), "glc")  # warm-up (imports)
    sizes = [100, 1000] + ([10_000] if big else [])
    for n in sizes:
        for shape in ("blob", "snake"):
            inst = separated(n, shape, seed=1)
            for alg in ("glc", "mwpm"):
                if n > 1000 and alg == "mwpm":
                    continue
                t0 = time.perf_counter()
                c0 = time.process_time()
                res = solve(inst, alg)
                dt = time.perf_counter() - t0
                ct = time.process_time() - c0
                note = res.meta.get("reason", "")
                if res.status in OK:
                    print(f"{alg:5} {shape:6} {n:>6} {res.status.value:9} "
                          f"{dt:8.2f} {ct:7.2f} {res.cost:9.0f} "
                          f"{res.counters['pickup']:8d}  {note}")
                else:
                    print(f"{alg:5} {shape:6} {n:>6} {res.status.value:9} "
                          f"{dt:8.2f} {ct:7.2f} {'-':>9} {'-':>8}  {note} "
                          f"(placed {res.meta.get('tiles_placed')})")
                sys.stdout.flush()


def failure_rates(count: int = 200) -> None:
    print(f"== MWPMexpand on {count} random instances per kind "
          "(n = 2..30) ==")
    for kind in ("separated", "bisectors", "overlap"):
        rng = random.Random(f"bench-{kind}")
        insts = [random_instance(rng.randint(2, 30), rng, kind)
                 for _ in range(count)]
        for mode in ("literal", "scan"):
            reasons: Counter[str] = Counter()
            invalid = 0
            for inst in insts:
                res = solve(inst, "mwpm", mode=mode)
                if res.status not in OK:
                    reasons[res.meta["reason"]] += 1
                    invalid += "internal" in res.meta["reason"]
            failed = sum(reasons.values())
            detail = ", ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
            print(f"{kind:10} {mode:8} failed {failed:3d}/{count} "
                  f"({100 * failed / count:5.1f} %)  invalid {invalid}  "
                  f"[{detail}]")


def bundled(per_set: int) -> None:
    data = Path(__file__).resolve().parents[1] / "instances" / "data"
    files = sorted(data.glob("*.jsonl"))
    if not files:
        print("== bundled sets: none found ==")
        return
    from instances.generators import load_bundled

    print(f"== bundled sets (first {per_set} instances each) ==")
    print(f"{'set':12} {'alg':5} {'solved':>9} {'mean cost':>10} "
          f"{'mean pickups':>13} {'seconds':>8}")
    for f in files:
        insts = load_bundled(f.stem)[:per_set]
        for alg in ("glc", "mwpm"):
            t0 = time.perf_counter()
            costs, picks = [], []
            for inst in insts:
                res = solve(inst, alg, cost=CostModel.unit())
                if res.status in OK:
                    costs.append(res.cost)
                    picks.append(res.counters["pickup"])
            dt = time.perf_counter() - t0
            mc = sum(costs) / len(costs) if costs else float("nan")
            mp = sum(picks) / len(picks) if picks else float("nan")
            print(f"{f.stem:12} {alg:5} {len(costs):4d}/{len(insts):<4d} "
                  f"{mc:10.1f} {mp:13.1f} {dt:8.1f}")
            sys.stdout.flush()


def rrt_vs_glc(count: int = 30) -> None:
    print(f"== RRT* (60 iterations) vs GLC on {count} random instances "
          "(n = 2..20) ==")
    rng = random.Random("bench-rrt")
    ratios = []
    t0 = time.perf_counter()
    for _ in range(count):
        inst = random_instance(rng.randint(2, 20), rng)
        r = solve(inst, "rrt")
        g = solve(inst, "glc")
        if r.status in OK and g.status in OK and g.cost:
            ratios.append(r.cost / g.cost)
    better = sum(x < 1 for x in ratios)
    print(f"solved {len(ratios)}/{count}, mean cost ratio rrt/glc "
          f"{sum(ratios) / len(ratios):.3f}, better on {better}, "
          f"{time.perf_counter() - t0:.1f} s")


def profile(alg: str, n: int = 1000) -> None:
    inst = separated(n, "blob", seed=1)
    pr = cProfile.Profile()
    pr.enable()
    solve(inst, alg)
    pr.disable()
    s = io.StringIO()
    pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(8)
    print(f"== cProfile {alg}, separated blob n = {n} (tottime) ==")
    print("\n".join(s.getvalue().splitlines()[:22]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", action="store_true",
                    help="also run GLC at n = 10,000")
    ap.add_argument("--per-set", type=int, default=250)
    ap.add_argument("--skip-sets", action="store_true")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--rrt", action="store_true",
                    help="also compare RRT* with GLC on small instances")
    args = ap.parse_args()
    scaling(args.big)
    failure_rates()
    if args.rrt:
        rrt_vs_glc()
    if not args.skip_sets:
        bundled(args.per_set)
    if args.profile:
        profile("glc")
        profile("mwpm")


if __name__ == "__main__":
    main()
