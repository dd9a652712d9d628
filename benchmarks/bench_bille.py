"""Bill-E gait model figures: how often abstract schedules convert into
gait primitives, gait ÷ abstract makespan, hard locations, why conversion
fails, and what the gait-aware planner adds.

Usage::

    python benchmarks/bench_bille.py [--per-family 8] [--max-n 60]
        [--planner-time 5] [--no-planner] [--no-tiny]

Instances: the bundled sets ``instances/data/*.jsonl`` (first
``--per-family`` with ``n ≤ --max-n``), else random ones from
``tests/shapes.py``. Abstract schedules: ``glc``, ``mwpm``, ``ch2c``
through :func:`solvers.registry.solve` (any that fails to import or run is
reported and skipped). Rule sets: the default (``front_clear``), no rules,
and ``front_clear`` + ``max_neighbours``.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from heuristics.bille_plan import bille_plan  # noqa: E402
from instances.bille import (  # noqa: E402
    BilleRules,
    convert,
    infeasibility_certificate,
)
from instances.io import read_instances  # noqa: E402
from instances.result import Status  # noqa: E402

ALGS = ("glc", "mwpm", "ch2c")
RULES = {
    "front_clear": BilleRules(),
    "none": BilleRules(front_clear=False),
    "fc+maxnb": BilleRules(max_neighbours=True),
}


def load(per_family: int, max_n: int) -> dict[str, list]:
    out: dict[str, list] = {}
    data = sorted((ROOT / "instances" / "data").glob("*.jsonl"))
    for path in data:
        insts = [i for i in read_instances(str(path)) if i.n <= max_n]
        out[path.stem] = insts[:per_family]
    if not out:
        from tests.shapes import random_instance
        rng = random.Random(0)
        out["random"] = [random_instance(rng.choice((8, 12, 16, 20)), rng)
                         for _ in range(per_family)]
    return out


def _mean(xs):
    return statistics.mean(xs) if xs else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-family", type=int, default=8)
    ap.add_argument("--max-n", type=int, default=60)
    ap.add_argument("--planner-time", type=float, default=5.0)
    ap.add_argument("--no-planner", action="store_true")
    ap.add_argument("--no-tiny", action="store_true",
                    help="skip the exact A* table on tiny instances")
    args = ap.parse_args()
    from solvers.registry import solve

    fams = load(args.per_family, args.max_n)
    print("instances: " + ", ".join(f"{k} {len(v)}" for k, v in
                                     fams.items()))
    rows = []  # (family, alg, rules, ok, ratio, hard, rule, conv_s)
    best_conv: dict[tuple[str, str], float] = {}
    broken: Counter = Counter()
    for fam, insts in fams.items():
        for inst in insts:
            for alg in ALGS:
                try:
                    res = solve(inst, alg, time_limit=10)
                except Exception as e:
                    broken[f"{alg}: {type(e).__name__}"] += 1
                    continue
                if res.schedule is None:
                    broken[f"{alg}: {res.status}"] += 1
                    continue
                for rname, rules in RULES.items():
                    t = time.perf_counter()
                    c = convert(inst, res.schedule, rules)
                    dt = time.perf_counter() - t
                    ratio = (c.gait_makespan / res.cost if c.ok and res.cost
                             else None)
                    rows.append((fam, alg, rname, c.ok, ratio,
                                 c.hard_locations if c.ok else None,
                                 c.rule, dt, len(res.schedule.trips()),
                                 c.trip))
                    if c.ok:
                        key = (inst.name, rname)
                        best_conv[key] = min(best_conv.get(key, 1e18),
                                             c.gait_makespan)
    if broken:
        print("abstract runs without a schedule:", dict(broken))
    print("\n== certified gait-infeasible instances (no possible first "
          "pickup or last dropoff)")
    for fam, insts in fams.items():
        cells = []
        for rname, rules in RULES.items():
            k = sum(infeasibility_certificate(i, rules) is not None
                    for i in insts)
            cells.append(f"{rname} {k}/{len(insts)}")
        print(f"{fam:12} " + "   ".join(cells))

    print("\n== conversion of abstract schedules (share convertible, "
          "gait/abstract makespan, hard locations per converted schedule)")
    print(f"{'family':12} {'alg':5} {'rules':11} {'conv':>9} "
          f"{'gait/abs':>8} {'hard':>6} {'1st bad trip':>12} {'ms':>6}")
    keys = sorted({(r[0], r[1], r[2]) for r in rows})
    for fam, alg, rname in keys:
        sel = [r for r in rows if r[:3] == (fam, alg, rname)]
        ok = [r for r in sel if r[3]]
        bad = [r[9] / max(1, r[8]) for r in sel if not r[3]
               and r[9] is not None]
        print(f"{fam:12} {alg:5} {rname:11} {len(ok):3}/{len(sel):<5} "
              f"{_mean([r[4] for r in ok]):8.3f} "
              f"{_mean([r[5] for r in ok]):6.1f} "
              f"{_mean(bad):12.2f} {1000 * _mean([r[7] for r in sel]):6.1f}")
    print("\n== why conversion fails (first infeasible trip's rule)")
    for rname in RULES:
        cnt = Counter(r[6] for r in rows if r[2] == rname and not r[3])
        print(f"{rname:11} {dict(cnt.most_common())}")
    print("('1st bad trip' = index of the first infeasible trip / number "
          "of trips)")

    peel_table(fams)
    if not args.no_tiny:
        tiny_exact()
    if args.no_planner:
        return
    print(f"\n== gait-aware planner (bille_plan greedy + restarts, "
          f"{args.planner_time:g} s limit; cost/LB against "
          f"solvers.bille_astar.gait_lower_bound)")
    print(f"{'family':12} {'rules':11} {'solved':>7} {'cert.inf':>8} "
          f"{'cost/LB':>7} {'conv any':>8} {'both':>4} "
          f"{'plan/conv':>9} {'plan only':>9} {'hard':>5} {'s':>5} "
          f"{'att':>4}")
    stuck: dict[str, Counter] = {}
    for fam, insts in fams.items():
        for rname in ("front_clear", "none"):
            rules = RULES[rname]
            solved = conv_any = only = infeas = 0
            ratios, gaps, times, hard, att = [], [], [], [], []
            for inst in insts:
                t = time.perf_counter()
                p = bille_plan(inst, rules=rules,
                               time_limit=args.planner_time)
                times.append(time.perf_counter() - t)
                att.append(p.meta.get("attempts", 0))
                conv = best_conv.get((inst.name, rname))
                conv_any += conv is not None
                infeas += p.status == Status.INFEASIBLE
                if "stuck" in p.meta:
                    sc = stuck.setdefault(rname, Counter())
                    for k, v in p.meta["stuck"]["misplaced"].items():
                        sc["misplaced " + k] += v
                    for k, v in p.meta["stuck"]["empty_target"].items():
                        sc["empty T " + k] += v
                if p.status != Status.FEASIBLE:
                    continue
                solved += 1
                hard.append(p.meta.get("hard_locations", 0))
                if p.lower_bound:
                    gaps.append(p.cost / p.lower_bound)
                if conv is None:
                    only += 1
                else:
                    ratios.append(p.cost / conv)
            m = len(insts)
            print(f"{fam:12} {rname:11} {solved:3}/{m:<3} "
                  f"{infeas:4}/{m:<3} {_mean(gaps):7.2f} {conv_any:8} "
                  f"{len(ratios):4} {_mean(ratios):9.3f} {only:9} "
                  f"{_mean(hard):5.1f} {_mean(times):5.2f} "
                  f"{_mean(att):4.1f}")
    print("(cost/LB and hard on solved ones; plan/conv = planner cost / "
          "cheapest converted abstract schedule, where both exist)")
    print("\n== planner failures: blockers at the first stuck state "
          "(summed over failed instances)")
    for rname, cnt in stuck.items():
        print(f"{rname:11} {dict(cnt.most_common())}")
    print("(misplaced tiles: cut = not removable, no_pose = no tiles at "
          "q-h, q-2h for any h, front_clear = every facing pose has a tile "
          "at q+h, ok = liftable by some pose; empty target cells alike "
          "for dropoffs)")


def _pickable(cells: set, c, rules: BilleRules) -> bool:
    from instances.bille import handling_check, poses_facing
    return any(handling_check(cells, p, rules, pickup=True,
                              check_connected=False)[0] is None
               for p in poses_facing(cells - {c}, c))


def peel(cells, anchor, rules: BilleRules) -> int:
    """Tiles left after greedily peeling ``cells`` with front-on pickups
    only (removable, gait-pickable tile farthest from ``anchor`` first;
    the anchor stays; reachability ignored). Run on T it is the reverse
    of building T without any scaffold tile."""
    from instances.config import removable_tiles
    from instances.geometry import manhattan
    cur = set(cells)
    while len(cur) > 3:
        cand = [c for c in removable_tiles(cur) - {anchor}
                if _pickable(cur, c, rules)]
        if not cand:
            break
        cur.discard(max(cand, key=lambda c: (manhattan(c, anchor), c)))
    return len(cur)


def peel_table(fams) -> None:
    """How much of S (and, reversed, of T) front-on handling can take
    apart (build) with no helper tiles, per rule set."""
    from instances.geometry import manhattan
    print("\n== scaffold-free peeling (mean share of S / T left over when "
          "peeling front-on, anchor = the cell nearest the other shape)")
    for fam, insts in fams.items():
        cells = []
        for rname in ("front_clear", "none"):
            rules = RULES[rname]
            ls, lt, full = [], [], 0
            for i in insts:
                sa = min(i.start, key=lambda s: min(
                    manhattan(s, t) for t in i.target))
                ta = min(i.target, key=lambda t: min(
                    manhattan(s, t) for s in i.start))
                a, b = peel(i.start, sa, rules), peel(i.target, ta, rules)
                ls.append(a / i.n)
                lt.append(b / i.n)
                full += a <= 3 and b <= 3
            cells.append(f"{rname}: S {_mean(ls):.2f} T {_mean(lt):.2f} "
                         f"both done {full}/{len(insts)}")
        print(f"{fam:12} " + "   ".join(cells))


def tiny_instances(count: int, seed: int = 0) -> list:
    """2-thick blocks with 1–2 tiles relocated (gait-friendly shapes)."""
    from instances import Instance
    from instances.config import is_connected, removable_tiles
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        w = rng.choice((3, 4))
        s = {(x, y) for x in range(w) for y in range(2)}
        t = set(s)
        for _ in range(rng.choice((1, 2))):
            u = rng.choice(sorted(removable_tiles(t)))
            free = sorted({(c[0] + dx, c[1] + dy) for c in t - {u}
                           for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1))}
                          - t)
            t = (t - {u}) | {rng.choice(free)}
        if t != s and is_connected(t):
            out.append(Instance(frozenset(s), frozenset(t),
                                name=f"tiny-{len(out)}"))
    return out


def tiny_exact(count: int = 12) -> None:
    """Exact gait optimum vs converted abstract optimum vs planner."""
    from solvers.bfs import bfs_search
    from solvers.bille_astar import bille_astar, gait_lower_bound
    print("\n== tiny 2-thick instances (n = 6, 8): exact gait A*")
    print(f"{'inst':8} {'n':>2} {'abs OPT':>7} {'gait OPT':>8} "
          f"{'conv(abs OPT)':>13} {'planner':>7} {'LB':>4} "
          f"{'A* exp':>7} {'A* s':>6}")
    for inst in tiny_instances(count):
        ab = bfs_search(inst, max_states=200_000)
        t = time.perf_counter()
        ex = bille_astar(inst, max_states=100_000, time_limit=20)
        dt = time.perf_counter() - t
        conv = convert(inst, ab[1]) if ab else None
        pl = bille_plan(inst, time_limit=10)
        print(f"{inst.name:8} {inst.n:2} "
              f"{ab[0] if ab else '-':>7} "
              f"{ex.cost if ex.cost is not None else str(ex.status):>8} "
              f"{conv.gait_makespan if conv and conv.ok else '-':>13} "
              f"{pl.cost if pl.cost is not None else '-':>7} "
              f"{gait_lower_bound(inst):4g} "
              f"{ex.meta.get('expanded', 0):7} {dt:6.2f}")


if __name__ == "__main__":
    main()
