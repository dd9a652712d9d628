"""``portfolio`` on shapes unlike the bundled sets (n = 20..120): blobs,
snakes, rings with holes, combs and spirals, separated and overlapping.

The issue-13 check as others run it: per instance the portfolio's cost ÷
the cheapest of CH2C, MWPMexpand (GLC fallback) and GLC ("paper best",
each run alone, without a limit) and ÷ ``best_lower_bound``; the mean of
both. The shapes are built here (not by ``instances.generators``) from
``--seed``, so the set is fixed and independent of the bundled sets.

    python benchmarks/bench_unseen.py [--time-limit 30] [--seed 0]
        [--params '{"threshold": 0}'] [--only ring,comb]
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench_headroom import cheapest

from instances.geometry import Cell, neighbours
from instances.instance import Instance
from solvers.registry import solve

Shape = set[Cell]


def blob(n: int, rng: random.Random) -> Shape:
    cells = {(0, 0)}
    frontier = list(neighbours((0, 0)))
    while len(cells) < n:
        c = frontier.pop(rng.randrange(len(frontier)))
        if c not in cells:
            cells.add(c)
            frontier.extend(x for x in neighbours(c) if x not in cells)
    return cells


def snake(n: int, rng: random.Random) -> Shape:
    """A random walk that prefers fresh cells (a thin, winding shape)."""
    cells = [(0, 0)]
    seen = {(0, 0)}
    while len(cells) < n:
        c = cells[-1] if rng.random() < 0.9 else rng.choice(cells)
        free = [x for x in neighbours(c) if x not in seen]
        if free:
            x = rng.choice(free)
            cells.append(x)
            seen.add(x)
    return seen


def ring(n: int, rng: random.Random) -> Shape:
    """A two-thick rectangular ring (one hole) of about n cells."""
    w = max(5, round(n / 8) + rng.randint(-1, 1))
    h = max(5, (n + 16) // 4 - w)
    return {(x, y) for x in range(w) for y in range(h)
            if min(x, y, w - 1 - x, h - 1 - y) < 2}


def comb(n: int, rng: random.Random) -> Shape:
    length = rng.randint(3, 6)
    teeth = max(2, n // (length + 2))
    cells = {(x, 0) for x in range(2 * teeth - 1)}
    for k in range(teeth):
        cells |= {(2 * k, y) for y in range(1, length + 1)}
    return cells


def spiral(n: int, rng: random.Random) -> Shape:
    cells, x, y, step, i = {(0, 0)}, 0, 0, 2, 0
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    while len(cells) < n:
        dx, dy = dirs[i % 4]
        for _ in range(step):
            x, y = x + dx, y + dy
            cells.add((x, y))
        if i % 2:
            step += 2
        i += 1
    return cells


SHAPES = {"blob": blob, "snake": snake, "ring": ring, "comb": comb,
          "spiral": spiral}


def _trim(cells: Shape, n: int, rng: random.Random) -> Shape:
    """Remove cells until n are left, keeping the shape connected."""
    from heuristics.builder import bfs_from

    cells = set(cells)
    while len(cells) > n:
        c = rng.choice(sorted(cells))
        rest = cells - {c}
        if len(bfs_from([next(iter(rest))], rest)) == len(rest):
            cells = rest
    return cells


def _norm(cells: Shape, dx: int = 0, dy: int = 0) -> frozenset[Cell]:
    x0 = min(c[0] for c in cells)
    y0 = min(c[1] for c in cells)
    return frozenset((x - x0 + dx, y - y0 + dy) for x, y in cells)


def instances(seed: int = 0) -> list[Instance]:
    """Two instances per shape (one separated, one overlapping), n drawn
    from 20..120; the target shape is a blob, a snake or the start's
    mirror."""
    rng = random.Random(seed)
    out = []
    for name, make in SHAPES.items():
        for k, case in enumerate(("separated", "overlap")):
            n0 = rng.randint(20, 120)
            s = make(n0, rng)
            n = len(s)
            t = rng.choice([blob, snake])(n, rng) if k == 0 or name in (
                "blob", "snake") else {(x, -y) for x, y in s}
            t = _trim(t, n, rng)
            s0 = _norm(s)
            w = max(c[0] for c in s0) + 1
            if case == "separated":
                t0 = _norm(t, w + rng.randint(1, 8), rng.randint(-5, 5))
            else:
                t0 = _norm(t, rng.randint(-2, 2), rng.randint(-2, 2))
            robot = rng.choice(sorted(s0))
            out.append(Instance(s0, t0, robot, name=f"{name}-{case}-{n}"))
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--params", default="{}",
                    help="JSON object of portfolio parameters")
    ap.add_argument("--only", default="", help="comma-separated shapes")
    args = ap.parse_args(argv)
    prm = json.loads(args.params)
    only = [x for x in args.only.split(",") if x]
    print(f"portfolio {args.time_limit:g} s {prm or ''}\n")
    print("| instance | n | paper best | portfolio | ÷ paper best | "
          "bound | ÷ bound | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    vs, cert = [], []
    for inst in instances(args.seed):
        if only and inst.name.split("-")[0] not in only:
            continue
        paper = cheapest(inst)
        t = time.perf_counter()
        r = solve(inst, "portfolio", time_limit=args.time_limit,
                  seed=args.seed, **prm)
        wall = time.perf_counter() - t
        if paper is None or r.cost is None:
            print(f"| {inst.name} | {inst.n} | {paper and paper.cost} | "
                  f"{r.cost} | – | – | – | {wall:.1f} |")
            continue
        vs.append(r.cost / paper.cost)
        lb = r.lower_bound
        cert.append(r.cost / lb if lb else float("nan"))
        print(f"| {inst.name} | {inst.n} | {paper.cost:g} | {r.cost:g} | "
              f"{vs[-1]:.3f} | {lb:g} | {cert[-1]:.3f} | {wall:.1f} |",
              flush=True)
    if vs:
        print(f"\nmean ÷ paper best {statistics.fmean(vs):.3f} "
              f"(worst {max(vs):.3f}, never worse "
              f"{sum(v <= 1 + 1e-9 for v in vs)}/{len(vs)}); "
              f"mean ÷ bound {statistics.fmean(cert):.3f}")


if __name__ == "__main__":
    main()
