"""Benchmark CH2C: runtime and makespan at n = 100, 1,000, 10,000 on
separated Boxy/Snakey instances, the bundled sets, and cProfile hot spots.

Run: ``python benchmarks/bench_ch2c.py [--sizes 100 1000 10000]
[--sets] [--profile N]``. Figures are printed, nothing is asserted.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time
from pathlib import Path

from instances.cost import CostModel
from instances.generators import boxy_family, snakey_family
from instances.io import read_instances
from solvers.registry import solve

DATA = Path(__file__).resolve().parent.parent / "instances" / "data"


def _row(label: str, res, secs: float) -> str:
    c = res.counters or {}
    return (f"{label:<28} {res.status!s:<9} {secs:7.2f} s  makespan "
            f"{c.get('makespan', '-'):>9}  pickups {c.get('pickup', '-'):>6}"
            f"  disp {c.get('tile_displacement', '-'):>8}  L1 "
            f"{res.meta.get('l1_matching', '-'):>8}  "
            f"{res.meta.get('ch2c_path', '')}")


def sizes(ns: list[int], seeds: int) -> None:
    print("== scaling (separated, horizontal bisector, gap 1-10) ==")
    for n in ns:
        for fam, gen in (("boxy", boxy_family), ("snakey", snakey_family)):
            for s in range(seeds):
                inst = gen(s, tiles=n, case="horizontal")
                t0 = time.perf_counter()
                res = solve(inst, "ch2c")
                t_all = time.perf_counter() - t0
                print(_row(f"{fam} n={n} seed={s}", res, t_all),
                      f"(planner {res.runtime_s:.2f} s)")


def sets(params: dict) -> None:
    print(f"== bundled sets (unit cost) {params or ''} ==")
    for path in sorted(DATA.glob("*.jsonl")):
        insts = read_instances(path)
        t0 = time.perf_counter()
        ok = cost = pick = 0
        for inst in insts:
            r = solve(inst, "ch2c", cost=CostModel.unit(), **params)
            if r.schedule is not None:
                ok += 1
                cost += r.cost
                pick += r.counters["pickup"]
        secs = time.perf_counter() - t0
        k = max(ok, 1)
        print(f"{path.stem:<12} solved {ok}/{len(insts)}  mean cost "
              f"{cost / k:9.1f}  mean pickups {pick / k:7.1f}  "
              f"total {secs:7.1f} s")


def profile(n: int) -> None:
    inst = snakey_family(0, tiles=n, case="horizontal")
    pr = cProfile.Profile()
    pr.enable()
    res = solve(inst, "ch2c")
    pr.disable()
    print(f"== cProfile snakey n={n}: {res.status}, {res.runtime_s:.2f} s ==")
    out = io.StringIO()
    pstats.Stats(pr, stream=out).sort_stats("tottime").print_stats(12)
    print(out.getvalue())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="*", default=[100, 1000])
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--sets", action="store_true")
    ap.add_argument("--profile", type=int, default=0)
    ap.add_argument("--param", action="append", default=[],
                    help="ch2c option for --sets, e.g. bisector=best")
    a = ap.parse_args()
    if a.sizes:
        sizes(a.sizes, a.seeds)
    if a.profile:
        profile(a.profile)
    if a.sets:
        sets(dict(p.split("=", 1) for p in a.param))


if __name__ == "__main__":
    main()
