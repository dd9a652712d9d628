"""The Bill-E study of ``tilemover reproduce`` (MODEL.md §2): how many
primitives and manual assists each algorithm's schedule needs on the
robot, and which algorithm needs the fewest.

For each instance and rule setting (``default``: reach ``sides`` with
assists; ``front``: ``--reach front``; ``no-assist``: ``--no-assist``):

- ``ch2c``, ``glc``, ``mwpm``: the abstract schedule
  (:func:`solvers.registry.solve`, :data:`ABSTRACT_LIMIT` s, computed once
  per instance) converted exactly (:func:`instances.bille.convert`); time
  = abstract run + conversion;
- ``planner``: what ``tilemover solve -a glc --robot bille`` returns
  (:func:`solvers.bille_solve.solve_bille`: the gait planner
  :func:`heuristics.bille_plan.bille_plan`, or converted GLC when that is
  cheaper), with its default budget
  (:data:`solvers.bille_solve.DEFAULT_BUDGET`) unless one is given; time =
  the wall time of that call. ``planner_won`` says which candidate it
  returned;
- ``ch2c-gait``: the gait-aware CH2C prototype
  (:func:`heuristics.bille_ch2c.bille_ch2c`, same budget): CH2C variants
  chosen by converted gait cost, the tail from the first trip needing an
  assist (or, without assists, the first that does not convert) handed to
  the gait planner; ``handover`` is that trip index when it paid.

Every gait schedule is replayed by :func:`instances.bille.verify_gait`
under its rules (a failed replay raises: it would be a bug). Rows go to a
JSON Lines file and are resumable (an instance whose rows are all there
is skipped). :func:`table` aggregates per (setting, algorithm): solved
share, mean primitives, assists and hard locations, gait ÷ abstract
makespan (the same trips' abstract unit makespan), gait cost ÷ gait bound
(:func:`lower_bounds.gait.gait_lower_bound`) and seconds per instance.
:func:`fig_assists_vs_n` draws assists per algorithm against ``n``.
"""

from __future__ import annotations

import itertools
import json
import statistics
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

from instances.bille import BilleRules, convert, from_dict, verify_gait
from instances.instance import Instance
from lower_bounds.gait import gait_lower_bound

#: Rule settings of the study, by name.
SETTINGS: dict[str, BilleRules] = {
    "default": BilleRules(),
    "front": BilleRules(reach="front"),
    "no-assist": BilleRules(assist=False),
}
#: Converted abstract algorithms, the gait planner, gait-aware CH2C.
ALGORITHMS = ("ch2c", "glc", "mwpm", "planner", "ch2c-gait")
#: The gait-aware ones (run through ``solve_bille`` per setting).
GAIT_AWARE = {"planner": ("glc", {}),
              "ch2c-gait": ("ch2c", {"gait_aware": True})}
LABELS = {"ch2c": "CH2C", "glc": "GLC", "mwpm": "MWPMexpand",
          "planner": "gait planner", "ch2c-gait": "gait-aware CH2C"}
COLORS = {"ch2c": "#2e86de", "glc": "#e67e22", "mwpm": "#27ae60",
          "planner": "#c0392b", "ch2c-gait": "#8e44ad"}
#: Seconds for each abstract run that is converted.
ABSTRACT_LIMIT = 10.0


def _replay(inst: Instance, row: dict, pose, prims, rules: BilleRules,
            abstract: float | None, bound: float) -> None:
    v = verify_gait(inst, pose.back, pose.front, prims, rules)
    if not v.ok:
        raise RuntimeError(f"{inst.name} {row['alg']} {row['setting']}: "
                           f"gait replay failed at {v.index}: {v.reason}")
    row.update(ok=True, primitives=v.counters["primitives"],
               assists=v.assists, hard=v.hard_locations,
               gait=v.gait_makespan, abstract=abstract, bound=bound)


def run_instance(inst: Instance, set_name: str, index: int,
                 settings: dict[str, BilleRules] | None = None,
                 algorithms: Sequence[str] = ALGORITHMS,
                 planner_budget: float | None = None) -> list[dict]:
    """One row per (setting, algorithm) for ``inst`` (module docstring)."""
    from solvers.bille_solve import solve_bille
    from solvers.registry import solve

    settings = SETTINGS if settings is None else settings
    rows: list[dict] = []
    base = {"set": set_name, "index": index, "instance": inst.name,
            "n": inst.n}
    bounds = {k: gait_lower_bound(inst, r) for k, r in settings.items()}
    for alg in algorithms:
        if alg in GAIT_AWARE:
            continue
        t = time.perf_counter()
        why = None
        try:
            res = solve(inst, alg, time_limit=ABSTRACT_LIMIT)
        except Exception as e:  # a crash is a row, not a lost table
            res, why = None, f"error {type(e).__name__}"
        dt = time.perf_counter() - t
        for name, rules in settings.items():
            row = dict(base, setting=name, alg=alg, ok=False, s=dt)
            rows.append(row)
            if res is None or res.schedule is None:
                row["why"] = why or f"abstract {res.status}"
                continue
            t = time.perf_counter()
            c = convert(inst, res.schedule, rules)
            row["s"] = dt + time.perf_counter() - t
            if not c.ok:
                row["why"] = f"convert {c.rule}"
                continue
            _replay(inst, row, c.start, c.primitives, rules,
                    len(res.schedule), bounds[name])
    for alg in (a for a in algorithms if a in GAIT_AWARE):
        solver, extra = GAIT_AWARE[alg]
        for name, rules in settings.items():
            row = dict(base, setting=name, alg=alg, ok=False)
            rows.append(row)
            t = time.perf_counter()
            res = solve_bille(inst, solver, rules=rules,
                              time_limit=planner_budget, **extra)
            row["s"] = time.perf_counter() - t
            if res.schedule is None:
                row["why"] = str(res.meta.get("reason", res.status))[:60]
                continue
            pose, prims = from_dict(res.meta["bille"])
            if alg == "planner":
                row["planner_won"] = res.meta.get("planner")
            else:
                row["handover"] = res.meta.get("handover")
            _replay(inst, row, pose, prims, rules,
                    res.meta.get("abstract_cost"), bounds[name])
    return rows


def _key(r: dict) -> tuple:
    return (r["set"], r["index"], r["setting"], r["alg"])


def read_rows(path: str | Path) -> list[dict]:
    """The rows of a study file (a torn last line is ignored)."""
    p = Path(path)
    if not p.exists():
        return []
    out = []
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def study(sets: dict[str, Sequence[Instance]], out: str | Path, *,
          settings: dict[str, BilleRules] | None = None,
          algorithms: Sequence[str] = ALGORITHMS,
          planner_budget: float | None = None,
          progress: bool = False) -> list[dict]:
    """Run :func:`run_instance` on every instance of ``sets``, appending
    rows to ``out`` (JSON Lines; instances already complete there are
    skipped), and return the rows of these instances."""
    settings = SETTINGS if settings is None else settings
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    have = {_key(r): r for r in read_rows(out)}
    # index-major across sets, so a partial run stays balanced
    todo = sorted(((s, i, inst) for s, insts in sets.items()
                   for i, inst in enumerate(insts)),
                  key=lambda x: (x[1], list(sets).index(x[0])))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="bille", unit="inst")
    rows = []
    for s, i, inst in todo:
        want = [(s, i, st, a) for st in settings for a in algorithms]
        if all(k in have for k in want):
            rows += [have[k] for k in want]
        else:
            new = run_instance(inst, s, i, settings, algorithms,
                               planner_budget)
            with out.open("a", encoding="utf-8") as f:
                for r in new:
                    f.write(json.dumps(r) + "\n")
            rows += new
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    return rows


def rebound(rows: Iterable[dict], sets: dict[str, Sequence[Instance]],
            settings: dict[str, BilleRules] | None = None) -> None:
    """Recompute the ``bound`` of solved rows in place (after a bound
    changes, without re-running the algorithms)."""
    settings = SETTINGS if settings is None else settings
    cache: dict[tuple, float] = {}
    for r in rows:
        if not r.get("ok"):
            continue
        k = (r["set"], r["index"], r["setting"])
        if k not in cache:
            cache[k] = gait_lower_bound(sets[r["set"]][r["index"]],
                                        settings[r["setting"]])
        r["bound"] = cache[k]


def _mean(xs: Sequence[float]) -> float:
    return statistics.fmean(xs) if xs else float("nan")


def table(rows: Sequence[dict]) -> list[dict]:
    """Aggregates per (setting, algorithm), in first-seen order."""
    out = []
    settings = list(dict.fromkeys(r["setting"] for r in rows))
    algs = list(dict.fromkeys(r["alg"] for r in rows))
    for s in settings:
        for a in algs:
            sel = [r for r in rows if r["setting"] == s and r["alg"] == a]
            if not sel:
                continue
            ok = [r for r in sel if r["ok"]]
            out.append({
                "setting": s, "alg": a, "runs": len(sel), "solved": len(ok),
                "primitives": _mean([r["primitives"] for r in ok]),
                "assists": _mean([r["assists"] for r in ok]),
                "hard": _mean([r["hard"] for r in ok]),
                "gait_over_abstract": _mean(
                    [r["gait"] / r["abstract"] for r in ok
                     if r.get("abstract")]),
                "gait_over_bound": _mean(
                    [r["gait"] / r["bound"] for r in ok if r.get("bound")]),
                "s_per_instance": _mean([r["s"] for r in sel]),
                "s_max": max(r["s"] for r in sel),
                "planner_won": sum(r.get("planner_won") == "bille_plan"
                                   for r in ok),
                "handovers": sum(r.get("handover") is not None for r in ok),
            })
    return out


def text_table(rows: Sequence[dict]) -> str:
    """:func:`table` as fixed-width text (for the benchmark)."""
    lines = [f"{'setting':10} {'algorithm':9} {'solved':>8} {'prims':>8} "
             f"{'assists':>7} {'hard':>6} {'gait/abs':>8} {'gait/LB':>7} "
             f"{'s/inst':>6} {'s max':>6}"]
    for t in table(rows):
        lines.append(
            f"{t['setting']:10} {t['alg']:9} {t['solved']:3}/{t['runs']:<4}"
            f" {t['primitives']:8.1f} {t['assists']:7.2f} {t['hard']:6.1f}"
            f" {t['gait_over_abstract']:8.3f} {t['gait_over_bound']:7.2f}"
            f" {t['s_per_instance']:6.2f} {t['s_max']:6.2f}")
    return "\n".join(lines)


def fig_assists_vs_n(rows: Sequence[dict], path: str | Path,
                     settings: Sequence[str] = ("default", "front")) -> None:
    """Assists per schedule against ``n``, one panel per setting with
    assists (points per instance, a line through the means per n bin)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    settings = [s for s in settings if any(r["setting"] == s for r in rows)]
    fig, axes = plt.subplots(1, max(1, len(settings)), squeeze=False,
                             figsize=(5.2 * max(1, len(settings)), 4.0))
    for ax, s in zip(axes[0], settings, strict=False):
        for a in ALGORITHMS:
            ok = [r for r in rows if r["setting"] == s and r["alg"] == a
                  and r["ok"]]
            if not ok:
                continue
            n = np.array([r["n"] for r in ok], float)
            y = np.array([r["assists"] for r in ok], float)
            ax.scatter(n, y, s=8, alpha=0.35, color=COLORS[a])
            edges = np.linspace(n.min(), n.max() + 1, 6)
            mid, mean = [], []
            for lo, hi in itertools.pairwise(edges):
                m = (n >= lo) & (n < hi)
                if m.any():
                    mid.append(n[m].mean())
                    mean.append(y[m].mean())
            ax.plot(mid, mean, "o-", color=COLORS[a], label=LABELS[a])
        ax.set_xlabel("n (tiles)")
        ax.set_ylabel("assists per schedule")
        ax.set_title(f"Bill-E, {s} rules")
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _f(x: float, spec: str) -> str:
    return "–" if x != x else format(x, spec)


def summary_section(rows: Sequence[dict], *, per_set: int,
                    planner_budget: float | None) -> str:
    """The Markdown section of ``summary.md``."""
    from solvers.bille_solve import DEFAULT_BUDGET

    sets = list(dict.fromkeys(r["set"] for r in rows))
    budget = DEFAULT_BUDGET if planner_budget is None else planner_budget
    lines = ["", "## Bill-E: primitives and manual assists on the robot", "",
             f"First {per_set} instances of {', '.join(sets)}; settings "
             "`default` (reach sides, assists at weight 10), `front` "
             "(`--reach front`), `no-assist` (`--no-assist`). CH2C, GLC, "
             f"MWPMexpand: abstract schedule ({ABSTRACT_LIMIT:g} s) "
             "converted exactly; gait planner: `solve -a glc --robot bille`"
             f" ({budget:g} s budget; `won` = instances where the planner's "
             "own plan beat converted GLC); gait-aware CH2C: CH2C variants "
             "chosen by gait cost, hard tail handed to the gait planner "
             "(same budget; `won` = hand-overs kept). Means over solved "
             "instances; "
             "gait = primitives + 10 × assists; gait ÷ abstract against "
             "the same trips' abstract unit makespan; LB = the gait lower "
             "bound. Figure: `bille_assists.png`.", "",
             "| setting | algorithm | solved | primitives | assists | hard "
             "| gait ÷ abstract | gait ÷ LB | s per instance (max) | won |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for t in table(rows):
        won = (str(t["planner_won"]) if t["alg"] == "planner" else
               str(t["handovers"]) if t["alg"] == "ch2c-gait" else "")
        lines.append(
            f"| {t['setting']} | {LABELS.get(t['alg'], t['alg'])} | "
            f"{t['solved']}/{t['runs']} | {_f(t['primitives'], '.1f')} | "
            f"{_f(t['assists'], '.2f')} | {_f(t['hard'], '.1f')} | "
            f"{_f(t['gait_over_abstract'], '.3f')} | "
            f"{_f(t['gait_over_bound'], '.2f')} | "
            f"{t['s_per_instance']:.2f} ({t['s_max']:.1f}) | {won} |")
    return "\n".join(lines) + "\n"


def reproduce_bille(sets: dict[str, Sequence[Instance]], out_dir: str | Path,
                    *, per_set: int, planner_budget: float | None = None,
                    progress: bool = False) -> str:
    """The hook of ``tilemover reproduce``: the study on the first
    ``per_set`` instances of each set (rows in ``bille.jsonl``), the
    figure ``bille_assists.png``; returns the summary section."""
    out = Path(out_dir)
    sub = {k: list(v)[:per_set] for k, v in sets.items()}
    rows = study(sub, out / "bille.jsonl", planner_budget=planner_budget,
                 progress=progress)
    fig_assists_vs_n(rows, out / "bille_assists.png")
    return summary_section(rows, per_set=per_set,
                           planner_budget=planner_budget)
