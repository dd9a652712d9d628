"""Best-known schedules for the bundled sets (issue 13, item 3).

Like the best-known-solution tables of CVRPLIB or CG:SHOP: for the first
instances of each bundled set, the cheapest *verified* schedule found so
far, the best proven lower bound and the certified ratio cost ÷ bound.

One file per set, ``<dir>/<set>.jsonl.gz``, one line per instance in
index order. Every line is a schedule object of MODEL.md §3 (``instance``,
``algorithm``, ``robot``, ``operations``, ``status``, ``cost``,
``lower_bound``, ``runtime_s``, ``meta``), so that an extracted line is a
schedule file for ``tilemover verify``; it adds ``set``, ``index``, ``n``
and ``best_known``:

* ``cost`` (unit cost model), ``bound`` and ``bound_name`` (the largest of
  :func:`lower_bounds.all_bounds`, or ``exact`` when the portfolio's exact
  A* proved the cost optimal), ``bounds`` (all values), ``ratio`` =
  cost ÷ bound;
* ``found_by``: algorithm, time limit, seed and date of the run whose
  schedule is stored;
* ``paper``: the cheapest cost of each paper algorithm (CH2C, GLC,
  MWPMexpand) seen — the portfolio's own phase-1 runs (default options)
  and, when given, rows of a reproduction results file;
  ``paper_best`` the cheapest of them;
* ``runs``: every run made on the instance (algorithm, time limit, seed,
  cost, wall seconds, date), so a rerun with the same settings is skipped.

:func:`update` is resumable and monotone: a new schedule replaces the
stored one only when it is strictly cheaper, bounds only when larger; the
file is rewritten (atomically) after every instance. Every schedule is
replayed by the independent verifier (:func:`instances.verify.verify`)
before it is written, and the stored ones are replayed again on load.
"""

from __future__ import annotations

import datetime as _dt
import functools
import gzip
import io
import json
import os
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from instances.cost import CostModel
from instances.instance import Instance
from instances.io import (
    instance_to_json,
    json_safe,
    schedule_from_dict,
    write_atomic,
)
from instances.result import Status
from instances.schedule import Schedule
from instances.verify import verify

SETS = ("boxy", "snakey", "overlapping", "bisector")
PAPER = ("ch2c", "glc", "mwpm")
DEFAULT_DIR = Path("docs") / "best_known"
_EPS = 1e-9


@functools.lru_cache(maxsize=8)
def _bundled(set_name: str) -> tuple[Instance, ...]:
    from instances.generators import load_bundled

    return tuple(load_bundled(set_name))


def set_path(directory: str | os.PathLike, set_name: str) -> Path:
    return Path(directory) / f"{set_name}.jsonl.gz"


# ------------------------------------------------------------ file I/O
def read_entries(path: str | os.PathLike) -> dict[int, dict[str, Any]]:
    """The entries of one set file by index ({} when it does not exist)."""
    p = Path(path)
    if not p.exists():
        return {}
    out: dict[int, dict[str, Any]] = {}
    with gzip.open(p, "rt", encoding="utf-8") as f:
        for k, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                d = json.loads(line)
            except json.JSONDecodeError as e:
                raise ValueError(f"{p}:{k}: not JSON ({e.msg})") from None
            if not isinstance(d, dict) or not isinstance(d.get("index"),
                                                         int):
                raise ValueError(f"{p}:{k}: not a best-known entry")
            out[d["index"]] = d
    return out


def write_entries(path: str | os.PathLike,
                  entries: dict[int, dict[str, Any]]) -> None:
    """Write entries in index order, gzip with a fixed mtime (the bytes
    depend on the content only), atomically."""
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buf, mtime=0,
                       compresslevel=9) as g:
        for i in sorted(entries):
            g.write((_entry_line(entries[i]) + "\n").encode("utf-8"))
    write_atomic(path, buf.getvalue())


def _entry_line(d: dict[str, Any]) -> str:
    d = json_safe(d)
    ops = d.pop("operations")
    body = json.dumps(d, allow_nan=False, separators=(",", ":"))
    return (body[:-1] + ',"operations":'
            + json.dumps(ops, separators=(",", ":")) + "}")


def entry_schedule(entry: dict[str, Any]) -> Schedule:
    sched, _ = schedule_from_dict(entry, f"best-known {entry.get('instance')}")
    return sched


def schedule_file_text(entry: dict[str, Any]) -> str:
    """The entry as a MODEL.md schedule file (the entry itself: it is a
    schedule object with extra keys)."""
    return _entry_line(entry) + "\n"


# ------------------------------------------------------------ helpers
def _now_iso() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _verified_cost(instance: Instance, sched: Schedule,
                   cost: CostModel) -> tuple[float, dict[str, int]] | None:
    v = verify(instance, sched, cost)
    if not v.ok:
        return None
    return float(v.cost), dict(v.counters)


def paper_costs_from_rows(path: str | os.PathLike, set_name: str
                          ) -> dict[int, dict[str, float]]:
    """Cheapest verified unit cost per paper algorithm and index, from a
    results file of ``tilemover run``/``reproduce`` (.jsonl or .jsonl.gz)."""
    from experiments.runner import read_rows

    out: dict[int, dict[str, float]] = {}
    for r in read_rows(path):
        if (r.get("set") != set_name or r.get("algorithm") not in PAPER
                or r.get("cost_model", "unit") != "unit"
                or not r.get("verified") or r.get("cost") is None
                or not isinstance(r.get("index"), int)):
            continue
        d = out.setdefault(r["index"], {})
        a = r["algorithm"]
        d[a] = min(d.get(a, float("inf")), float(r["cost"]))
    return out


def _bounds(instance: Instance, cost: CostModel,
            time_limit: float) -> dict[str, float]:
    from lower_bounds import all_bounds

    try:
        return all_bounds(instance, None, cost, time_limit=time_limit)
    except Exception as e:  # a broken bound must not stop the table
        print(f"best-known: bounds failed on {instance.name}: {e}",
              file=sys.stderr)
        return {}


# ------------------------------------------------------------ one instance
def improve_entry(instance: Instance, set_name: str, index: int,
                  old: dict[str, Any] | None, *, algorithm: str = "portfolio",
                  time_limit: float = 10.0, seed: int = 0,
                  bound_time: float = 5.0,
                  paper_rows: dict[str, float] | None = None,
                  params: dict[str, Any] | None = None
                  ) -> dict[str, Any]:
    """Run ``algorithm`` once on ``instance`` and merge the result with
    the stored entry ``old``: the cheaper verified schedule wins (ties
    keep ``old``), bounds and paper costs are merged by max/min."""
    from solvers.registry import solve

    cost = CostModel.unit()
    t0 = time.perf_counter()
    res = solve(instance, algorithm, cost=cost, time_limit=time_limit,
                seed=seed, **(params or {}))
    t_alg = time.perf_counter() - t0
    cand = None
    if res.schedule is not None:
        cand = _verified_cost(instance, res.schedule, cost)  # re-check
    run = {"algorithm": algorithm, "time_limit": time_limit, "seed": seed,
           "params": params or {}, "status": str(res.status),
           "cost": None if cand is None else cand[0],
           "wall_s": round(t_alg, 2), "at": _now_iso()}

    # the stored schedule, replayed again (a file edited by hand or an
    # older model must not survive unverified)
    best: dict[str, Any] | None = None
    if old is not None:
        try:
            oc = _verified_cost(instance, entry_schedule(old), cost)
        except ValueError:
            oc = None
        if oc is None:
            print(f"best-known: stored schedule of {instance.name} fails "
                  f"the verifier; dropped", file=sys.stderr)
        else:
            best = old
    runs = list(old.get("best_known", {}).get("runs", [])) if old else []
    runs.append(run)

    # paper costs: stored ∪ portfolio's phase 1 ∪ results rows
    paper: dict[str, float] = dict(old["best_known"].get("paper", {})
                                   if old else {})
    seen = [(r["algorithm"], r["cost"]) for r in res.meta.get("paper", [])
            if isinstance(r, dict) and not r.get("variant")
            and r.get("algorithm") in PAPER and r.get("cost") is not None
            and r.get("status") in ("feasible", "optimal")]
    if algorithm in PAPER and cand is not None:
        seen.append((algorithm, cand[0]))
    seen += list((paper_rows or {}).items())
    for a, c in seen:
        paper[a] = min(paper.get(a, float("inf")), float(c))

    # bounds: stored ∪ new (each by name, max)
    bounds: dict[str, float] = dict(old["best_known"].get("bounds", {})
                                    if old else {})
    for k, v in _bounds(instance, cost, bound_time).items():
        bounds[k] = max(bounds.get(k, 0.0), float(v))
    if (cand is not None and res.status == Status.OPTIMAL
            and res.lower_bound is not None
            and abs(res.lower_bound - cand[0]) <= _EPS):
        bounds["exact"] = cand[0]  # proved by the algorithm's exact search

    new_wins = cand is not None and (
        best is None or cand[0] < best["best_known"]["cost"] - _EPS)
    if new_wins:
        assert cand is not None and res.schedule is not None
        c, counters = cand
        sched = res.schedule
        found = {k: run[k] for k in ("algorithm", "time_limit", "seed",
                                     "params", "at")}
        meta = {k: res.meta[k] for k in ("paper_best", "start_cost",
                                         "phase1_s", "rounds",
                                         "neighbourhoods", "time_s",
                                         "exact")
                if k in res.meta}
        runtime = res.runtime_s
    elif best is not None:
        sched = entry_schedule(best)
        c = float(best["best_known"]["cost"])
        counters = None
        found = best["best_known"]["found_by"]
        meta = best.get("meta", {})
        runtime = best.get("runtime_s", 0.0)
    else:
        raise RuntimeError(f"{algorithm} found no schedule for "
                           f"{instance.name} ({res.meta.get('reason')})")
    if counters is None:
        v = _verified_cost(instance, sched, cost)
        assert v is not None
        counters = v[1]
    # a "bound" above a verified cost is a bug in that bound: drop it
    bad = {k: v for k, v in bounds.items() if v > c + _EPS}
    for k in bad:
        print(f"best-known: bound {k}={bad[k]} above the verified cost "
              f"{c} of {instance.name}; dropped", file=sys.stderr)
        del bounds[k]
    bound_name = max(bounds, key=lambda k: bounds[k]) if bounds else None
    bound = bounds[bound_name] if bound_name else None
    paper_best = min(paper.values()) if paper else None
    status = ("optimal" if bound is not None and abs(bound - c) <= _EPS
              else "feasible")
    return {
        "instance": instance.name, "algorithm": found["algorithm"],
        "robot": list(sched.robot), "status": status,
        "cost": {k: counters[k] for k in ("move_empty", "move_loaded",
                                          "pickup", "dropoff", "makespan")},
        "weighted_cost": c, "lower_bound": bound, "runtime_s": runtime,
        "params": {"time_limit": found["time_limit"], "seed": found["seed"],
                   **(found.get("params") or {})},
        "meta": meta,
        "set": set_name, "index": index, "n": instance.n,
        "best_known": {
            "cost": c, "cost_model": "unit", "bound": bound,
            "bound_name": bound_name, "bounds": bounds,
            "ratio": (c / bound if bound else None),
            "found_by": found, "paper": paper, "paper_best": paper_best,
            "vs_paper_best": (c / paper_best if paper_best else None),
            "runs": runs},
        "operations": [list(o) for o in sched.operations],
    }


def _done(entry: dict[str, Any] | None, algorithm: str, time_limit: float,
          seed: int, params: dict[str, Any]) -> bool:
    if entry is None:
        return False
    return any(r.get("algorithm") == algorithm
               and r.get("time_limit") == time_limit
               and r.get("seed") == seed and (r.get("params") or {}) == params
               for r in entry.get("best_known", {}).get("runs", []))


# ------------------------------------------------------------ many
def _warm_up(algorithm: str, seed: int, params: dict[str, Any]) -> None:
    """One short untimed run on a small bundled instance: the compiled
    kernels (numba, a few seconds on a fresh machine) are built before the
    first timed run, so a cold start does not eat its time limit."""
    from solvers.registry import solve

    inst = min(_bundled("bisector")[:10], key=lambda x: x.n)
    solve(inst, algorithm, time_limit=2.0, seed=seed, **params)


def update(sets: Sequence[str] = SETS, *, first: int = 100,
           indices: Iterable[int] | None = None,
           directory: str | os.PathLike = DEFAULT_DIR,
           algorithm: str = "portfolio", time_limit: float = 10.0,
           seed: int = 0, bound_time: float = 5.0,
           params: dict[str, Any] | None = None,
           paper_rows: str | os.PathLike | None = None,
           force: bool = False, stop_at: float | None = None,
           progress: bool = True) -> int:
    """Run ``algorithm`` on the first ``first`` instances (or ``indices``)
    of every set, index by index across the sets (so an interrupted run
    leaves every set equally far), skipping instances that already have a
    run with these settings (unless ``force``). ``stop_at`` is a Unix time
    after which no new instance is started. Returns the number of runs."""
    params = dict(params or {})
    insts = {s: _bundled(s) for s in sets}
    entries = {s: read_entries(set_path(directory, s)) for s in sets}
    rows = {s: (paper_costs_from_rows(paper_rows, s) if paper_rows else {})
            for s in sets}
    idx = list(indices) if indices is not None else list(range(first))
    count = 0
    warm = False
    for i in idx:
        for s in sets:
            if not 0 <= i < len(insts[s]):
                raise ValueError(f"set {s} has no index {i}")
            old = entries[s].get(i)
            if not force and _done(old, algorithm, time_limit, seed, params):
                continue
            if stop_at is not None and time.time() >= stop_at:
                if progress:
                    print("best-known: stop time reached", file=sys.stderr)
                return count
            if not warm:  # compile the kernels outside the first timed run
                _warm_up(algorithm, seed, params)
                warm = True
            t = time.perf_counter()
            try:
                e = improve_entry(insts[s][i], s, i, old,
                                  algorithm=algorithm,
                                  time_limit=time_limit, seed=seed,
                                  bound_time=bound_time,
                                  paper_rows=rows[s].get(i), params=params)
            except RuntimeError as err:  # no schedule at all: next one
                print(f"best-known: {s}[{i}]: {err}", file=sys.stderr,
                      flush=True)
                continue
            entries[s][i] = e
            write_entries(set_path(directory, s), entries[s])
            count += 1
            if progress:
                bk = e["best_known"]
                r = bk["ratio"]
                vp = bk["vs_paper_best"]
                print(f"{s}[{i}] n={e['n']} cost={bk['cost']:g} "
                      f"bound={bk['bound']} ({bk['bound_name']}) "
                      f"ratio={'-' if r is None else f'{r:.3f}'} "
                      f"vs_paper={'-' if vp is None else f'{vp:.3f}'} "
                      f"{time.perf_counter() - t:.1f}s", file=sys.stderr,
                      flush=True)
    return count


# ------------------------------------------------------------ extract
def extract(set_name: str, index: int, out_dir: str | os.PathLike, *,
            directory: str | os.PathLike = DEFAULT_DIR) -> tuple[Path, Path]:
    """Write ``<name>.instance.json`` (from the bundled set) and
    ``<name>.schedule.json`` (the stored entry) into ``out_dir``; returns
    both paths. ``tilemover verify`` takes them as they are."""
    entries = read_entries(set_path(directory, set_name))
    if not entries:
        raise ValueError(f"no best-known file for set {set_name!r} in "
                         f"{directory}")
    if index not in entries:
        raise ValueError(f"set {set_name!r} has no best-known entry "
                         f"{index} (have {min(entries)}..{max(entries)})")
    e = entries[index]
    inst = _bundled(set_name)[index]
    if inst.name != e["instance"]:
        raise ValueError(f"bundled instance {inst.name} is not the "
                         f"entry's {e['instance']}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ip = out / f"{inst.name}.instance.json"
    sp = out / f"{inst.name}.schedule.json"
    ip.write_text(instance_to_json(inst) + "\n", encoding="utf-8")
    sp.write_text(schedule_file_text(e), encoding="utf-8")
    return ip, sp


# ------------------------------------------------------------ table
def _mean(xs: list[float]) -> float | None:
    return sum(xs) / len(xs) if xs else None


def _fmt(x: float | None, nd: int = 3) -> str:
    return "–" if x is None else f"{x:.{nd}f}"


def _num(x: float | None) -> str:
    return "–" if x is None else f"{x:g}"


def summary(directory: str | os.PathLike = DEFAULT_DIR,
            sets: Sequence[str] = SETS) -> list[dict[str, Any]]:
    """Per set: count, mean and worst cost ÷ cheapest paper algorithm,
    mean and worst cost ÷ bound, time limits used, mean wall seconds of
    the stored runs."""
    out = []
    for s in sets:
        es = list(read_entries(set_path(directory, s)).values())
        if not es:
            continue
        bk = [e["best_known"] for e in es]
        runs = [r for b in bk for r in b["runs"]]
        out.append({
            "set": s, "count": len(es),
            "vs_paper": _mean([b["vs_paper_best"] for b in bk
                               if b["vs_paper_best"] is not None]),
            "vs_paper_max": max((b["vs_paper_best"] for b in bk
                                 if b["vs_paper_best"] is not None),
                                default=None),
            "ratio": _mean([b["ratio"] for b in bk
                            if b["ratio"] is not None]),
            "ratio_max": max((b["ratio"] for b in bk
                              if b["ratio"] is not None), default=None),
            "optimal": sum(e["status"] == "optimal" for e in es),
            "time_limits": sorted({b["found_by"]["time_limit"] for b in bk}),
            "runs_time_limits": sorted({r["time_limit"] for r in runs}),
            "wall_s": _mean([r["wall_s"] for r in runs]),
        })
    return out


def table_markdown(directory: str | os.PathLike = DEFAULT_DIR,
                   sets: Sequence[str] = SETS) -> str:
    """The per-set summary and the per-instance table (markdown)."""
    lines = ["# Best-known schedules", "",
             "Generated by `tilemover best-known table` from "
             "`docs/best_known/<set>.jsonl.gz` (unit cost model). "
             "*vs paper* = best cost ÷ cheapest of CH2C, GLC, MWPMexpand; "
             "*ratio* = best cost ÷ best proven lower bound (certified); "
             "*limit* = the time limit (s) of the run that found the "
             "stored schedule.", "",
             "| set | instances | mean vs paper | max vs paper | "
             "mean ratio | max ratio | optimal | limits (s) | mean s/run |",
             "|---|---:|---:|---:|---:|---:|---:|---|---:|"]
    for r in summary(directory, sets):
        lines.append(
            f"| {r['set']} | {r['count']} | {_fmt(r['vs_paper'])} | "
            f"{_fmt(r['vs_paper_max'])} | "
            f"{_fmt(r['ratio'])} | {_fmt(r['ratio_max'])} | "
            f"{r['optimal']} | "
            f"{', '.join(f'{t:g}' for t in r['runs_time_limits'])} | "
            f"{_fmt(r['wall_s'], 1)} |")
    lines += ["", "| set | index | instance | n | best cost | best bound | "
              "bound | ratio | paper best | vs paper | found by | limit |",
              "|---|---:|---|---:|---:|---:|---|---:|---:|---:|---|---:|"]
    for s in sets:
        for i, e in sorted(read_entries(set_path(directory, s)).items()):
            b = e["best_known"]
            f = b["found_by"]
            lines.append(
                f"| {s} | {i} | {e['instance']} | {e['n']} | "
                f"{b['cost']:g} | {_num(b['bound'])} | "
                f"{b['bound_name'] or '–'} | {_fmt(b['ratio'])} | "
                f"{_num(b['paper_best'])} | "
                f"{_fmt(b['vs_paper_best'])} | {f['algorithm']} | "
                f"{f['time_limit']:g} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    # python -m experiments.best_known  (the default run; see the CLI)
    update()
