"""``tilemover reproduce``: rerun the seed's simulation study from the
bundled sets and write its figures, the numbers behind them and the
approximation ratios the seed could not measure.

Figures (PNG) written to the output directory:

- ``cost_vs_tsp_{boxy,snakey,overlapping}.png`` — total unit cost against
  the paper's TSP baseline, all algorithms, MWPMexpand failures marked at
  the bottom (the seed's Figs. sim-round-1..3);
- ``pairs_vs_tsp.png`` — pickup/dropoff pairs against TSP cost, Boxy and
  Snakey combined (Fig. pu-do-pairs);
- ``strategy.png`` — CH2C Phase-I cost by free-component strategy,
  including a U-shaped start (Fig. u-shape);
- ``bisector.png`` — ``H_cost − V_cost`` against ``H_space − V_space`` on
  the two-bisector set (Fig. bisectorTest);
- ``ratios.png`` — cost ÷ best proven lower bound per algorithm and set,
  and cost ÷ exact optimum on small instances;
- ``cost_models.png`` — mean cost as pickups get expensive;
- ``portfolio.png`` — ``portfolio`` (beyond the paper: the paper's
  algorithms' best schedule improved for a fixed time) ÷ the cheapest
  paper algorithm per instance against n.

``summary.md`` holds the tables and the fitted slopes.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import Any

from instances.instance import Instance

PAPER_ALGORITHMS = ("ch2c", "glc", "mwpm")
COLORS = {"ch2c": "#2e86de", "glc": "#e67e22", "mwpm": "#27ae60",
          "astar": "#8e44ad", "rrt": "#7f8c8d", "portfolio": "#c0392b"}
LABELS = {"ch2c": "CH2C", "glc": "GLC", "mwpm": "MWPMexpand",
          "astar": "A* (optimal)", "rrt": "RRT*",
          "portfolio": "portfolio"}
#: Seconds per ``portfolio`` run in the reproduction (``--quick``: 1 s).
PORTFOLIO_TIME = 10.0
#: ``portfolio`` runs on the first this many instances of each main set.
PORTFOLIO_PER_SET = 100


def _load_sets(names: Sequence[str], limit: int | None
               ) -> dict[str, list[Instance]]:
    from instances.generators import load_bundled

    out = {}
    for name in names:
        insts = load_bundled(name)
        out[name] = insts[:limit] if limit else insts
    return out


def _fit(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float,
                                                             float]:
    """Least-squares line ``y = a·x + b`` and R²."""
    import numpy as np

    if len(xs) < 2:
        return float("nan"), float("nan"), float("nan")
    x = np.asarray(xs, float)
    y = np.asarray(ys, float)
    a, b = np.polyfit(x, y, 1)
    pred = a * x + b
    ss_res = float(((y - pred) ** 2).sum())
    ss_tot = float(((y - y.mean()) ** 2).sum()) or 1.0
    return float(a), float(b), 1 - ss_res / ss_tot


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _box_gaps(inst: Instance) -> tuple[int, int]:
    """(gap along x, gap along y) between the bounding boxes (≤ 0 when the
    projections overlap)."""
    from instances.geometry import bounding_box

    sx0, sy0, sx1, sy1 = bounding_box(inst.start)
    tx0, ty0, tx1, ty1 = bounding_box(inst.target)
    gx = max(tx0 - sx1, sx0 - tx1) - 1
    gy = max(ty0 - sy1, sy0 - ty1) - 1
    return gx, gy


# ------------------------------------------------------------ figures
def fig_cost_vs_tsp(rows: list[dict], set_name: str, path: Path) -> dict:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    fits = {}
    fail_y = 0
    for alg in PAPER_ALGORITHMS:
        ok = [r for r in rows if r["algorithm"] == alg
              and r["set"] == set_name and r["cost"] is not None
              and r.get("tsp_paper") is not None]
        bad = [r for r in rows if r["algorithm"] == alg
               and r["set"] == set_name and r["cost"] is None
               and r.get("tsp_paper") is not None]
        xs = [r["tsp_paper"] for r in ok]
        ys = [r["cost"] for r in ok]
        ax.scatter(xs, ys, s=8, alpha=0.6, color=COLORS[alg],
                   label=f"{LABELS[alg]} ({len(ok)} solved)")
        if bad:
            ax.scatter([r["tsp_paper"] for r in bad], [fail_y] * len(bad),
                       marker="x", s=14, color=COLORS[alg],
                       label=f"{LABELS[alg]} failed ({len(bad)})")
        fits[alg] = _fit(xs, ys)
    ax.set_xlabel("TSP cost (paper's baseline)")
    ax.set_ylabel("total cost (unit model)")
    ax.set_title(f"{set_name}: cost vs TSP cost")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return fits


def fig_pairs_vs_tsp(rows: list[dict], sets: Sequence[str],
                     path: Path) -> dict:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    fits = {}
    for alg in PAPER_ALGORITHMS:
        ok = [r for r in rows if r["algorithm"] == alg and r["set"] in sets
              and r["counters"] and r.get("tsp_paper") is not None]
        xs = [r["tsp_paper"] for r in ok]
        ys = [r["counters"]["pickup"] for r in ok]
        ax.scatter(xs, ys, s=8, alpha=0.6, color=COLORS[alg],
                   label=LABELS[alg])
        fits[alg] = _fit(xs, ys)
    ax.set_xlabel("TSP cost (paper's baseline)")
    ax.set_ylabel("pickup/dropoff pairs")
    ax.set_title(" + ".join(sets) + ": pickup/dropoff pairs")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return fits


def u_shape_instance(width: int = 7, height: int = 4, stem: int = 2
                     ) -> Instance:
    """The seed's U-shaped start, 2-scaled: a U on a short central stem,
    above a block target. Left and right of the stem, the U's halves are
    two free components, so the strategies differ in walking only."""
    from instances.config import scale_cells

    mid = width // 2
    u = ({(x, stem) for x in range(width)}
         | {(0, y) for y in range(stem, stem + height)}
         | {(width - 1, y) for y in range(stem, stem + height)}
         | {(mid, y) for y in range(stem)})
    start = scale_cells(u, 2)
    n = len(start)
    cols = 2 * width
    target = set()
    y = -6
    while len(target) < n:
        for x in range(cols):
            if len(target) < n:
                target.add((x, y))
        y -= 1
    return Instance(frozenset(start), frozenset(target), name="u-shape")


def strategy_study(sets: dict[str, list[Instance]], path: Path
                   ) -> dict[str, Any]:
    """CH2C Phase-I counters for both free-component strategies under
    both sweeps (``alternate``: shifts alternate direction; ``same``: the
    seed's fixed direction, where the seed finds all-at-once dearer)."""
    from solvers.registry import solve

    plt = _plt()
    u = u_shape_instance()
    combos = [(strat, sweep) for sweep in ("alternate", "same")
              for strat in ("one_by_one", "all_at_once")]
    per = {}
    for strat, sweep in combos:
        r = solve(u, "ch2c", strategy=strat, sweep=sweep)
        per[f"{strat}, {sweep} sweep"] = (
            r.meta.get("phases", {}).get("I", {}) if r.counters else {})
    sample = [i for name in ("boxy", "snakey") if name in sets
              for i in sets[name][:50]]
    diffs: dict[str, list[float]] = {"alternate": [], "same": []}
    for inst in sample:
        for sweep, d in diffs.items():
            a = solve(inst, "ch2c", strategy="one_by_one", sweep=sweep)
            b = solve(inst, "ch2c", strategy="all_at_once", sweep=sweep)
            if a.cost is not None and b.cost is not None:
                d.append(b.cost - a.cost)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    kinds = ("move_empty", "move_loaded", "pickup", "dropoff")
    width = 0.2
    for j, label in enumerate(per):
        vals = [per[label].get(k, 0) for k in kinds]
        ax.bar([i + (j - 1.5) * width for i in range(len(kinds))], vals,
               width, label=label.replace("_", " "))
    ax.set_xticks(range(len(kinds)), kinds)
    ax.set_ylabel("Phase-I operations (U-shaped start)")
    ax.set_title("CH2C histogram creation: free-component strategies")
    ax.legend()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return {"u_shape": per, "sample_cost_diff": diffs}


def bisector_study(insts: list[Instance], path: Path) -> dict[str, Any]:
    from solvers.registry import solve

    plt = _plt()
    xs, ys = [], []
    agree = 0
    for inst in insts:
        h = solve(inst, "ch2c", bisector="horizontal")
        v = solve(inst, "ch2c", bisector="vertical")
        if h.cost is None or v.cost is None:
            continue
        gx, gy = _box_gaps(inst)
        # H_space: the vertical gap a horizontal bisector lies in;
        # V_space: the horizontal gap a vertical bisector lies in.
        hs, vs = gy, gx
        xs.append(hs - vs)
        ys.append(h.cost - v.cost)
        # The seed's rule: the larger separation decides — horizontal when
        # the boxes are close vertically (H_space < V_space), and vice versa.
        rule_h = hs < vs
        if (h.cost <= v.cost) == rule_h or h.cost == v.cost:
            agree += 1
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.scatter(xs, ys, s=8, alpha=0.6)
    a, b, r2 = _fit(xs, ys)
    if xs:
        lo, hi = min(xs), max(xs)
        ax.plot([lo, hi], [a * lo + b, a * hi + b], "k--", lw=1,
                label=f"fit: slope {a:.2f}, R² {r2:.2f}")
        ax.legend()
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_xlabel("H_space − V_space")
    ax.set_ylabel("H_cost − V_cost")
    ax.set_title("CH2C: horizontal vs vertical bisector")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return {"fit": (a, b, r2), "n": len(xs), "rule_agrees": agree}


def ratio_study(rows: list[dict], small_rows: list[dict], path: Path
                ) -> dict[str, Any]:
    plt = _plt()
    out: dict[str, Any] = {"vs_bound": {}, "vs_opt": {}}
    for r in rows:
        if r["cost"] is None or not r.get("best_lower_bound"):
            continue
        key = (r["set"], r["algorithm"])
        out["vs_bound"].setdefault(key, []).append(
            r["cost"] / r["best_lower_bound"])
    opt = {(r["instance"]): r["cost"] for r in small_rows
           if r["algorithm"] == "astar" and r["status"] == "optimal"}
    for r in small_rows:
        if r["algorithm"] == "astar" or r["cost"] is None:
            continue
        o = opt.get(r["instance"])
        if o:
            out["vs_opt"].setdefault(r["algorithm"], []).append(
                r["cost"] / o)
    bound_of_opt = [opt[r["instance"]] / r["best_lower_bound"]
                    for r in small_rows if r["algorithm"] == "astar"
                    and r["instance"] in opt and r.get("best_lower_bound")]
    out["opt_over_bound"] = bound_of_opt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    keys = sorted(out["vs_bound"])
    if keys:
        axes[0].boxplot([out["vs_bound"][k] for k in keys], showfliers=False)
        axes[0].set_xticks(range(1, len(keys) + 1),
                           [f"{s}\n{LABELS.get(a, a)}" for s, a in keys],
                           fontsize=6, rotation=60)
    axes[0].set_ylabel("cost ÷ best proven lower bound")
    algs = sorted(out["vs_opt"])
    if algs:
        axes[1].boxplot([out["vs_opt"][a] for a in algs], showfliers=True)
        axes[1].set_xticks(range(1, len(algs) + 1),
                           [LABELS.get(a, a) for a in algs])
    axes[1].set_ylabel("cost ÷ exact optimum (small instances)")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return out


def cost_model_study(rows: list[dict], path: Path,
                     ks: Sequence[float] = (1, 2, 3, 5, 8, 13)
                     ) -> dict[str, Any]:
    """Re-weigh the recorded counters with pickup = dropoff = k."""
    from instances.cost import CostModel

    plt = _plt()
    means: dict[str, list[float]] = {}
    common = defaultdict(dict)
    for r in rows:
        if r["counters"] and r["algorithm"] in PAPER_ALGORITHMS \
                and r["set"] in ("boxy", "snakey"):
            common[(r["set"], r["index"])][r["algorithm"]] = r["counters"]
    both = [v for v in common.values() if len(v) == len(PAPER_ALGORITHMS)]
    for alg in PAPER_ALGORITHMS:
        means[alg] = [statistics.fmean(
            CostModel.expensive_pickup(k).weigh(v[alg]) for v in both)
            if both else float("nan") for k in ks]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for alg in PAPER_ALGORITHMS:
        ax.plot(ks, means[alg], "o-", color=COLORS[alg], label=LABELS[alg])
    ax.set_xlabel("pickup = dropoff cost k (moves cost 1)")
    ax.set_ylabel("mean cost (instances all three solved)")
    ax.set_title("Boxy + Snakey: ranking as pickups get expensive")
    ax.legend()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return {"k": list(ks), "means": means, "instances": len(both)}


# ------------------------------------------------------------ driver
def reproduce(out_dir: str | Path, quick: bool = False, workers: int = 0,
              scheduler: str | None = None, progress: bool = True,
              limit: int | None = None, tsp_time_limit: float | None = None,
              portfolio_time: float | None = None,
              skip: Collection[str] = ()) -> Path:
    """Run the study and write figures and ``summary.md`` to ``out_dir``.

    Results go to ``out_dir/results.jsonl`` (resumable: rerunning skips
    rows already there); ``portfolio`` rows (``portfolio_time`` s each,
    default :data:`PORTFOLIO_TIME`, 1 s quick) to ``portfolio.jsonl``.
    ``skip`` leaves out studies of :data:`SKIPPABLE` (not run, their
    section says so; their rows, if any, stay for a later run)."""
    from experiments.runner import make_jobs, read_rows, run

    bad = set(skip) - set(SKIPPABLE)
    if bad:
        raise ValueError(f"cannot skip {sorted(bad)}; skippable: "
                         f"{', '.join(SKIPPABLE)}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if limit is None:
        limit = 25 if quick else None
    set_names = ("boxy", "snakey", "overlapping", "bisector")
    sets = _load_sets(set_names, limit)
    main_sets = {k: v for k, v in sets.items() if k != "bisector"}
    jobs = make_jobs(main_sets, PAPER_ALGORITHMS, with_tsp=True,
                     tsp_time_limit=tsp_time_limit)
    results = out / "results.jsonl"
    run(jobs, results, workers=workers, scheduler=scheduler,
        progress=progress)
    # Small instances for ratios against exact optima.
    small = _small_instances(12 if quick else 60)
    small_jobs = make_jobs({"small": small},
                           ("astar", *PAPER_ALGORITHMS), time_limit=60.0)
    run(small_jobs, out / "small.jsonl", workers=workers,
        scheduler=scheduler, progress=progress)
    if portfolio_time is None:
        portfolio_time = 1.0 if quick else PORTFOLIO_TIME
    head = {k: v[:PORTFOLIO_PER_SET] for k, v in main_sets.items()}
    port_jobs = (make_jobs(head, ("portfolio",), time_limit=portfolio_time)
                 + make_jobs({"small": small}, ("portfolio",),
                             time_limit=portfolio_time))
    run(port_jobs, out / "portfolio.jsonl", workers=workers,
        scheduler=scheduler, progress=progress)
    port_rows = read_rows(out / "portfolio.jsonl")
    rows = read_rows(results)
    small_rows = read_rows(out / "small.jsonl")
    port = portfolio_study(rows, port_rows, out / "portfolio.png")
    rows = rows + [r for r in port_rows if r["set"] != "small"]
    small_rows = small_rows + [r for r in port_rows if r["set"] == "small"]
    fits = {s: fig_cost_vs_tsp(rows, s, out / f"cost_vs_tsp_{s}.png")
            for s in main_sets}
    pair_fits = fig_pairs_vs_tsp(rows, ("boxy", "snakey"),
                                 out / "pairs_vs_tsp.png")
    strat = strategy_study(sets, out / "strategy.png")
    bis = bisector_study(sets["bisector"][: (40 if quick else None)],
                         out / "bisector.png")
    ratios = ratio_study(rows, small_rows, out / "ratios.png")
    cm = cost_model_study(rows, out / "cost_models.png")
    from experiments.study_obstacles import run_study, summary_lines

    if "obstacles" in skip:
        obst_lines = _skipped("Obstacles", "obstacles")
    else:
        obst_lines = summary_lines(run_study(
            out, quick=quick, workers=workers, scheduler=scheduler,
            progress=progress))
    text = _summary(rows, fits, pair_fits, strat, bis, ratios, cm, quick,
                    limit)
    text += "\n".join(_tsp_lines(rows) + _portfolio_lines(port)
                      + obst_lines) + "\n"
    from experiments.study_bille import reproduce_bille

    if "bille" in skip:
        text += "\n".join(_skipped("Bill-E (gait-aware)", "bille")) + "\n"
    else:
        text += reproduce_bille(sets, out, per_set=3 if quick
                                else min(limit or 100, 100),
                                planner_budget=3.0 if quick else None,
                                progress=progress)
    (out / "summary.md").write_text(text, encoding="utf-8")
    return out


#: Studies ``reproduce(skip=...)`` / ``--skip`` can leave out (the
#: Bill-E study runs in one process: ≈ 75 min for the full set).
SKIPPABLE = ("obstacles", "bille")


def _skipped(title: str, name: str) -> list[str]:
    return ["", f"## {title}", "",
            f"Not run in this reproduction (`--skip {name}`); rerun "
            f"without it to add this section (finished rows are kept)."]


def portfolio_study(rows: list[dict], port_rows: list[dict], path: Path
                    ) -> dict[str, Any]:
    """``portfolio`` against the cheapest of the paper's algorithms on the
    same instance, and against the best proven bound; one figure."""
    plt = _plt()
    paper: dict[tuple, float] = {}
    for r in rows:
        if r["algorithm"] in PAPER_ALGORITHMS and r["cost"] is not None:
            k = (r["set"], r["index"])
            paper[k] = min(paper.get(k, float("inf")), r["cost"])
    per: dict[str, dict[str, list]] = defaultdict(
        lambda: {"n": [], "vs_paper": [], "vs_bound": [], "secs": []})
    for r in port_rows:
        if r["set"] == "small" or r["cost"] is None:
            continue
        d = per[r["set"]]
        k = (r["set"], r["index"])
        if k in paper:
            d["n"].append(r["n"])
            d["vs_paper"].append(r["cost"] / paper[k])
        if r.get("best_lower_bound"):
            d["vs_bound"].append(r["cost"] / r["best_lower_bound"])
        if r.get("runtime_s") is not None:
            d["secs"].append(r["runtime_s"])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for s, d in sorted(per.items()):
        ax.scatter(d["n"], d["vs_paper"], s=8, alpha=0.6, label=s)
    ax.axhline(1.0, color="grey", lw=0.5)
    ax.set_xlabel("n (tiles)")
    ax.set_ylabel("portfolio cost ÷ cheapest paper algorithm")
    ax.set_title("portfolio against CH2C, GLC and MWPMexpand")
    if per:
        ax.legend()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    tl = {r.get("time_limit") for r in port_rows}
    return {"per_set": dict(per), "time_limit": sorted(
        t for t in tl if t is not None)}


def _portfolio_lines(port: dict[str, Any]) -> list[str]:
    tl = ", ".join(f"{t:g}" for t in port["time_limit"]) or "–"
    lines = ["", "## portfolio (beyond the paper)", "",
             f"`portfolio` at {tl} s per instance on the first "
             f"{PORTFOLIO_PER_SET} instances of each set; cost ÷ the "
             "cheapest of CH2C, GLC and MWPMexpand on the same instance, "
             "and cost ÷ best proven lower bound (mean | median | max):",
             "", "| set | runs | ÷ paper mean | median | max | "
             "÷ bound mean | median | max | never costlier | mean s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for s, d in sorted(port["per_set"].items()):
        worse = sum(v > 1 + 1e-9 for v in d["vs_paper"])
        lines.append(
            f"| {s} | {len(d['vs_paper'])} | {_stats(d['vs_paper'])} | "
            f"{_stats(d['vs_bound'])} | "
            f"{len(d['vs_paper']) - worse}/{len(d['vs_paper'])} | "
            f"{_mean(d['secs'])} |")
    return lines


def _tsp_lines(rows: list[dict]) -> list[str]:
    """How good the x-axis is: the TSP baseline's proofs and gaps."""
    tsp: dict[tuple, dict] = {}
    for r in rows:
        if r.get("tsp_paper") is not None:
            tsp[(r["set"], r["index"])] = r
    lines = ["", "## TSP baseline (the x-axis)", "",
             "| set | instances | proven optimal | mean gap | max gap | "
             "mean s | max s |", "|---|---|---|---|---|---|---|"]
    for s in sorted({k[0] for k in tsp}):
        rr = [v for k, v in tsp.items() if k[0] == s]
        gaps = [v.get("tsp_gap") or 0.0 for v in rr]
        secs = [v["tsp_runtime_s"] for v in rr if "tsp_runtime_s" in v]
        proven = sum(v.get("tsp_status") == "optimal" for v in rr)
        lines.append(
            f"| {s} | {len(rr)} | {proven} ({100 * proven / len(rr):.0f} %)"
            f" | {100 * statistics.fmean(gaps):.2f} % | "
            f"{100 * max(gaps):.2f} % | {_mean(secs)} | "
            f"{max(secs):.1f} |" if secs else
            f"| {s} | {len(rr)} | {proven} | "
            f"{100 * statistics.fmean(gaps):.2f} % | "
            f"{100 * max(gaps):.2f} % | – | – |")
    lines += ["", "Gap = (tour − proven tour bound) ÷ tour. Time limit per "
              "instance: `lower_bounds.tsp_paper.scaled_time_limit` "
              "(n²/400 s, 2–60 s) unless `--tsp-time-limit` is given."]
    return lines


def _small_instances(count: int) -> list[Instance]:
    """Small mixed instances (n = 4..7) from the bundled generators."""
    from instances.generators import generate

    fams = ("boxy", "snakey", "overlapping", "bisector")
    per = max(1, count // len(fams))
    out = []
    for k, fam in enumerate(fams):
        out += generate(fam, per, 9000 + k, tiles=(4, 7), gap=(1, 3))
    return out


def _stats(vals: Sequence[float]) -> str:
    if not vals:
        return "– | – | –"
    return (f"{statistics.fmean(vals):.3f} | {statistics.median(vals):.3f}"
            f" | {max(vals):.3f}")


def _summary(rows, fits, pair_fits, strat, bis, ratios, cm, quick,
             limit=None) -> str:
    lines = ["# tilemover reproduction of the seed's simulation study", ""]
    mode = "quick (subset)" if quick else "full"
    if limit is not None:
        mode += f", first {limit} instances per set"
    lines.append(f"Mode: {mode}. "
                 "Unit costs unless stated. TSP = the paper's baseline "
                 "(L* − 2n, CP-SAT), not a lower bound.")
    lines += ["", "## Per set and algorithm", "",
              "| set | algorithm | runs | solved | mean cost | mean cost ÷ "
              "TSP | mean pickups | slope vs TSP | R² |",
              "|---|---|---|---|---|---|---|---|---|"]
    for s in fits:
        for alg in PAPER_ALGORITHMS:
            rr = [r for r in rows if r["set"] == s and r["algorithm"] == alg]
            ok = [r for r in rr if r["cost"] is not None]
            ratio = [r["cost"] / r["tsp_paper"] for r in ok
                     if r.get("tsp_paper")]
            a, _b, r2 = fits[s][alg]
            lines.append(
                f"| {s} | {LABELS[alg]} | {len(rr)} | {len(ok)} | "
                f"{_mean([r['cost'] for r in ok])} | {_mean(ratio)} | "
                f"{_mean([r['counters']['pickup'] for r in ok])} | "
                f"{a:.2f} | {r2:.2f} |")
    lines += ["", "## Pickup/dropoff pairs vs TSP (Boxy + Snakey)", "",
              "| algorithm | slope | R² |", "|---|---|---|"]
    for alg, (a, _b, r2) in pair_fits.items():
        lines.append(f"| {LABELS[alg]} | {a:.3f} | {r2:.2f} |")
    lines += ["", "## Free-component strategy (CH2C Phase I, U-shaped "
              "start)", "", "| strategy | move_empty | move_loaded | "
              "pickup | dropoff |", "|---|---|---|---|---|"]
    for strat_name, c in strat["u_shape"].items():
        lines.append(f"| {strat_name} | {c.get('move_empty', '–')} | "
                     f"{c.get('move_loaded', '–')} | {c.get('pickup', '–')}"
                     f" | {c.get('dropoff', '–')} |")
    for sweep, d in strat["sample_cost_diff"].items():
        if d:
            lines.append("")
            lines.append(f"On {len(d)} Boxy/Snakey instances ({sweep} "
                         f"sweep), all-at-once − one-by-one total cost: "
                         f"mean {statistics.fmean(d):.1f}, min {min(d):g}, "
                         f"max {max(d):g}.")
    a, b, r2 = bis["fit"]
    lines += ["", "## Horizontal vs vertical bisector", "",
              f"{bis['n']} two-bisector instances; fit H_cost − V_cost = "
              f"{a:.2f}·(H_space − V_space) + {b:.1f}, R² = {r2:.2f}. "
              f"The seed's rule (horizontal when H_space < V_space) picks "
              f"the cheaper or equal side on {bis['rule_agrees']} of "
              f"{bis['n']}.",
              "", "H_space is the vertical gap between the boxes (where a "
              "horizontal bisector lies), V_space the horizontal gap."]
    lines += ["", "## Approximation ratios (beyond the paper)", "",
              "Cost ÷ best proven lower bound (mean | median | max):", "",
              "| set | algorithm | mean | median | max |",
              "|---|---|---|---|---|"]
    for (s, alg), vals in sorted(ratios["vs_bound"].items()):
        lines.append(f"| {s} | {LABELS.get(alg, alg)} | {_stats(vals)} |")
    lines += ["", "Cost ÷ exact optimum (A*, small instances):", "",
              "| algorithm | runs | mean | median | max |",
              "|---|---|---|---|---|"]
    for alg, vals in sorted(ratios["vs_opt"].items()):
        lines.append(f"| {LABELS.get(alg, alg)} | {len(vals)} | "
                     f"{_stats(vals)} |")
    ob = ratios["opt_over_bound"]
    if ob:
        lines.append("")
        lines.append(f"Optimum ÷ best lower bound on the same small "
                     f"instances: {_stats(ob)} (mean | median | max).")
    lines += ["", "## Cost models: pickups get expensive", "",
              f"Mean cost over the {cm['instances']} Boxy/Snakey instances "
              "all three algorithms solved, re-weighed from the recorded "
              "counters (pickup = dropoff = k):", "",
              "| k | " + " | ".join(LABELS[a] for a in PAPER_ALGORITHMS)
              + " |", "|---|" + "---|" * len(PAPER_ALGORITHMS)]
    for i, k in enumerate(cm["k"]):
        lines.append(f"| {k:g} | " + " | ".join(
            f"{cm['means'][a][i]:.1f}" for a in PAPER_ALGORITHMS) + " |")
    return "\n".join(lines) + "\n"


def _mean(vals) -> str:
    vals = list(vals)
    return f"{statistics.fmean(vals):.2f}" if vals else "–"
