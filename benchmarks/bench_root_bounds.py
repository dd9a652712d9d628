"""Root lower bounds: strength and time, at the paper's sizes and on small
instances with proven optima.

Sections (``--sections``):

* ``paper``: the first ``--count`` instances of each bundled set; per set
  the mean of best bound ÷ the paper's TSP baseline and ÷ the cheapest of
  CH2C, GLC and MWPMexpand (both read from ``docs/reproduction/
  results.jsonl.gz``; the instances are the bundled ones, so they match),
  the previous best bound recorded there, how often each bound is the
  maximum, and the seconds per instance.
* ``small``: ``--small-count`` random instances per n in ``--small-ns``
  (``tests.shapes.random_instance``, families cycled), OPT by exact A*
  (``--opt-limit`` s, unproven ones skipped; cached in ``--cache``); per
  bound the mean and minimum of bound ÷ OPT and the time per call.

    python benchmarks/bench_root_bounds.py --count 100
    python benchmarks/bench_root_bounds.py --sections small \\
        --small-ns 6 8 10 --small-count 20
"""

from __future__ import annotations

import argparse
import gzip
import json
import random
import statistics
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from instances import Instance  # noqa: E402
from instances.generators import load_bundled  # noqa: E402
from lower_bounds import BOUNDS  # noqa: E402
from tests.shapes import random_instance  # noqa: E402

SETS = ("boxy", "snakey", "overlapping", "bisector")
KINDS = ("separated", "bisectors", "overlap")
HEURISTICS = ("ch2c", "glc", "mwpm")


def timed_bounds(inst: Instance, skip: tuple[str, ...] = ()
                 ) -> tuple[dict[str, float], dict[str, float]]:
    vals, secs = {}, {}
    for name, f in BOUNDS.items():
        if name in skip:
            continue
        t0 = time.perf_counter()
        v = f(inst, None, None)
        secs[name] = time.perf_counter() - t0
        if v is not None:
            vals[name] = float(v)
    return vals, secs


def recorded() -> dict[tuple[str, int], dict]:
    path = ROOT / "docs" / "reproduction" / "results.jsonl.gz"
    out: dict[tuple[str, int], dict] = defaultdict(dict)
    if not path.exists():
        return out
    with gzip.open(path, "rt") as fh:
        for line in fh:
            r = json.loads(line)
            d = out[(r["set"], r["index"])]
            d["tsp"] = r.get("tsp_paper")
            d["old_lb"] = r.get("best_lower_bound")
            if r["status"] in ("feasible", "optimal") and \
                    r["algorithm"] in HEURISTICS:
                d["best"] = min(d.get("best", float("inf")), r["cost"])
    return out


def paper(count: int, skip: tuple[str, ...]) -> None:
    rec = recorded()
    print(f"## Paper's sizes: first {count} instances per set "
          f"(skipped bounds: {', '.join(skip) or 'none'})\n")
    print("| set | n range | new ÷ TSP | old ÷ TSP | new ÷ cheapest "
          "heuristic | new ÷ old | s per instance | max bound (count) |")
    print("|---|---|---|---|---|---|---|---|")
    for name in SETS:
        insts = load_bundled(name)[:count]
        r_tsp, r_old, r_best, r_gain, secs = [], [], [], [], []
        winners: Counter = Counter()
        ns = []
        for k, inst in enumerate(insts):
            vals, sec = timed_bounds(inst, skip)
            best = max(vals.values())
            winners.update(b for b, v in vals.items() if v == best)
            secs.append(sum(sec.values()))
            ns.append(inst.n)
            d = rec.get((name, k), {})
            if d.get("tsp"):
                r_tsp.append(best / d["tsp"])
                if d.get("old_lb"):
                    r_old.append(d["old_lb"] / d["tsp"])
            if d.get("best"):
                r_best.append(best / d["best"])
            if d.get("old_lb"):
                r_gain.append(best / d["old_lb"])
        def m(xs: list[float]) -> str:
            return f"{statistics.mean(xs):.3f}" if xs else "–"
        top = ", ".join(f"{b} {c}" for b, c in winners.most_common(3))
        print(f"| {name} | {min(ns)}–{max(ns)} | {m(r_tsp)} | {m(r_old)} "
              f"| {m(r_best)} | {m(r_gain)} | "
              f"{statistics.mean(secs):.2f} (max {max(secs):.1f}) "
              f"| {top} |", flush=True)
    print()


def small_optima(ns: list[int], count: int, limit: float, seed: int,
                 cache: Path) -> list[tuple[Instance, float]]:
    from solvers.registry import solve

    store = json.loads(cache.read_text()) if cache.exists() else {}
    out = []
    for n in ns:
        rng = random.Random(7919 * seed + n)
        for i in range(count):
            inst = random_instance(n, rng, KINDS[i % 3])
            key = json.dumps(inst.to_dict(), sort_keys=True)
            if key not in store:
                res = solve(inst, "astar", time_limit=limit)
                store[key] = (res.cost if res.status.value == "optimal"
                              else None)
                cache.write_text(json.dumps(store))
            if store[key] is not None:
                out.append((inst, float(store[key])))
    return out


def small(ns: list[int], count: int, limit: float, seed: int,
          cache: Path, skip: tuple[str, ...]) -> None:
    data = small_optima(ns, count, limit, seed, cache)
    print(f"## Small instances with proven optima (n = {ns}, "
          f"{len(data)} proven)\n")
    print("| n | bound | mean ÷ OPT | min ÷ OPT | ms per call |")
    print("|---|---|---|---|---|")
    for n in ns:
        rows = [(i, o) for i, o in data if i.n == n and o > 0]
        if not rows:
            continue
        ratio: dict[str, list[float]] = defaultdict(list)
        ms: dict[str, list[float]] = defaultdict(list)
        for inst, opt in rows:
            vals, sec = timed_bounds(inst, skip)
            vals["best"] = max(vals.values())
            for b, v in vals.items():
                assert v <= opt + 1e-9, (b, v, opt, inst.to_dict())
                ratio[b].append(v / opt)
                ms[b].append(1000 * sec.get(b, sum(sec.values())))
        for b in [*[k for k in BOUNDS if k in ratio], "best"]:
            print(f"| {n} | {b} | {statistics.mean(ratio[b]):.3f} | "
                  f"{min(ratio[b]):.3f} | "
                  f"{statistics.median(ms[b]):.1f} |", flush=True)
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sections", nargs="+", default=["paper", "small"])
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--skip", nargs="*", default=[],
                    help="bounds to leave out (e.g. marginal)")
    ap.add_argument("--small-ns", type=int, nargs="+", default=[6, 8, 10])
    ap.add_argument("--small-count", type=int, default=20)
    ap.add_argument("--opt-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cache", type=Path,
                    default=Path("/tmp/tilemover_small_optima.json"))
    a = ap.parse_args()
    skip = tuple(a.skip)
    if "paper" in a.sections:
        paper(a.count, skip)
    if "small" in a.sections:
        small(a.small_ns, a.small_count, a.opt_limit, a.seed, a.cache,
              skip)


if __name__ == "__main__":
    main()
