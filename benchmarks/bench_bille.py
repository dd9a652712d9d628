"""Bill-E gait figures: how many primitives and manual assists each
algorithm's schedule needs on the robot (MODEL.md §2).

Usage::

    python benchmarks/bench_bille.py [--first 20] [--sets boxy snakey]
        [--settings default front no-assist] [--planner-time S]
        [--no-planner] [--algorithms ch2c glc mwpm planner ch2c-gait]
        [--tiny] [--out rows.jsonl]
    python benchmarks/bench_bille.py --rebound rows.jsonl
    python benchmarks/bench_bille.py --cli-timing

For the first ``--first`` instances of each bundled set
(``instances/data/*.jsonl``) and each rule setting, the study of
:mod:`experiments.study_bille` (the one ``tilemover reproduce`` runs):
``ch2c``, ``glc``, ``mwpm`` converted exactly, the gait planner
(``solve -a glc --robot bille``, its default 10 s budget unless
``--planner-time``) and the gait-aware CH2C prototype (same budget),
every gait schedule replayed. Per set, then over all
sets: solved share, mean primitives, assists and hard locations, gait ÷
abstract makespan, gait cost ÷ gait bound, seconds per instance (mean and
max). ``--out`` keeps the rows (resumable: complete instances are
skipped); ``--rebound FILE`` recomputes the gait bound of FILE's rows
(after a bound change) and prints the tables again.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from experiments.study_bille import (  # noqa: E402
    ALGORITHMS,
    SETTINGS,
    read_rows,
    rebound,
    study,
    text_table,
)
from instances.bille import convert  # noqa: E402
from instances.io import read_instances  # noqa: E402
from lower_bounds.gait import gait_lower_bound  # noqa: E402


def tiny_exact(count: int = 10) -> None:
    """Exact gait optimum vs the converted abstract optimum and the gait
    bound on tiny random instances, with and without assists."""
    import random

    from solvers.bfs import bfs_search
    from solvers.bille_astar import bille_astar
    from tests.shapes import random_instance

    rng = random.Random(0)
    print("\n== tiny random instances: exact gait A* vs converted abstract "
          "optimum")
    print(f"{'n':>2} {'setting':10} {'abs OPT':>7} {'gait OPT':>8} "
          f"{'conv':>6} {'LB':>5}")
    for _ in range(count):
        inst = random_instance(rng.choice((5, 6)), rng, "overlap")
        ab = bfs_search(inst, max_states=200_000)
        for name, rules in SETTINGS.items():
            ex = bille_astar(inst, rules=rules, max_states=50_000,
                             time_limit=10)
            conv = convert(inst, ab[1], rules) if ab else None
            print(f"{inst.n:2} {name:10} {ab[0] if ab else '-':>7} "
                  f"{ex.cost if ex.cost is not None else str(ex.status):>8}"
                  f" {conv.gait_makespan if conv and conv.ok else '-':>6} "
                  f"{gait_lower_bound(inst, rules):5g}")


def cli_timing(paths, limit: float = 10.0) -> None:
    """Wall time of ``solve -a glc --robot bille --time-limit LIMIT`` (a
    fresh process each, start-up and loading included) on two instances
    with 32 ≤ n ≤ 100 per set, with and without assists."""
    import subprocess

    print(f"\n== solve -a glc --robot bille --time-limit {limit:g}: wall "
          "time per command")
    out = Path(tempfile.mkdtemp()) / "s.json"
    for path in paths:
        insts = read_instances(str(path))
        ks = [j for j, i in enumerate(insts[:50]) if 32 <= i.n <= 100]
        picks = [next(j for j in ks if insts[j].n < 60),
                 max(ks, key=lambda j: insts[j].n)]
        for j in picks:
            for extra in ([], ["--no-assist"]):
                t = time.perf_counter()
                rc = subprocess.call(
                    [sys.executable, "-m", "experiments.cli", "solve",
                     str(path), "--index", str(j), "-a", "glc", "--robot",
                     "bille", "--time-limit", str(limit), "-o", str(out),
                     *extra], cwd=ROOT, stderr=subprocess.DEVNULL)
                wall = time.perf_counter() - t
                d = json.loads(out.read_text())
                print(f"{path.stem:12} #{j:<3} n={insts[j].n:<3} "
                      f"{' '.join(extra) or 'default':11} rc={rc} "
                      f"wall {wall:5.2f} s  {d['status']:8} "
                      f"{d['meta'].get('planner', '')}")


def _print_tables(rows, n_first: int) -> None:
    sets = list(dict.fromkeys(r["set"] for r in rows))
    for s in sets:
        sel = [r for r in rows if r["set"] == s]
        ns = sorted({(r["index"], r["n"]) for r in sel})
        ns = [n for _, n in ns]
        print(f"\n== {s}: first {len(ns)} instances, n {min(ns)}-{max(ns)} "
              f"(mean {statistics.fmean(ns):.0f})")
        print(text_table(sel))
    if len(sets) > 1:
        print(f"\n== all sets ({len(sets)} x first {n_first})")
        print(text_table(rows))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--first", type=int, default=20)
    ap.add_argument("--sets", nargs="*")
    ap.add_argument("--settings", nargs="*", choices=list(SETTINGS),
                    default=list(SETTINGS))
    ap.add_argument("--planner-time", type=float,
                    help="planner budget (default: solve's 10 s)")
    ap.add_argument("--no-planner", action="store_true",
                    help="only the converted algorithms")
    ap.add_argument("--algorithms", nargs="*", choices=list(ALGORITHMS),
                    default=list(ALGORITHMS))
    ap.add_argument("--tiny", action="store_true",
                    help="also the exact A* table on tiny instances")
    ap.add_argument("--out", help="rows file (JSON Lines, resumable)")
    ap.add_argument("--rebound", metavar="FILE",
                    help="recompute the gait bound of FILE's rows, print")
    ap.add_argument("--cli-timing", action="store_true",
                    help="only time the glc --robot bille command")
    args = ap.parse_args()
    settings = {k: SETTINGS[k] for k in args.settings}
    paths = sorted((ROOT / "instances" / "data").glob("*.jsonl"))
    if args.sets:
        paths = [p for p in paths if p.stem in args.sets]
    if args.cli_timing:
        cli_timing(paths)
        return
    if args.rebound:
        rows = read_rows(args.rebound)
        sets = {p.stem: read_instances(str(p)) for p in paths
                if any(r["set"] == p.stem for r in rows)}
        rebound(rows, sets)
        _print_tables(rows, max(r["index"] for r in rows) + 1)
        return
    t0 = time.perf_counter()
    algs = [a for a in args.algorithms
            if not (args.no_planner and a in ("planner", "ch2c-gait"))]
    out = args.out or str(Path(tempfile.mkdtemp()) / "bille.jsonl")
    sets = {p.stem: read_instances(str(p))[:args.first] for p in paths}
    rows = study(sets, out, settings=settings, algorithms=algs,
                 planner_budget=args.planner_time, progress=True)
    _print_tables(rows, args.first)
    planner = ("planner off" if args.no_planner else
               f"planner budget {args.planner_time or 10:g} s")
    print(f"\n(means over solved instances; solved = a verified gait "
          f"schedule; s/inst = abstract run + conversion, {planner}; "
          f"total {time.perf_counter() - t0:.0f} s; rows in {out})")
    if args.tiny:
        tiny_exact()


if __name__ == "__main__":
    main()
