"""Obstacles: the solvability check of ``tilemover generate --obstacles``
and the obstacle study of ``tilemover reproduce``.

The check (:func:`check_solvable`) is cheap and practical: an instance is
*solvable* when GLC (or, for small n, exact A*) returns a schedule that the
verifier accepts; it is *infeasible* when GLC finds a target cell that no
obstacle-free path joins to the tiles (a sound certificate: a tile only
ever lands next to a tile) or when exact A* exhausts the reachable state
space; otherwise it is unknown and the generator draws other obstacles.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from instances.instance import Instance
from instances.result import Status

#: Exact A* is tried (after GLC) up to this many tiles.
EXACT_MAX_N = 10


def check_solvable(inst: Instance, *, time_limit: float = 10.0,
                   exact_max_n: int = EXACT_MAX_N,
                   exact_time_limit: float = 10.0
                   ) -> tuple[str | None, str]:
    """``("solvable", how)``, ``("infeasible", how)`` (proven) or
    ``(None, "unknown")``; ``how`` names the algorithm that decided."""
    from solvers.registry import solve

    r = solve(inst, "glc", time_limit=time_limit)
    if r.schedule is not None:  # solve() verified it
        return "solvable", "glc"
    if r.status == Status.INFEASIBLE:
        return "infeasible", f"glc: {r.meta.get('reason', 'infeasible')}"
    if inst.n <= exact_max_n:
        a = solve(inst, "astar", time_limit=exact_time_limit)
        if a.schedule is not None:
            return "solvable", "astar"
        if a.status == Status.INFEASIBLE:
            return "infeasible", (f"astar: "
                                  f"{a.meta.get('reason', 'infeasible')}")
    return None, "unknown"


# ------------------------------------------------------------ the study
#: Algorithms of the study (the seed's obstacle algorithms, CH2C and lns).
ALGORITHMS = ("glc", "mwpm", "rrt", "ch2c", "lns")
DENSITIES = (0.0, 0.05, 0.1, 0.2)
LABELS = {"glc": "GLC", "mwpm": "MWPMexpand", "rrt": "RRT*",
          "ch2c": "CH2C", "lns": "lns", "astar": "A* (optimal)"}
COLORS = {"ch2c": "#2e86de", "glc": "#e67e22", "mwpm": "#27ae60",
          "rrt": "#7f8c8d", "lns": "#c0392b", "astar": "#8e44ad"}


def study_sets(quick: bool) -> tuple[dict[str, list[Instance]],
                                     dict[str, list[Instance]]]:
    """``(main, small)``: per density a set ``"obst<d>"`` of instances with
    the same start and target shapes at every density (the shape seed does
    not depend on the density), obstacles drawn without a solvability
    check, so nothing is selected by an algorithm; ``small`` instances
    (n = 5..7) get exact A* optima."""
    from instances.generators import generate

    fams = ("boxy", "snakey") if quick else ("boxy", "snakey",
                                             "overlapping", "bisector")
    per, tiles = (2, (8, 14)) if quick else (4, (10, 30))
    small_per = 1 if quick else 2
    main: dict[str, list[Instance]] = {}
    small: dict[str, list[Instance]] = {}
    for d in DENSITIES:
        key = f"obst{d:g}"
        main[key] = [i for k, f in enumerate(fams)
                     for i in generate(f, per, 500 + k, tiles=tiles,
                                       gap=(1, 4), obstacles=d)]
        small[key] = [i for k, f in enumerate(fams)
                      for i in generate(f, small_per, 600 + k,
                                        tiles=(5, 7), gap=(1, 3),
                                        obstacles=d)]
    return main, small


def run_study(out: Path, *, quick: bool = False, workers: int = 0,
              scheduler: str | None = None, progress: bool = True
              ) -> dict[str, Any]:
    """Run the obstacle study into ``out`` (``obstacles.jsonl``,
    ``obstacles_small.jsonl``, resumable; figure ``obstacles.png``) and
    return its numbers (see :func:`summarise`)."""
    from experiments.runner import make_jobs, read_rows, run

    main, small = study_sets(quick)
    limit = 3.0 if quick else 5.0
    run(make_jobs(main, ALGORITHMS, time_limit=limit, with_bounds=False),
        out / "obstacles.jsonl", workers=workers, scheduler=scheduler,
        progress=progress)
    run(make_jobs(small, ("astar", *ALGORITHMS),
                  time_limit=10.0 if quick else 20.0, with_bounds=False),
        out / "obstacles_small.jsonl", workers=workers, scheduler=scheduler,
        progress=progress)
    res = summarise(read_rows(out / "obstacles.jsonl"),
                    read_rows(out / "obstacles_small.jsonl"))
    res["time_limit"] = limit
    figure(res, out / "obstacles.png")
    return res


def _density(set_name: str) -> float:
    return float(set_name.removeprefix("obst"))


def _verdicts(rows: Sequence[dict]) -> dict[tuple, str]:
    """Per (set, index): ``solvable`` (some algorithm's verified schedule),
    ``infeasible`` (some algorithm proved it), else ``unknown``."""
    out: dict[tuple, str] = {}
    for r in rows:
        k = (r["set"], r["index"])
        if r["cost"] is not None:
            out[k] = "solvable"
        elif r["status"] == "infeasible" and out.get(k) != "solvable":
            out[k] = "infeasible"
        else:
            out.setdefault(k, "unknown")
    return out


def summarise(rows: Sequence[dict], small_rows: Sequence[dict]
              ) -> dict[str, Any]:
    """Per density: instance counts by verdict, and per algorithm the runs,
    solved (of the solvable), reasons of failures, mean cost, mean cost ÷
    the best cost any algorithm found; on small instances, cost ÷ the A*
    optimum."""
    verdict = _verdicts(rows)
    best: dict[tuple, float] = {}
    for r in rows:
        if r["cost"] is not None:
            k = (r["set"], r["index"])
            best[k] = min(best.get(k, r["cost"]), r["cost"])
    opt = {(r["set"], r["index"]): r["cost"] for r in small_rows
           if r["algorithm"] == "astar" and r["status"] == "optimal"}
    small_inf = {(r["set"], r["index"]) for r in small_rows
                 if r["algorithm"] == "astar"
                 and r["status"] == "infeasible"}
    per: dict[float, dict[str, Any]] = {}
    for s in sorted({r["set"] for r in rows}, key=_density):
        d = _density(s)
        keys = [k for k in verdict if k[0] == s]
        entry: dict[str, Any] = {
            "instances": len(keys),
            "solvable": sum(verdict[k] == "solvable" for k in keys),
            "infeasible": sum(verdict[k] == "infeasible" for k in keys),
            "unknown": sum(verdict[k] == "unknown" for k in keys),
            "algorithms": {}}
        for alg in ALGORITHMS:
            rr = [r for r in rows if r["set"] == s and r["algorithm"] == alg
                  and verdict[(s, r["index"])] == "solvable"]
            ok = [r for r in rr if r["cost"] is not None]
            reasons: dict[str, int] = {}
            for r in rr:
                if r["cost"] is None:
                    why = (r.get("meta") or {}).get("reason") or r["status"]
                    why = str(why)[:60]
                    reasons[why] = reasons.get(why, 0) + 1
            entry["algorithms"][alg] = {
                "runs": len(rr), "solved": len(ok),
                "mean_cost": (statistics.fmean(r["cost"] for r in ok)
                              if ok else None),
                "vs_best": (statistics.fmean(
                    r["cost"] / best[(s, r["index"])] for r in ok
                    if best[(s, r["index"])]) if ok else None),
                "reasons": reasons}
        sm = [r for r in small_rows if r["set"] == s]
        entry["small"] = {
            "instances": len({r["index"] for r in sm}),
            "optimal": sum(1 for k in opt if k[0] == s),
            "infeasible": sum(1 for k in small_inf if k[0] == s),
            "mean_opt": (statistics.fmean(v for k, v in opt.items()
                                          if k[0] == s)
                         if any(k[0] == s for k in opt) else None),
            "vs_opt": {}}
        for alg in ALGORITHMS:
            vals = [r["cost"] / opt[(s, r["index"])] for r in sm
                    if r["algorithm"] == alg and r["cost"] is not None
                    and opt.get((s, r["index"]))]
            runs = sum(1 for r in sm if r["algorithm"] == alg
                       and (s, r["index"]) in opt)
            entry["small"]["vs_opt"][alg] = {
                "solved": len(vals), "of": runs,
                "mean": statistics.fmean(vals) if vals else None}
        per[d] = entry
    return {"densities": per}


def figure(res: dict[str, Any], path: Path) -> None:
    """Success rate, cost ÷ best found, and cost ÷ optimum (small
    instances) against obstacle density."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per = res["densities"]
    ds = sorted(per)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for alg in ALGORITHMS:
        st = [per[d]["algorithms"][alg] for d in ds]
        rate = [a["solved"] / a["runs"] if a["runs"] else float("nan")
                for a in st]
        vb = [a["vs_best"] if a["vs_best"] is not None else float("nan")
              for a in st]
        vo = [per[d]["small"]["vs_opt"][alg]["mean"] for d in ds]
        vo = [v if v is not None else float("nan") for v in vo]
        kw = {"color": COLORS[alg], "label": LABELS[alg], "marker": "o"}
        axes[0].plot(ds, rate, **kw)
        axes[1].plot(ds, vb, **kw)
        axes[2].plot(ds, vo, **kw)
    axes[0].set_ylabel("solved ÷ solvable instances")
    axes[0].set_ylim(-0.05, 1.05)
    axes[1].set_ylabel("cost ÷ best cost found (solved runs)")
    axes[2].set_ylabel("cost ÷ A* optimum (n = 5..7)")
    for ax in axes:
        ax.set_xlabel("obstacle density")
        ax.set_xticks(ds)
    axes[0].legend(fontsize=8)
    fig.suptitle("Obstacles: success and cost against obstacle density")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _f(v: float | None, fmt: str = ".2f") -> str:
    return "–" if v is None else format(v, fmt)


def summary_lines(res: dict[str, Any]) -> list[str]:
    """The ``summary.md`` section."""
    per = res["densities"]
    lines = ["", "## Obstacles", "",
             "Obstacle cells drawn at random (seeded) in the bounding box "
             "of S ∪ T grown by 2, never on S ∪ T, without a solvability "
             "check; the same shapes at every density. An instance is "
             "*solvable* when some algorithm returned a verified schedule, "
             "*infeasible* when one proved it (GLC/MWPMexpand: a target "
             "cell cut off from the tiles; A*: state space exhausted). "
             f"Time limit {res.get('time_limit', '–')} s per run (lns, "
             "RRT* and GLC honour it). Solved counts are of the solvable "
             "instances; cost ÷ best is against the cheapest schedule any "
             "algorithm found. Figure: `obstacles.png`.", "",
             "| density | instances | solvable | infeasible | unknown | "
             + " | ".join(LABELS[a] + " solved" for a in ALGORITHMS)
             + " |", "|---|---|---|---|---|" + "---|" * len(ALGORITHMS)]
    for d in sorted(per):
        e = per[d]
        cells = [f"{e['algorithms'][a]['solved']}/"
                 f"{e['algorithms'][a]['runs']}" for a in ALGORITHMS]
        lines.append(f"| {d:g} | {e['instances']} | {e['solvable']} | "
                     f"{e['infeasible']} | {e['unknown']} | "
                     + " | ".join(cells) + " |")
    lines += ["", "Mean cost (unit) and, in brackets, mean cost ÷ best "
              "found, per algorithm over its solved runs:", "",
              "| density | " + " | ".join(LABELS[a] for a in ALGORITHMS)
              + " |", "|---|" + "---|" * len(ALGORITHMS)]
    for d in sorted(per):
        al = per[d]["algorithms"]
        lines.append(f"| {d:g} | " + " | ".join(
            f"{_f(al[a]['mean_cost'], '.1f')} ({_f(al[a]['vs_best'])})"
            for a in ALGORITHMS) + " |")
    lines += ["", "Small instances (n = 5..7): A* optimum and cost ÷ "
              "optimum (solved / instances with a proven optimum):", "",
              "| density | instances | proven optimal | proven infeasible "
              "| mean optimum | " + " | ".join(LABELS[a] for a in ALGORITHMS)
              + " |", "|---|---|---|---|---|" + "---|" * len(ALGORITHMS)]
    for d in sorted(per):
        sm = per[d]["small"]
        cells = [f"{_f(sm['vs_opt'][a]['mean'], '.3f')} "
                 f"({sm['vs_opt'][a]['solved']}/{sm['vs_opt'][a]['of']})"
                 for a in ALGORITHMS]
        lines.append(f"| {d:g} | {sm['instances']} | {sm['optimal']} | "
                     f"{sm['infeasible']} | {_f(sm['mean_opt'], '.1f')} | "
                     + " | ".join(cells) + " |")
    reasons: dict[str, int] = {}
    for d in per:
        for a in ALGORITHMS:
            for why, c in per[d]["algorithms"][a]["reasons"].items():
                k = f"{LABELS[a]}: {why}"
                reasons[k] = reasons.get(k, 0) + c
    if reasons:
        lines += ["", "Failures on solvable instances (all densities): "
                  + "; ".join(f"{k} × {v}" for k, v in
                              sorted(reasons.items(), key=lambda kv: -kv[1]))
                  + "."]
    return lines
