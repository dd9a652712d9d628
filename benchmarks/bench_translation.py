"""Where the paper's algorithms lose: translations against reshapings.

For small solid blocks (n = 4..9) three families of instances, each
solved to proven optimality by A*:

- ``translate``: the w×h block moved ``d`` cells to the right;
- ``transpose``: the w×h block turned into the h×w block on the same
  lower-left corner (w ≠ h), then moved ``d`` cells;
- ``line``: the w×h block turned into a row of n tiles on its bottom
  row, then moved ``d`` cells.

Printed per instance: the L1 matching, the best registered lower bound,
the optimum, the cheapest of CH2C, MWPMexpand and GLC ("paper best") and
that ÷ the optimum, and the optimal schedule's share of short trips
(carry ≤ 1 move). Unit costs.

    python benchmarks/bench_translation.py [--blocks 2x2 3x3] [--d 0 4 8]
        [--families translate line] [--time-limit 120]

Measured (session 14, 2 cores shared with a reproduction run): on pure
translations the paper best is within 0–10 % of the optimum (both about
1.3–1.5 × the matching); the loss is in reshaping.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench_headroom import cheapest

from instances.instance import Instance
from lower_bounds import best_lower_bound, l1_matching_bound
from solvers.registry import solve

PAPER = (("ch2c", {}), ("mwpm", {}), ("glc", {}))


def block(w: int, h: int, dx: int = 0) -> frozenset:
    return frozenset((x + dx, y) for x in range(w) for y in range(h))


def target(family: str, w: int, h: int, d: int) -> frozenset | None:
    if family == "translate":
        return block(w, h, d) if d > 0 else None
    if family == "transpose":
        return block(h, w, d) if w != h else None
    if family == "line":
        return frozenset((x + d, 0) for x in range(w * h))
    raise ValueError(family)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", nargs="+",
                    default=["2x2", "2x3", "3x2", "3x3", "2x4", "4x2"])
    ap.add_argument("--d", type=int, nargs="+", default=[0, 2, 4, 8])
    ap.add_argument("--families", nargs="+",
                    default=["translate", "transpose", "line"])
    ap.add_argument("--time-limit", type=float, default=120.0)
    args = ap.parse_args(argv)
    print("| family | block | n | d | matching | best bound | optimum | "
          "paper best | paper ÷ opt | opt ÷ matching | short trips |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    ratios: dict[str, list[float]] = {}
    for fam in args.families:
        for spec in args.blocks:
            w, h = (int(v) for v in spec.split("x"))
            for d in args.d:
                tgt = target(fam, w, h, d)
                if tgt is None:
                    continue
                inst = Instance(block(w, h), tgt, (0, 0),
                                name=f"{fam}-{spec}+{d}")
                opt = solve(inst, "astar", time_limit=args.time_limit)
                if opt.status.value != "optimal" or opt.schedule is None:
                    print(f"| {fam} | {spec} | {w * h} | {d} | – | – | "
                          f"{opt.status.value} | | | | |", flush=True)
                    continue
                pb = cheapest(inst, PAPER)
                m = l1_matching_bound(inst)
                prof = opt.schedule.profile()
                ratios.setdefault(fam, []).append(pb.cost / opt.cost)
                print(f"| {fam} | {spec} | {w * h} | {d} | {m:g} | "
                      f"{best_lower_bound(inst):g} | {opt.cost:g} | "
                      f"{pb.cost:g} ({pb.algorithm}) | "
                      f"{pb.cost / opt.cost:.3f} | {opt.cost / m:.3f} | "
                      f"{prof.short}/{prof.trips} |", flush=True)
    print()
    for fam, rr in ratios.items():
        print(f"{fam}: paper best ÷ optimum mean {statistics.mean(rr):.3f}"
              f", max {max(rr):.3f} over {len(rr)} instances")


if __name__ == "__main__":
    main()
