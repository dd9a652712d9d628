"""A* benchmarks: exact frontier, speed-up over BFS, anytime ratio.

Usage (the full protocol takes hours; reduce ``--count``/``--time-limit``
on a shared machine)::

    python benchmarks/bench_astar.py --ns 4 6 8 10 12 --count 20 \\
        --time-limit 60 --speedup-ns 6 7 --anytime-ns 20 30 \\
        --anytime-count 10

Sections (``--sections``):

* ``frontier``: ``--count`` random instances per ``n`` (families cycled
  separated / bisectors / overlap, ``tests.shapes.random_instance``), exact
  A* with ``--time-limit`` each; solved counts, times, expansions, and the
  certified gap ``UB/LB`` of the unsolved ones.
* ``speedup``: the same instances solved by ``solvers.bfs.bfs_optimum``
  and by A*; per-instance times and the geometric-mean speed-up.
* ``anytime``: weighted A* (``--weight``) for ``--anytime-ns``, or
  ``--anytime-algorithm lns`` (weighted A* then exact A* windows); the
  best cost, the proven lower bound and the certified ratio ``best/LB``.

``--clock process`` (default) makes the time limit count CPU time of this
process, so that a loaded shared machine does not distort the frontier.
Instances are regenerated deterministically from ``--seed``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import random

from instances import Instance
from solvers.bfs import bfs_optimum
from solvers.registry import solve
from tests.shapes import random_instance

KINDS = ("separated", "bisectors", "overlap")


def instances(n: int, count: int, seed: int) -> list[Instance]:
    rng = random.Random(1000 * seed + n)
    return [random_instance(n, rng, KINDS[i % 3]) for i in range(count)]


def _moment(args: argparse.Namespace) -> dict:
    """``--moment``/``--no-moment`` when given, else the solver default;
    also ``--engine``."""
    out = {"engine": args.engine}
    if args.moment is not None:
        out["moment"] = args.moment
    return out


def _fmt(x: float | None, nd: int = 1) -> str:
    return "-" if x is None else f"{x:.{nd}f}"


def frontier(args: argparse.Namespace) -> None:
    print(f"\n## Frontier: exact A*, {args.count} instances per n, "
          f"{args.time_limit:g} s {args.clock} time each")
    print("| n | solved | sep | bis | ovl | median s | max s | "
          "median exp | unsolved UB/LB (mean, max) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in args.ns:
        rows = []
        for i, inst in enumerate(instances(n, args.count, args.seed)):
            if args.only is not None and i not in args.only:
                continue
            t = time.process_time()
            w = time.perf_counter()
            res = solve(inst, "astar", time_limit=args.time_limit,
                        clock=args.clock, max_states=args.max_states,
                        **_moment(args))
            cpu = time.process_time() - t
            wall = time.perf_counter() - w
            rows.append((KINDS[i % 3], res, cpu, wall))
            if args.verbose:
                print(f"  n={n} {inst.name} {res.status} cost={res.cost} "
                      f"lb={res.lower_bound} cpu={cpu:.1f} "
                      f"wall={wall:.1f} exp={res.meta.get('expanded')} "
                      f"engine={res.meta.get('engine')}", flush=True)
        ok = [r for r in rows if r[1].status.value == "optimal"]
        fam = {k: sum(1 for r in ok if r[0] == k) for k in KINDS}
        tot = {k: sum(1 for r in rows if r[0] == k) for k in KINDS}
        times = [r[2] for r in ok]
        exps = [r[1].meta.get("expanded", 0) for r in ok]
        gaps = [r[1].cost / r[1].lower_bound for r in rows
                if r[1].status.value != "optimal" and r[1].cost
                and r[1].lower_bound]
        print(f"| {n} | {len(ok)}/{len(rows)} | "
              + " | ".join(f"{fam[k]}/{tot[k]}" for k in KINDS)
              + f" | {_fmt(statistics.median(times) if times else None)}"
              f" | {_fmt(max(times) if times else None)}"
              f" | {int(statistics.median(exps)) if exps else '-'}"
              f" | {_fmt(statistics.mean(gaps) if gaps else None, 3)}, "
              f"{_fmt(max(gaps) if gaps else None, 3)} |", flush=True)


def speedup(args: argparse.Namespace) -> None:
    print(f"\n## Speed-up of A* over bfs_optimum ({args.speedup_count} "
          "instances per n, CPU seconds)")
    print("| n | instance | OPT | bfs s | A* s | speed-up |")
    print("|---|---|---|---|---|---|")
    for n in args.speedup_ns:
        ratios = []
        for inst in instances(n, args.speedup_count, args.seed + 7):
            t = time.process_time()
            opt = bfs_optimum(inst, max_states=args.bfs_states)
            tb = time.process_time() - t
            t = time.process_time()
            res = solve(inst, "astar", time_limit=args.time_limit,
                        clock=args.clock, **_moment(args))
            ta = time.process_time() - t
            same = opt is not None and res.cost == opt
            ratio = tb / max(ta, 1e-4)
            if same:
                ratios.append(ratio)
            flag = "" if same else f" (bfs {opt}, A* {res.status})"
            print(f"| {n} | {inst.name} | {_fmt(res.cost, 0)}{flag} | "
                  f"{tb:.2f} | {ta:.3f} | {ratio:.0f}x |", flush=True)
        if ratios:
            gm = math.exp(statistics.mean(math.log(r) for r in ratios))
            print(f"| {n} | geometric mean | | | | {gm:.0f}x |")


def anytime(args: argparse.Namespace) -> None:
    what = ("LNS (weighted A*, then exact A* windows)"
            if args.anytime_algorithm == "lns" else "weighted A*")
    print(f"\n## Anytime {what} (w = {args.weight:g}, decay "
          f"{args.decay:g}), {args.anytime_count} instances per n, "
          f"{args.anytime_limit:g} s {args.clock} time each")
    print("| n | family | GLC | best | LB | best/LB | final w |")
    print("|---|---|---|---|---|---|---|")
    for n in args.anytime_ns:
        ratios = []
        for i, inst in enumerate(instances(n, args.anytime_count,
                                           args.seed + 13)):
            if args.anytime_algorithm == "lns":
                res = solve(inst, "lns", time_limit=args.anytime_limit,
                            weight=args.weight, clock=args.clock)
            else:
                res = solve(inst, "astar", time_limit=args.anytime_limit,
                            weight=args.weight, decay=args.decay,
                            clock=args.clock, max_states=args.max_states,
                            engine=args.engine)
            ratio = (res.cost / res.lower_bound
                     if res.cost and res.lower_bound else None)
            if ratio is not None:
                ratios.append(ratio)
            print(f"| {n} | {KINDS[i % 3]} | "
                  f"{_fmt(res.meta.get('seed_cost'), 0)} | "
                  f"{_fmt(res.cost, 0)} | {_fmt(res.lower_bound, 0)} | "
                  f"{_fmt(ratio, 3)} | {res.meta.get('final_weight')} |",
                  flush=True)
        if ratios:
            print(f"| {n} | mean (max) | | | | "
                  f"{statistics.mean(ratios):.3f} ({max(ratios):.3f}) | |")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sections", nargs="+",
                    default=["frontier", "speedup", "anytime"],
                    choices=["frontier", "speedup", "anytime"])
    ap.add_argument("--ns", nargs="+", type=int, default=[4, 6, 8, 10, 12])
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--clock", choices=["wall", "process"],
                    default="process")
    ap.add_argument("--max-states", type=int, default=None,
                    help="A* state limit (default: the engine's MAX_STATES)")
    ap.add_argument("--speedup-ns", nargs="+", type=int, default=[6, 7])
    ap.add_argument("--speedup-count", type=int, default=5)
    ap.add_argument("--bfs-states", type=int, default=3_000_000)
    ap.add_argument("--anytime-ns", nargs="+", type=int, default=[20, 30])
    ap.add_argument("--anytime-count", type=int, default=10)
    ap.add_argument("--anytime-limit", type=float, default=60.0)
    ap.add_argument("--weight", type=float, default=2.0)
    ap.add_argument("--moment", action=argparse.BooleanOptionalAction,
                    default=None, help="the A* moment term (default: "
                    "the solver's default)")
    ap.add_argument("--engine", choices=["auto", "compiled", "python"],
                    default="auto", help="A* search engine (solvers."
                    "astar_core when it fits, or the Python reference)")
    ap.add_argument("--anytime-algorithm", choices=["astar", "lns"],
                    default="astar")
    ap.add_argument("--decay", type=float, default=0.5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--only", nargs="+", type=int, default=None,
                    help="frontier: only these instance indices (0-based "
                    "within each n; the families cycle separated, "
                    "two-bisector, overlap)")
    args = ap.parse_args(argv)
    print(f"# bench_astar {' '.join(argv or sys.argv[1:])}")
    for sec in args.sections:
        {"frontier": frontier, "speedup": speedup,
         "anytime": anytime}[sec](args)


if __name__ == "__main__":
    main()
