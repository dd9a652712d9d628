"""The paper's TSP baseline on the bundled sets: share proven optimal, gap
and time per instance, with the time limit scaled with n.

    python benchmarks/bench_tsp_baseline.py --count 100
    python benchmarks/bench_tsp_baseline.py --method cpsat --limit 1.5

``--limit`` fixes the time limit; without it
:func:`lower_bounds.tsp_paper.scaled_time_limit` (n²/400 s, 2–60 s) is used.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from instances.generators import load_bundled
from lower_bounds.tsp_paper import scaled_time_limit, tsp_paper


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sets", nargs="+",
                    default=["boxy", "snakey", "overlapping"])
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--method", default="auto")
    ap.add_argument("--limit", type=float)
    a = ap.parse_args()
    print(f"load {os.getloadavg()[0]:.2f}; method {a.method}; limit "
          f"{a.limit if a.limit else 'scaled n^2/400 in [2, 60] s'}")
    print("| set | instances | n | proven optimal | mean gap | max gap | "
          "mean s | max s | by method |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in a.sets:
        insts = load_bundled(name)[:a.count]
        gaps, times, proven, methods = [], [], 0, {}
        for inst in insts:
            lim = a.limit or scaled_time_limit(inst.n)
            t0 = time.perf_counter()
            r = tsp_paper(inst, time_limit=lim, method=a.method)
            times.append(time.perf_counter() - t0)
            proven += r.status == "optimal"
            gaps.append(r.gap or 0.0)
            key = f"{r.method}:{r.status}"
            methods[key] = methods.get(key, 0) + 1
        ns = [i.n for i in insts]
        print(f"| {name} | {len(insts)} | {min(ns)}–{max(ns)} | "
              f"{proven}/{len(insts)} | {100 * statistics.fmean(gaps):.2f} %"
              f" | {100 * max(gaps):.2f} % | {statistics.fmean(times):.2f} | "
              f"{max(times):.1f} | "
              + ", ".join(f"{k} {v}" for k, v in sorted(methods.items()))
              + " |", flush=True)
    print(f"load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
