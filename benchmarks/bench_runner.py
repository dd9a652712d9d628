"""Runner throughput: runs per second on a bundled set, 1 and 2 workers.

    python benchmarks/bench_runner.py [--set boxy] [--count 200]
        [--algorithms ch2c glc mwpm] [--bounds]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from experiments.runner import make_jobs, run
from instances.generators import load_bundled


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", default="boxy")
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--algorithms", nargs="+",
                    default=["ch2c", "glc", "mwpm"])
    ap.add_argument("--bounds", action="store_true",
                    help="also compute best_lower_bound per row")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    a = ap.parse_args()
    insts = load_bundled(a.set)[: a.count]
    jobs = make_jobs({a.set: insts}, a.algorithms, with_bounds=a.bounds)
    print(f"{len(jobs)} runs: {a.set}[:{a.count}] x {a.algorithms}, "
          f"bounds={a.bounds}")
    for w in a.workers:
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            rows = run(jobs, Path(d) / "r.jsonl", workers=w,
                       progress=False)
            dt = time.perf_counter() - t0
        bad = sum(r["status"] not in ("feasible", "optimal", "failed")
                  for r in rows)
        print(f"workers={w}: {len(rows)} rows in {dt:.1f} s = "
              f"{len(rows) / dt:.1f} runs/s (error rows: {bad})")


if __name__ == "__main__":
    main()
