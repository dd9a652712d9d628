"""Time per n of CH2C, GLC and MWPMexpand on Boxy- and Snakey-like
instances (n = 10², 10³, 10⁴, 3·10⁴), a table and a log-log figure.

The instances are those of the bundled Boxy / Snakey sets at a fixed
size: :func:`instances.generators.boxy_family` /
:func:`~instances.generators.snakey_family` (the generators of the
bundled sets) with ``tiles=n``, a horizontal bisector and the default gap
range, seed ``--seed``. Each run is one ``solvers.solve`` call (planner,
then the independent verifier's replay); the table gives the planner's
time (``runtime_s``), the whole call's wall and CPU time, the status and
the cost (and for MWPMexpand which matching ran: ``dense`` or, above
``sparse_above`` obstacle-free tiles, ``l1_flow``). The kernels are
compiled (numba) on a small instance first, so compile time is not
counted. A run over ``--time-cap`` seconds ends as
``timeout``; larger sizes of that algorithm and shape are then skipped.

Run (from the repository root): ``python -m benchmarks.bench_scale
[--sizes 100 1000 10000 30000] [--algorithms ch2c glc mwpm]
[--shapes boxy snakey] [--time-cap 600] [--out /tmp/bench_scale.png]
[--profile ALG SHAPE N] [--rows R.json] [--from-rows R.json]``. Figures are
printed, nothing is asserted. Note the machine load (``uptime``) beside
any number you quote: CPU time is the steadier figure on a shared
machine.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import time
from pathlib import Path

from instances.generators import boxy_family, snakey_family
from solvers.registry import solve

SHAPES = {"boxy": boxy_family, "snakey": snakey_family}


def instance(shape: str, n: int, seed: int):
    return SHAPES[shape](seed, tiles=n, case="horizontal")


def warm_up(algorithms: list[str]) -> None:
    """Compile the numba kernels (and fill their cache) off the clock."""
    for shape in SHAPES:
        inst = instance(shape, 60, 0)
        for a in algorithms:
            solve(inst, a)
            if a == "mwpm":  # and the large inputs' L1 matching kernels
                solve(inst, a, sparse_above=0)


def run(algorithms: list[str], shapes: list[str], sizes: list[int],
        seed: int, cap: float) -> list[dict]:
    rows = []
    print(f"load: {os.getloadavg()[0]:.2f} (1-min average)")
    print(f"{'shape':<7} {'n':>6} {'algorithm':<6} {'status':<9} "
          f"{'planner s':>9} {'wall s':>8} {'cpu s':>8} {'cost':>11}")
    for shape in shapes:
        for a in algorithms:
            for n in sizes:
                inst = instance(shape, n, seed)
                t0, c0 = time.perf_counter(), time.process_time()
                res = solve(inst, a, time_limit=cap)
                wall = time.perf_counter() - t0
                cpu = time.process_time() - c0
                row = {"shape": shape, "n": n, "algorithm": a,
                       "status": str(res.status), "planner_s": res.runtime_s,
                       "wall_s": wall, "cpu_s": cpu, "cost": res.cost,
                       "reason": res.meta.get("reason"),
                       "matching": res.meta.get("matching")}
                rows.append(row)
                cost = "-" if res.cost is None else f"{res.cost:.0f}"
                extra = f"  ({row['reason']})" if row["reason"] else ""
                if row["matching"]:  # MWPMexpand: dense or l1_flow
                    extra += f"  [{row['matching']} matching]"
                print(f"{shape:<7} {n:>6} {a:<6} {row['status']:<9} "
                      f"{res.runtime_s:>9.2f} {wall:>8.2f} {cpu:>8.2f} "
                      f"{cost:>11}{extra}", flush=True)
                if str(res.status) == "timeout":
                    break
    return rows


def figure(rows: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    styles = {"boxy": "-", "snakey": "--"}
    colours = {"ch2c": "C0", "glc": "C1", "mwpm": "C2"}
    keys = sorted({(r["algorithm"], r["shape"]) for r in rows})
    for a, shape in keys:
        # runs that ran: not timed out, not refused (matching_too_large)
        pts = [r for r in rows
               if r["algorithm"] == a and r["shape"] == shape
               and r["status"] != "timeout"
               and r.get("reason") != "matching_too_large"]
        if not pts:
            continue
        xs = [r["n"] for r in pts]
        ys = [r["cpu_s"] for r in pts]
        ax.plot(xs, ys, styles.get(shape, "-"), color=colours.get(a),
                label=f"{a} / {shape}")
        for r in pts:  # filled: solved; open: ended failed
            ok = r["status"] in ("feasible", "optimal")
            ax.plot([r["n"]], [r["cpu_s"]], "o", color=colours.get(a),
                    markerfacecolor=colours.get(a) if ok else "white")
    ns = sorted({r["n"] for r in rows})
    if len(ns) > 1:
        for k, lab in ((1, "∝ n"), (2, "∝ n²")):
            y0 = 0.01
            ax.plot(ns, [y0 * (n / ns[0]) ** k for n in ns], ":",
                    color="grey", linewidth=0.8)
            ax.annotate(lab, (ns[-1], y0 * (ns[-1] / ns[0]) ** k),
                        fontsize=8, color="grey")
    ax.axhline(60, color="red", linewidth=0.6)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("tiles n")
    ax.set_ylabel("CPU s per solve (planner + verifier)")
    ax.set_title("time per n, one core (open marker: ended failed)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    print(f"figure: {out}")


def profile(algorithm: str, shape: str, n: int, seed: int,
            top: int = 20) -> None:
    inst = instance(shape, n, seed)
    pr = cProfile.Profile()
    pr.enable()
    res = solve(inst, algorithm)
    pr.disable()
    print(f"== cProfile {algorithm} {shape} n={n}: {res.status}, planner "
          f"{res.runtime_s:.2f} s ==")
    for key in ("tottime", "cumtime"):
        out = io.StringIO()
        pstats.Stats(pr, stream=out).sort_stats(key).print_stats(top)
        print(out.getvalue())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+",
                    default=[100, 1000, 10000, 30000])
    ap.add_argument("--algorithms", nargs="+",
                    default=["ch2c", "glc", "mwpm"])
    ap.add_argument("--shapes", nargs="+", default=["boxy", "snakey"],
                    choices=sorted(SHAPES))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-cap", type=float, default=600.0,
                    help="seconds per run (default 600)")
    ap.add_argument("--out", type=Path,
                    default=Path("/tmp/tilemover_bench_scale.png"))
    ap.add_argument("--profile", nargs=3, metavar=("ALG", "SHAPE", "N"),
                    help="only cProfile one run")
    ap.add_argument("--rows", type=Path,
                    help="also write the table's rows (JSON) here")
    ap.add_argument("--from-rows", type=Path,
                    help="only redraw the figure from rows written before")
    args = ap.parse_args()
    if args.from_rows:
        figure(json.loads(args.from_rows.read_text()), args.out)
        return
    warm_up(args.algorithms if not args.profile else [args.profile[0]])
    if args.profile:
        a, shape, n = args.profile
        profile(a, shape, int(n), args.seed)
        return
    rows = run(args.algorithms, args.shapes, sorted(args.sizes), args.seed,
               args.time_cap)
    if args.rows:
        args.rows.write_text(json.dumps(rows, indent=1))
    figure(rows, args.out)


if __name__ == "__main__":
    main()
