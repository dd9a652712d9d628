"""Figures for the ``portfolio`` algorithm (unit costs, every schedule
verified through solvers.registry).

Modes (``--mode``):

- ``sets``: the first ``--count`` instances of each bundled set
  (instances/data/*.jsonl) at ``--time-limit`` seconds: per set the mean,
  median and max of cost ÷ cheapest paper algorithm (CH2C, MWPMexpand with
  GLC fallback, GLC, as run inside the portfolio), the number never worse,
  the mean cost ÷ ``lower_bounds.best_lower_bound`` (certified ratio), and
  which neighbourhoods paid (share of the total gain);
- ``small``: the small reproduction instances (n = 4..7,
  experiments.reproduce._small_instances) against the exact optimum
  (A*, proven);
- ``curve``: cost ÷ cheapest paper algorithm at several time limits
  (``--limits``) on ``--per-size`` instances of each ``--sizes`` (bisector
  and overlapping generators).

Usage::

    python benchmarks/bench_portfolio.py --mode sets --count 20 --time-limit 10
    python benchmarks/bench_portfolio.py --mode small --count 60 \\
        --time-limit 10
    python benchmarks/bench_portfolio.py --mode curve --sizes 50,200 \\
        --limits 1,3,10,30
    python benchmarks/bench_portfolio.py --mode sets --count 30 \\
        --sets boxy,overlapping --params '{"threshold": 0}'   # ablation
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from instances.io import read_instances
from solvers.registry import solve

DATA = Path(__file__).resolve().parents[1] / "instances" / "data"
SETS = ("boxy", "snakey", "overlapping", "bisector")


#: Extra portfolio parameters (``--params``), e.g. ``{"threshold": 0}``.
PARAMS: dict = {}


def _run(inst, limit: float, seed: int = 0) -> dict:
    t = time.perf_counter()
    r = solve(inst, "portfolio", time_limit=limit, seed=seed, **PARAMS)
    wall = time.perf_counter() - t
    m = r.meta
    return {"name": inst.name, "n": inst.n, "cost": r.cost,
            "paper": m.get("paper_best"), "lb": r.lower_bound,
            "start": m.get("start_cost"), "wall": wall,
            "gain": {k: v["gain"] for k, v in
                     m.get("neighbourhoods", {}).items()},
            "status": r.status.value}


def _fmt(vals: list[float]) -> str:
    return (f"{statistics.fmean(vals):.3f} | {statistics.median(vals):.3f}"
            f" | {max(vals):.3f}")


def mode_sets(count: int, limit: float, sets: tuple[str, ...] = SETS
              ) -> None:
    print(f"portfolio, first {count} instances per set, {limit:g} s "
          "(wall clock, shared machine)\n")
    print("| set | n range | ÷ paper best: mean | median | max"
          " | never worse | phase 1 ÷ paper best | ÷ best bound (mean)"
          " | max wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    gains: dict[str, float] = defaultdict(float)
    for s in sets:
        rows = []
        for inst in list(read_instances(DATA / f"{s}.jsonl"))[:count]:
            row = _run(inst, limit)
            rows.append(row)
            for k, v in row["gain"].items():
                gains[k] += v / row["paper"]
            print(f"  {row['name']} n={row['n']} cost={row['cost']} "
                  f"paper={row['paper']} lb={row['lb']} "
                  f"wall={row['wall']:.1f}", file=sys.stderr)
        ratio = [r["cost"] / r["paper"] for r in rows]
        start = [r["start"] / r["paper"] for r in rows]
        cert = [r["cost"] / r["lb"] for r in rows if r["lb"]]
        ns = [r["n"] for r in rows]
        print(f"| {s} | {min(ns)}–{max(ns)} | {_fmt(ratio)} | "
              f"{sum(x <= 1 + 1e-9 for x in ratio)}/{len(rows)} | "
              f"{statistics.fmean(start):.3f} | "
              f"{statistics.fmean(cert):.3f} | "
              f"{max(r['wall'] for r in rows):.1f} |")
    tot = sum(gains.values()) or 1.0
    print("\nshare of the search's gain per neighbourhood: "
          + ", ".join(f"{k} {v / tot:.0%}" for k, v in
                      sorted(gains.items(), key=lambda kv: -kv[1])))


def mode_small(count: int, limit: float) -> None:
    from experiments.reproduce import _small_instances

    ratios, ratios_paper = [], []
    insts = _small_instances(count)
    # compile first: with a cold numba cache the first timed run compiled
    # kernels inside its limit and skipped its exact step (1.312 × the
    # optimum on boxy-0000 in session 17, 1.000 when rerun)
    solve(insts[0], "astar", time_limit=120)
    _run(insts[0], limit)
    for inst in insts:
        opt = solve(inst, "astar", time_limit=120)
        if opt.status.value != "optimal":
            print(f"  {inst.name}: no proof, skipped", file=sys.stderr)
            continue
        row = _run(inst, limit)
        ratios.append(row["cost"] / opt.cost)
        ratios_paper.append(row["paper"] / opt.cost)
    print(f"small instances ({len(ratios)} with a proven optimum), "
          f"{limit:g} s: portfolio ÷ optimum mean/median/max "
          f"{_fmt(ratios)}; paper best ÷ optimum {_fmt(ratios_paper)}")


def mode_curve(sizes: list[int], limits: list[float], per: int) -> None:
    from instances.generators import generate_one

    print("| instance | n | " + " | ".join(f"{t:g} s" for t in limits)
          + " |")
    print("|---|---|" + "---|" * len(limits))
    for n in sizes:
        for fam in ("bisector", "overlapping"):
            for k in range(per):
                inst = generate_one(fam, 7, k, tiles=n)
                cells = []
                for t in limits:
                    row = _run(inst, t)
                    cells.append(f"{row['cost'] / row['paper']:.3f}")
                print(f"| {inst.name} | {n} | " + " | ".join(cells) + " |",
                      flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mode", choices=("sets", "small", "curve"),
                    default="sets")
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--sizes", default="50,200")
    ap.add_argument("--limits", default="1,3,10,30")
    ap.add_argument("--per-size", type=int, default=1)
    ap.add_argument("--sets", default=",".join(SETS))
    ap.add_argument("--params", default="{}",
                    help="JSON object of portfolio parameters (ablations)")
    a = ap.parse_args()
    PARAMS.update(json.loads(a.params))
    if a.mode == "sets":
        mode_sets(a.count, a.time_limit, tuple(a.sets.split(",")))
    elif a.mode == "small":
        mode_small(a.count, a.time_limit)
    else:
        mode_curve([int(x) for x in a.sizes.split(",")],
                   [float(x) for x in a.limits.split(",")], a.per_size)


if __name__ == "__main__":
    main()
