"""Bill-E gait figures: how many primitives and manual assists each
algorithm's schedule needs on the robot (MODEL.md §2).

Usage::

    python benchmarks/bench_bille.py [--first 20] [--sets boxy snakey]
        [--settings default front no-assist] [--planner-time 3]
        [--no-planner] [--tiny] [--out rows.jsonl]
    python benchmarks/bench_bille.py --cli-timing

For the first ``--first`` instances of each bundled set
(``instances/data/*.jsonl``) and each rule setting (``default``: reach
sides + assists; ``front``: ``--reach front``; ``no-assist``:
``--no-assist``), the abstract schedules of ``ch2c``, ``glc`` and ``mwpm``
(:func:`solvers.registry.solve`, 10 s limit) are converted exactly
(:func:`instances.bille.convert`) and the gait planner
(:func:`heuristics.bille_plan.bille_plan`, ``--planner-time`` s) is run.
Every gait schedule is replayed by :func:`instances.bille.verify_gait`
(a failed replay aborts the run). Per (setting, algorithm): solved share,
mean primitives, assists and hard locations, gait ÷ abstract makespan
(the abstract makespan of the same algorithm's schedule; for the planner,
of the abstract schedule of its trips), gait cost ÷ gait bound
(:func:`lower_bounds.gait.gait_lower_bound`) and seconds per instance
(abstract run + conversion, or planner). ``glc+plan`` is what
``solve -a glc --robot bille`` returns: the cheaper of the two.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from heuristics.bille_plan import bille_plan  # noqa: E402
from instances.bille import BilleRules, convert, verify_gait  # noqa: E402
from instances.io import read_instances  # noqa: E402
from instances.result import Status  # noqa: E402
from lower_bounds.gait import gait_lower_bound  # noqa: E402

ALGS = ("ch2c", "glc", "mwpm")
SETTINGS = {
    "default": BilleRules(),
    "front": BilleRules(reach="front"),
    "no-assist": BilleRules(assist=False),
}


def _mean(xs):
    return statistics.mean(xs) if xs else float("nan")


def _abstract_cost_of_trips(inst, trips) -> int | None:
    from solvers.bille_solve import _abstract_for_trips

    s = _abstract_for_trips(inst, trips)
    return None if s is None else len(s)


def run_instance(inst, settings, planner_time: float | None) -> list[dict]:
    """One row per (setting, algorithm) for ``inst``."""
    from solvers.registry import solve

    rows = []
    bounds = {k: gait_lower_bound(inst, r) for k, r in settings.items()}
    for alg in ALGS:
        t = time.perf_counter()
        try:
            res = solve(inst, alg, time_limit=10)
        except Exception as e:  # report, do not stop the table
            res = None
            why = f"{type(e).__name__}"
        dt_abs = time.perf_counter() - t
        for name, rules in settings.items():
            row = {"instance": inst.name, "n": inst.n, "setting": name,
                   "alg": alg, "ok": False, "abstract_s": dt_abs}
            if res is None or res.schedule is None:
                row["why"] = why if res is None else f"abstract {res.status}"
                rows.append(row)
                continue
            t = time.perf_counter()
            c = convert(inst, res.schedule, rules)
            row["convert_s"] = time.perf_counter() - t
            row["s"] = dt_abs + row["convert_s"]
            if not c.ok:
                row["why"] = f"convert {c.rule}"
                rows.append(row)
                continue
            _fill(row, inst, c.start, c.primitives, rules,
                  len(res.schedule), bounds[name])
            rows.append(row)
    if planner_time is None:
        return rows
    for name, rules in settings.items():
        row = {"instance": inst.name, "n": inst.n, "setting": name,
               "alg": "planner", "ok": False}
        p = bille_plan(inst, rules=rules, time_limit=planner_time)
        row["s"] = p.runtime_s
        if p.status != Status.FEASIBLE:
            row["why"] = str(p.meta.get("reason", p.status))[:40]
            rows.append(row)
            continue
        _fill(row, inst, p.start, p.primitives, rules,
              _abstract_cost_of_trips(inst, p.trips), bounds[name])
        rows.append(row)
    return rows


def _fill(row, inst, start, prims, rules, abstract, bound) -> None:
    v = verify_gait(inst, start.back, start.front, prims, rules)
    if not v.ok:
        raise SystemExit(f"{inst.name} {row['alg']} {row['setting']}: "
                         f"gait replay failed at {v.index}: {v.reason}")
    row.update(ok=True, primitives=v.counters["primitives"],
               assists=v.assists, hard=v.hard_locations,
               gait=v.gait_makespan, abstract=abstract, bound=bound)


def best_glc(rows: list[dict]) -> list[dict]:
    """``glc+plan`` rows: the cheaper of converted GLC and the planner."""
    out = []
    by = {(r["instance"], r["setting"], r["alg"]): r for r in rows}
    for (inst, setting, alg), r in list(by.items()):
        if alg != "glc":
            continue
        p = by.get((inst, setting, "planner"))
        cands = [x for x in (r, p) if x is not None and x["ok"]]
        best = min(cands, key=lambda x: x["gait"]) if cands else r
        b = dict(best, alg="glc+plan")
        b["s"] = r.get("s", 0) + (p.get("s", 0) if p else 0)
        out.append(b)
    return out


def table(rows: list[dict]) -> None:
    print(f"{'setting':10} {'algorithm':9} {'solved':>8} {'prims':>8} "
          f"{'assists':>7} {'hard':>6} {'gait/abs':>8} {'gait/LB':>7} "
          f"{'s/inst':>6}")
    settings = list(dict.fromkeys(r["setting"] for r in rows))
    algs = list(dict.fromkeys(r["alg"] for r in rows))
    for s in settings:
        for a in algs:
            sel = [r for r in rows if r["setting"] == s and r["alg"] == a]
            if not sel:
                continue
            ok = [r for r in sel if r["ok"]]
            ratio = [r["gait"] / r["abstract"] for r in ok if r["abstract"]]
            gap = [r["gait"] / r["bound"] for r in ok if r["bound"]]
            print(f"{s:10} {a:9} {len(ok):3}/{len(sel):<4} "
                  f"{_mean([r['primitives'] for r in ok]):8.1f} "
                  f"{_mean([r['assists'] for r in ok]):7.2f} "
                  f"{_mean([r['hard'] for r in ok]):6.1f} "
                  f"{_mean(ratio):8.3f} {_mean(gap):7.2f} "
                  f"{_mean([r.get('s', 0) for r in sel]):6.2f}")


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
    import tempfile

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--first", type=int, default=20)
    ap.add_argument("--sets", nargs="*")
    ap.add_argument("--settings", nargs="*", choices=list(SETTINGS),
                    default=list(SETTINGS))
    ap.add_argument("--planner-time", type=float, default=3.0)
    ap.add_argument("--no-planner", action="store_true")
    ap.add_argument("--tiny", action="store_true",
                    help="also the exact A* table on tiny instances")
    ap.add_argument("--out", help="append one JSON row per result here")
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
    t0 = time.perf_counter()
    all_rows = []
    for path in paths:
        insts = read_instances(str(path))[:args.first]
        rows = []
        for inst in insts:
            rows += run_instance(inst, settings,
                                 None if args.no_planner
                                 else args.planner_time)
        if not args.no_planner:
            rows += best_glc(rows)
        ns = [i.n for i in insts]
        print(f"\n== {path.stem}: first {len(insts)} instances, n "
              f"{min(ns)}-{max(ns)} (mean {_mean(ns):.0f})")
        table(rows)
        all_rows += [dict(r, set=path.stem) for r in rows]
        if args.out:
            with open(args.out, "a") as f:
                for r in rows:
                    f.write(json.dumps(dict(r, set=path.stem)) + "\n")
        sys.stdout.flush()
    if len(paths) > 1:
        print(f"\n== all sets ({len(paths)} x first {args.first})")
        table(all_rows)
    planner = ("planner off" if args.no_planner
               else f"planner {args.planner_time:g} s limit")
    print(f"\n(means over solved instances; solved = a verified gait "
          f"schedule; s/inst = abstract run + conversion, {planner}; "
          f"total {time.perf_counter() - t0:.0f} s)")
    if args.tiny:
        tiny_exact()


if __name__ == "__main__":
    main()
