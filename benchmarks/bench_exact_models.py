"""How often the time-indexed exact models prove optimality, and how fast.

For n in ``--sizes`` it draws ``--count`` seeded random instances
(``tests.shapes.random_instance``, kind ``any``), runs ``cpsat`` and
``ilp`` one after the other (never in parallel) through
:func:`solvers.registry.solve` with ``--time-limit`` seconds each, and
prints per model and n: the share proven optimal, the median wall time
(a timeout counts as its wall time), the median optimum, how the optima
were proved (``inf``: the strict-improvement model is infeasible, ``opt``:
a model optimum, ``lb``: the cost meets the lower bound, ``sb``: the
solver's bound meets the incumbent), the machine load, and whether the
two models agree wherever both proved optimality. ``--bounds chain``
keeps ``lower_bounds.best_lower_bound`` out (models prove more alone).

Usage::

    python benchmarks/bench_exact_models.py --sizes 4 5 6 --count 5 \\
        --time-limit 30 [--models cpsat ilp] [--seed 7]

The full protocol of the issue is ``--count 20 --time-limit 60``.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from instances.cost import CostModel
from instances.result import Status
from solvers.registry import solve
from tests.shapes import random_instance


def _proof_kind(proof: str) -> str:
    """Short name of ``meta["proof"]`` (see the module docstring)."""
    if proof.startswith("no plan of cost"):
        return "inf"
    if proof.startswith("model optimum"):
        return "opt"
    if proof.startswith("cost meets"):
        return "lb"
    if proof.startswith("solver bound"):
        return "sb"
    return "other"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[4, 5, 6])
    ap.add_argument("--count", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--models", nargs="+", default=["cpsat", "ilp"])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--bounds", default="best",
                    choices=["best", "chain", "none"])
    ap.add_argument("--no-potential", action="store_true",
                    help="without the flow potential rows (lp_potential)")
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args(argv)
    cost = CostModel.unit()
    print(f"# exact models, unit cost, limit {args.time_limit:g} s, "
          f"{args.count} instances per n, seed {args.seed}, 1 worker, "
          f"bounds {args.bounds}, potential {not args.no_potential}, "
          f"load {os.getloadavg()[0]:.2f}")
    print(f"{'model':6} {'n':>2} {'proven':>7} {'median_s':>9} "
          f"{'max_s':>7} {'median_opt':>10} {'median_cells':>12} "
          f"{'median_H':>8} {'load':>5}  proofs")
    agree = True
    for n in args.sizes:
        rng = random.Random(args.seed * 1000 + n)
        insts = []
        while len(insts) < args.count:
            inst = random_instance(n, rng)
            if inst.start != inst.target:
                insts.append(inst)
        optima: dict[str, list[float | None]] = {}
        for model in args.models:
            times, opts, cells, hs = [], [], [], []
            proofs: dict[str, int] = {}
            proven = 0
            optima[model] = []
            for k, inst in enumerate(insts):
                t0 = time.perf_counter()
                res = solve(inst, model, cost=cost,
                            time_limit=args.time_limit, bounds=args.bounds,
                            lp_potential=not args.no_potential)
                dt = time.perf_counter() - t0
                times.append(dt)
                ok = res.status == Status.OPTIMAL
                proven += ok
                optima[model].append(res.cost if ok else None)
                if ok:
                    opts.append(res.cost)
                    kind = _proof_kind(res.meta.get("proof", ""))
                    proofs[kind] = proofs.get(kind, 0) + 1
                rounds = res.meta.get("rounds") or [{}]
                cells.append(rounds[-1].get("cells", 0))
                hs.append(rounds[-1].get("horizon", 0))
                if args.verbose:
                    print(f"  {model} n={n} #{k}: {res.summary()}",
                          flush=True)
            med_opt = statistics.median(opts) if opts else float("nan")
            print(f"{model:6} {n:>2} {proven:>3}/{len(insts):<3} "
                  f"{statistics.median(times):>9.2f} {max(times):>7.2f} "
                  f"{med_opt:>10g} {statistics.median(cells):>12g} "
                  f"{statistics.median(hs):>8g} "
                  f"{os.getloadavg()[0]:>5.2f}  "
                  + " ".join(f"{k}{v}" for k, v in sorted(proofs.items())),
                  flush=True)
        if len(args.models) >= 2:
            a, b = (optima[m] for m in args.models[:2])
            for x, y in zip(a, b, strict=True):
                if x is not None and y is not None and x != y:
                    agree = False
                    print(f"  DISAGREE at n={n}: {x} vs {y}")
    print(f"# models agree where both proved optimality: {agree}")
    return 0 if agree else 1


if __name__ == "__main__":
    raise SystemExit(main())
