"""Throughput of the independent verifier on a long legal schedule.

The configuration is a ``side × side`` square (10,000 tiles by default)
with a thin square ring of side ``ring`` hung off its east side by a
one-tile bridge. The schedule repeats a tour: a serpentine walk over the
square's interior in which, at random steps, the robot lifts the tile
north of it, carries it two steps and drops it back into the hole (the
local 3×3 test passes), plus ``loops`` excursions around the ring in which
it lifts the next ring tile (the ring breaks there, so the local test
fails and the fallback search runs), parks it inside the ring, lifts it
again and puts it back. The target is the final configuration (here equal
to the start, since every trip is undone, but the verifier does not know).

Both the fast verifier (``local_check=True``) and the naive one (a full
search after every pickup) are timed in the same run; the naive one runs
on a prefix of ``--naive-ops`` operations because it is slow (about 10 ms
per pickup on 10,000 tiles). Wall and CPU seconds are both printed: the
machine is shared, so CPU time is the steadier figure.

Usage::

    python benchmarks/bench_verify.py [--ops 1000000] [--side 100]
        [--ring 11] [--loops 6] [--naive-ops 10000] [--repeat 3]
        [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import random
import time

from instances import CostModel, Instance, Schedule
from instances.verify import _ARCS, _RING, _W, verify

Cell = tuple[int, int]


def build(side: int, ring: int) -> tuple[set[Cell], list[Cell],
                                        list[Cell | None], Cell]:
    """The tiles, the ring cells in walking order from its entry, their
    inward normals (``None`` at corners) and the bridge cell."""
    tiles = {(x, y) for x in range(side) for y in range(side)}
    by = (side // 2) | 1  # an odd row: the serpentine runs east there
    y0 = by - ring // 2
    x0 = side + 1
    bridge = (side, by)
    entry = (x0, bridge[1])
    # Ring boundary of the box [x0, x0+ring) × [y0, y0+ring), walked
    # from the entry northwards (left side up, top east, right down,
    # bottom west, left up again).
    x1, y1 = x0 + ring - 1, y0 + ring - 1
    cyc: list[Cell] = ([(x0, y) for y in range(y0, y1)]
                       + [(x, y1) for x in range(x0, x1)]
                       + [(x1, y) for y in range(y1, y0, -1)]
                       + [(x, y0) for x in range(x1, x0, -1)])
    k = cyc.index(entry)
    cyc = cyc[k:] + cyc[:k]
    normals: list[Cell | None] = []
    for x, y in cyc:
        corner = x in (x0, x1) and y in (y0, y1)
        if corner:
            normals.append(None)
        elif x == x0:
            normals.append((1, 0))
        elif x == x1:
            normals.append((-1, 0))
        elif y == y0:
            normals.append((0, 1))
        else:
            normals.append((0, -1))
    tiles |= set(cyc)
    tiles.add(bridge)
    return tiles, cyc, normals, bridge


def make_schedule(side: int, ring: int, loops: int, n_ops: int,
                  seed: int = 0, p_square: float = 0.25,
                  p_ring: float = 0.5) -> tuple[set[Cell], list, Cell]:
    """A legal schedule of at least ``n_ops`` operations (see module
    docstring); returns the tiles, the operations and the robot start."""
    rng = random.Random(seed)
    tiles, cyc, normals, bridge = build(side, ring)
    ops: list[tuple[str, int, int]] = []
    add = ops.append
    start = (1, 1)
    row_ring = bridge[1]
    while len(ops) < n_ops:
        # Serpentine over rows 1..side-2, columns 1..side-2.
        x, y = 1, 1
        for yy in range(1, side - 1):
            d = 1 if yy % 2 == 1 else -1
            xs = range(1, side - 1) if d == 1 else range(side - 2, 0, -1)
            if yy > 1:
                add(("move", x, yy))
                y = yy
            for xn in list(xs)[1:]:
                if y + 1 <= side - 1 and rng.random() < p_square:
                    add(("pickup", x, y + 1))
                    add(("move", xn, y))
                    add(("move", xn, y + 1))
                    add(("dropoff", x, y + 1))
                    add(("move", xn, y))
                else:
                    add(("move", xn, y))
                x = xn
            if yy == row_ring:  # east end of an eastward row
                assert d == 1 and x == side - 2
                add(("move", side - 1, y))
                add(("move", *bridge))
                add(("move", *cyc[0]))
                for _ in range(loops):
                    _ring_loop(cyc, normals, rng, p_ring, add)
                add(("move", *bridge))
                add(("move", side - 1, y))
                add(("move", x, y))
        # Back to (1, 1) along column 1 (x is 1 after an even row count).
        for yy in range(y - 1, 0, -1):
            add(("move", x, yy))
        if x != 1:
            raise AssertionError("serpentine must end in column 1")
    return tiles, ops, start


def _ring_loop(cyc, normals, rng, p_ring, add) -> None:
    """Walk once around the ring from its entry back to it."""
    m = len(cyc)
    for i in range(m):
        r, c = cyc[i], cyc[(i + 1) % m]
        nrm = normals[i]
        if (nrm is not None and (i + 1) % m != 0
                and rng.random() < p_ring):
            o = (r[0] + nrm[0], r[1] + nrm[1])
            add(("pickup", *c))
            add(("dropoff", *o))
            add(("pickup", *o))
            add(("dropoff", *c))
        add(("move", *c))


def count_fallbacks(tiles: set[Cell], ops: list) -> tuple[int, int]:
    """Replay ``ops`` (assumed legal) and count pickups and pickups whose
    local 3×3 test fails (those run the fallback search)."""
    cur = {x * _W + y for x, y in tiles}
    pk = fb = 0
    for kind, x, y in ops:
        c = x * _W + y
        if kind == "pickup":
            cur.discard(c)
            mask = 0
            for i, off in enumerate(_RING):
                if c + off in cur:
                    mask |= 1 << i
            pk += 1
            if len(_ARCS[mask]) > 1:
                fb += 1
        elif kind == "dropoff":
            cur.add(c)
    return pk, fb


def final_tiles(tiles: set[Cell], ops: list) -> set[Cell]:
    cur = set(tiles)
    for kind, x, y in ops:
        if kind == "pickup":
            cur.discard((x, y))
        elif kind == "dropoff":
            cur.add((x, y))
    return cur


def timed(inst: Instance, sched: Schedule, local: bool, repeat: int = 1,
          profile: bool = False) -> tuple[float, float, object]:
    """Best-of-``repeat`` wall and CPU seconds of one verification (the
    machine is shared, so CPU time is the steadier figure)."""
    best_wall = best_cpu = math.inf
    v = None
    for _ in range(repeat):
        prof = cProfile.Profile() if profile else None
        w0, c0 = time.perf_counter(), time.process_time()
        if prof:
            prof.enable()
        v = verify(inst, sched, CostModel.unit(), local_check=local)
        if prof:
            prof.disable()
        best_wall = min(best_wall, time.perf_counter() - w0)
        best_cpu = min(best_cpu, time.process_time() - c0)
        if prof:
            pstats.Stats(prof).sort_stats("tottime").print_stats(8)
    return best_wall, best_cpu, v


def report(label: str, n: int, sched: Schedule, tiles: set[Cell],
           wall: float, cpu: float, v) -> None:
    pk, fb = count_fallbacks(tiles, list(sched.operations))
    ops = len(sched.operations)
    print(f"{label:>5}: n={n} tiles, ops={ops}, pickups={pk}, "
          f"fallback searches={fb}, valid={v.ok}, wall s={wall:.3f}, "
          f"cpu s={cpu:.3f}, ops/s wall={ops / wall:,.0f}, "
          f"ops/s cpu={ops / cpu:,.0f}")
    if not v.ok:
        print(f"       rejected at {v.index}: {v.reason}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ops", type=int, default=1_000_000)
    ap.add_argument("--side", type=int, default=100)
    ap.add_argument("--ring", type=int, default=11)
    ap.add_argument("--loops", type=int, default=6)
    ap.add_argument("--naive-ops", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3,
                    help="best of this many fast runs")
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()

    t0 = time.perf_counter()
    tiles, ops, robot = make_schedule(a.side, a.ring, a.loops, a.ops,
                                      a.seed)
    end = final_tiles(tiles, ops)
    inst = Instance(frozenset(tiles), frozenset(end), robot, "bench")
    sched = Schedule(robot, tuple(ops))
    print(f"built {len(ops)} operations on {len(tiles)} tiles in "
          f"{time.perf_counter() - t0:.1f} s")

    wall, cpu, v = timed(inst, sched, True, a.repeat, a.profile)
    report("fast", len(tiles), sched, tiles, wall, cpu, v)

    pre = list(sched.operations[:a.naive_ops])
    carrying, cut = False, 0
    for i, op in enumerate(pre):  # cut where the robot is not carrying
        carrying = {"pickup": True, "dropoff": False}.get(op.kind, carrying)
        if not carrying:
            cut = i + 1
    pre = pre[:cut]
    pinst = Instance(frozenset(tiles), frozenset(final_tiles(tiles, pre)),
                     robot, "bench-prefix")
    psched = Schedule(robot, tuple(pre))
    wf, cf, vf = timed(pinst, psched, True, a.repeat)
    report("fast", len(tiles), psched, tiles, wf, cf, vf)
    wn, cn, vn = timed(pinst, psched, False)
    report("naive", len(tiles), psched, tiles, wn, cn, vn)
    print(f"fast and naive counters agree on the prefix: "
          f"{vf.counters == vn.counters}")
    print(f"(naive on the first {len(pre)} operations only; CPU-time "
          f"speed-up of fast over naive on that prefix {cn / cf:,.0f}x)")


if __name__ == "__main__":
    main()
