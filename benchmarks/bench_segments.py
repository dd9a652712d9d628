"""Speed of the portfolio's segment moves: milliseconds per try.

Every move of ``solvers.neighbourhoods`` proposes a segment of trips and
calls ``TripSchedule.try_segment`` (price the walks by the DP, and only
for a change that pays: build the operations and replay the segment in
the verifier). This prints, per move, tries, accepted changes and the
mean milliseconds per try, on the GLC schedule of a bundled instance and
of a generated one (plain descent, each move alone for ``--seconds``).

    python benchmarks/bench_segments.py [--seconds 3] [--set boxy --index 9]
        [--tiles 1000]

To compare two checkouts, run the script with ``PYTHONPATH`` set to each
(the script imports whatever ``solvers`` is first on the path).
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

sys.path.append(str(Path(__file__).resolve().parents[1]))

from heuristics.glc import glc
from instances.cost import CostModel
from instances.generators import generate_one, load_bundled
from solvers import neighbourhoods as nb

MOVES = ("resequence", "reassign", "split", "relay")


def measure(inst, seconds: float) -> None:
    cost = CostModel.unit()
    sched = glc(inst, cost=cost).schedule
    warm = nb.TripSchedule(inst, sched, cost)  # compile the DP kernel
    nb.resequence(warm, random.Random(0), tries=3)
    for name in MOVES:
        ts = nb.TripSchedule(inst, sched, cost)
        rng = random.Random(1)
        move = getattr(nb, name)
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            move(ts, rng)
        dt = time.perf_counter() - t0
        tries, wins = ts.stats.get(name, [0, 0])
        per = f"{dt / tries * 1e3:.3f}" if tries else "–"
        print(f"| {inst.name} | {inst.n} | {name} | {tries} | {wins} | "
              f"{per} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--set", default="boxy")
    ap.add_argument("--index", type=int, default=9)
    ap.add_argument("--tiles", type=int, default=1000,
                    help="size of the generated bisector instance (0: none)")
    a = ap.parse_args()
    print("| instance | n | move | tries | accepted | ms per try |")
    print("|---|---|---|---|---|---|")
    measure(load_bundled(a.set)[a.index], a.seconds)
    if a.tiles:
        measure(generate_one("bisector", 7, 0, tiles=a.tiles), a.seconds)


if __name__ == "__main__":
    main()
