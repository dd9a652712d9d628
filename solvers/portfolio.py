"""Portfolio: the paper's three algorithms, then local search on the
cheapest schedule until the time limit.

Phase 1 runs CH2C (default options), MWPMexpand (GLC fallback) and GLC
(MWPMexpand first when the boxes overlap), then, unless the bounding
boxes overlap, the convoy planner (:mod:`solvers.convoy`, the cheapest
of ``convoy_restarts`` seeded plans: tiles crawl three at a time, which
the local moves cannot build from the paper's long trips; it becomes the
incumbent only when ``convoy_margin`` cheaper than every other run), then
— while less than ``variant_share`` of the limit is spent — CH2C with
``bisector="best"`` and every base row (both strategies). Every schedule
is replayed by :func:`instances.verify.verify`; the cheapest valid one
is the incumbent, so the result never costs more than the best of the
three paper algorithms whenever they finish within the limit.

Phase 2 improves the incumbent with the neighbourhoods of
:mod:`solvers.neighbourhoods` (compaction, relay merging, re-assignment,
re-sequencing, trip splitting, destroy-and-repair with GLC/MWPMexpand/CH2C
on windows) and the exact-A* windows of :func:`solvers.lns.improve`,
picked at random (seeded) so that each one's share of the time follows
its recent gain per second.
Every accepted change is verified (segment replay); the final schedule is
replayed whole and, should that ever fail, the last fully verified
schedule is returned.

Reproducibility: the search depends on ``seed`` only, but with a wall
clock limit the number of rounds depends on the machine; ``max_rounds``
(with a generous limit) makes runs identical.
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from typing import Any

from instances.cost import CostModel
from instances.generators import separation_case
from instances.instance import Instance
from instances.result import Result, Status
from instances.schedule import Schedule
from instances.verify import verify
from solvers import neighbourhoods as nb
from solvers.lns import improve

_EPS = 1e-9
NEIGHBOURHOODS = ("compact", "relay", "reassign", "resequence", "split",
                  "repair", "windows")
_BASES = ("target-top", "mid", "start-bottom")


def _paper_runs(instance: Instance, cost: CostModel, deadline: float,
                t0: float, limit: float, variant_share: float,
                run_share: float, now: Callable[[], float],
                convoy_restarts: int = 4, convoy_margin: float = 0.05
                ) -> tuple[list[dict[str, Any]], Schedule | None, float,
                           float]:
    """Phase 1: (per-run rows, best schedule, its cost, the longest
    verification in seconds). The first run (CH2C, or MWPMexpand when the
    boxes overlap) may use all the time left, every other at most
    ``run_share`` of the limit."""
    from heuristics.ch2c import ch2c
    from heuristics.glc import glc
    from heuristics.mwpm import mwpm
    from solvers.convoy import convoy

    core: list[tuple[str, Callable[..., Result], dict[str, Any]]] = [
        ("ch2c", ch2c, {}), ("mwpm", mwpm, {"fallback": "glc"}),
        ("glc", glc, {})]
    overlap = separation_case(instance) == "overlap"
    if overlap or instance.obstacles:
        # CH2C is the slow and costly one there (and fails on obstacles)
        core = core[1:] + core[:1]
    # Convoys only where the shapes are apart: on overlapping boxes a
    # convoy start is cheaper than the paper best but a poor start for the
    # local search (overlapping-0000 at 30 s: 641 from it, 347 without)
    own: list[tuple[str, Callable[..., Result], dict[str, Any]]] = (
        [("convoy", convoy, {"restarts": convoy_restarts})]
        if convoy_restarts > 0 and not overlap else [])
    variants = [("ch2c", ch2c, {"bisector": "best", "base": b,
                                "strategy": st})
                for st in ("one_by_one", "all_at_once") for b in _BASES]
    rows: list[dict[str, Any]] = []
    best: Schedule | None = None
    best_cost = float("inf")
    conv: Schedule | None = None
    conv_cost = float("inf")
    t_verify = 0.0
    for k, (name, fn, prm) in enumerate(core + own + variants):
        is_variant = k >= len(core)  # not one of the paper's defaults
        left = deadline - 3.0 * t_verify - now()  # keep the final replays
        if left <= 0 or (k >= len(core) + len(own)
                         and now() - t0 >= variant_share * limit):
            rows.append({"algorithm": name, **prm, "variant": is_variant,
                         "status": "skipped"})
            continue
        if k > 0:
            left = min(left, run_share * limit)
        s = now()
        try:
            res = fn(instance, cost=cost, time_limit=left, **prm)
        except Exception as e:  # a broken planner must not stop the rest
            rows.append({"algorithm": name, **prm, "variant": is_variant,
                         "status": "error", "reason": str(e)})
            continue
        row = {"algorithm": name, **prm, "variant": is_variant,
               "status": res.status.value,
               "time_s": round(now() - s, 3), "cost": None}
        if res.schedule is not None:
            t_v = now()
            v = verify(instance, res.schedule, cost)
            t_verify = max(t_verify, now() - t_v)
            if v.ok:
                row["cost"] = v.cost
                if name == "convoy":  # compared with the rest at the end
                    conv, conv_cost = res.schedule.trimmed(), v.cost
                elif v.cost < best_cost - _EPS:
                    best, best_cost = res.schedule.trimmed(), v.cost
            else:
                row["status"] = "invalid"
        rows.append(row)
    # A convoy plan is a rigid start for the local search (its crawls
    # cannot be taken apart one trip at a time): it becomes the incumbent
    # only when clearly cheaper than every other run, or the only one.
    if conv is not None and (best is None or conv_cost
                             < (1.0 - convoy_margin) * best_cost - _EPS):
        best, best_cost = conv, conv_cost
    return rows, best, best_cost, t_verify


def _repair_planners(with_convoy: bool = False
                     ) -> dict[str, Callable[..., Result]]:
    from heuristics.ch2c import ch2c
    from heuristics.glc import glc
    from heuristics.mwpm import mwpm
    from solvers.convoy import convoy

    def mw(inst: Instance, **kw: Any) -> Result:
        return mwpm(inst, fallback="glc", **kw)

    out = {"glc": glc, "mwpm": mw, "ch2c": ch2c}
    if with_convoy:
        out["convoy"] = convoy
    return out


def _windows(ts: nb.TripSchedule, rng: random.Random, deadline: float,
             now: Callable[[], float], slice_s: float) -> bool:
    """Exact-A* windows of :func:`solvers.lns.improve` for a time slice."""
    st = ts.stats.setdefault("windows", [0, 0])
    st[0] += 1
    before = ts.total()
    end = min(deadline, now() + slice_s)
    sched, _stats = improve(ts.inst, ts.schedule(), ts.cost, deadline=end,
                           seed=rng.randrange(1 << 30), window_time=0.5,
                           clock=now)
    v = verify(ts.inst, sched, ts.cost)
    if not v.ok or v.cost >= before - _EPS:
        return False
    ts.trips = nb.to_trips(sched)
    st[1] += 1
    ts.gain["windows"] = ts.gain.get("windows", 0.0) + before - v.cost
    return True


def _exact(instance: Instance, cost: CostModel, best: Schedule,
           best_cost: float, lb: float | None, time_limit: float,
           clock: str) -> tuple[Schedule, float, float | None, bool]:
    """Exact A* on the whole (small) instance from the incumbent: the
    better schedule, the better bound, and whether it proved optimality."""
    from solvers.astar import astar

    res = astar(instance, cost=cost, time_limit=time_limit, initial=best,
                use_glc=False, warm=0.0, clock=clock,
                root_bounds=lb is None, known_bound=lb)
    if res.lower_bound is not None:
        lb = max(lb or 0.0, res.lower_bound)
    if res.schedule is not None:
        v = verify(instance, res.schedule, cost)
        if v.ok and v.cost < best_cost - _EPS:
            best, best_cost = res.schedule.trimmed(), v.cost
    proved = res.status == Status.OPTIMAL and abs(
        best_cost - (res.lower_bound or -1.0)) <= _EPS
    return best, best_cost, lb, proved


#: Share of the time limit the expensive lower bounds may take.
BOUND_SHARE = 0.15


def _lower_bound(instance: Instance, cost: CostModel,
                 time_limit: float) -> float | None:
    """``best_lower_bound`` with its expensive bounds held to
    ``time_limit`` seconds (so a short run does not overrun)."""
    try:
        from lower_bounds import best_lower_bound

        return float(best_lower_bound(instance, None, cost,
                                      time_limit=max(0.0, time_limit)))
    except Exception:  # a broken bound must not stop the search
        return None


def portfolio(instance: Instance, *, cost: CostModel | None = None,
              time_limit: float | None = 10.0, seed: int = 0,
              clock: str = "wall", variant_share: float = 0.35,
              run_share: float = 0.3,
              neighbourhoods: tuple[str, ...] | str = NEIGHBOURHOODS,
              max_rounds: int | None = None, window_max_n: int = 400,
              exact_max_n: int = 12, exact_share: float = 0.3,
              threshold: float = 2.0, convoy_restarts: int = 4,
              convoy_margin: float = 0.05, repair_convoy: bool = False,
              **params: Any) -> Result:
    """The paper's algorithms, then local search (module docstring).

    Parameters
    ----------
    instance : Instance
        Obstacles are supported (CH2C is then skipped: it fails on them).
    cost : CostModel
        The objective of every comparison (unit by default).
    time_limit : float, optional
        Seconds in all (default 10); phase 1 may use all of it.
    seed : int
        Seeds the neighbourhood choices.
    clock : {"wall", "process"}
        Which clock ``time_limit`` counts.
    variant_share : float
        CH2C variants run only while less than this share of the limit is
        spent.
    run_share : float
        Time cap of every phase-1 run after the first (CH2C), as a share
        of the limit (on 1,000 tiles GLC needs about 5 s, MWPMexpand 2–4 s;
        a run that hits its cap is listed with status ``timeout``).
    neighbourhoods : tuple of str or comma-separated str
        A subset of :data:`NEIGHBOURHOODS` (for ablations).
    max_rounds : int, optional
        Stop after this many neighbourhood calls. Also makes the choice of
        neighbourhoods independent of measured times (each call counts as
        0.1 s), so that a seed gives identical runs when nothing stops on
        time (leave out ``windows``, whose A* calls do).
    window_max_n : int
        Exact-A* windows only up to this many tiles (their A* setup is
        slow on large configurations).
    exact_max_n, exact_share : int, float
        Up to ``exact_max_n`` tiles, exact A* on the whole instance (from
        the incumbent) first, for ``exact_share`` of the limit; a proof
        ends the run (``optimal``).
    convoy_restarts : int
        Seeded convoy plans tried in phase 1 (0: none; within
        ``run_share`` of the limit; not on overlapping boxes).
    convoy_margin : float
        The convoy plan starts the search only when it costs less than
        ``1 − convoy_margin`` times every other phase-1 schedule (its
        crawls are a rigid start: snake-separated-116 of
        ``bench_unseen.py``, convoy 0.97 of the paper best, ended at 0.944
        from it against 0.853 from the paper's start).
    repair_convoy : bool
        Let destroy-and-repair re-plan windows with the convoy planner
        too.
    threshold : float
        Threshold acceptance: a change may cost up to ``threshold`` × the
        mean of the cost model's four weights more than it saves, this
        slack falling linearly to 0 over the search (0: plain descent).
        The best schedule seen is returned.

    Returns
    -------
    Result
        ``feasible`` (``optimal`` when the cost meets the lower bound) with
        the best verified schedule; ``failed`` when no paper algorithm gave
        one. ``meta``: ``paper`` (per-run rows), ``paper_best``,
        ``start_cost``, per-neighbourhood ``tries``/``wins``/``gain``
        (``wins`` counts accepted changes, uphill ones under threshold
        acceptance included; ``gain`` is their net saving, so it can be
        negative), ``rounds``, ``certified_ratio`` (cost ÷ lower bound).
    """
    if params:
        raise ValueError(f"unknown portfolio parameter(s) {sorted(params)}")
    if clock not in ("wall", "process"):
        raise ValueError("clock must be 'wall' or 'process'")
    if isinstance(neighbourhoods, str):
        neighbourhoods = tuple(x for x in neighbourhoods.split(",") if x)
    bad = [x for x in neighbourhoods if x not in NEIGHBOURHOODS]
    if bad:
        raise ValueError(f"unknown neighbourhood(s) {bad}; choose from "
                         f"{', '.join(NEIGHBOURHOODS)}")
    cost = cost or CostModel.unit()
    limit = 10.0 if time_limit is None else float(time_limit)
    now = time.process_time if clock == "process" else time.perf_counter
    t0 = now()
    deadline = t0 + limit
    prm = {"time_limit": limit, "seed": seed, "clock": clock,
           "variant_share": variant_share, "run_share": run_share,
           "neighbourhoods": list(neighbourhoods), "max_rounds": max_rounds,
           "window_max_n": window_max_n, "exact_max_n": exact_max_n,
           "exact_share": exact_share, "threshold": threshold,
           "convoy_restarts": convoy_restarts,
           "convoy_margin": convoy_margin, "repair_convoy": repair_convoy}
    rows, best, best_cost, t_verify = _paper_runs(
        instance, cost, deadline, t0, limit, variant_share, run_share, now,
        convoy_restarts, convoy_margin)
    paper = [r["cost"] for r in rows
             if not r["variant"] and r.get("cost") is not None]
    meta: dict[str, Any] = {
        "paper": rows, "paper_best": min(paper) if paper else None,
        "start_cost": None if best is None else best_cost,
        "phase1_s": round(now() - t0, 3)}
    if best is None:
        meta["reason"] = "no paper algorithm returned a schedule"
        return Result("portfolio", instance.name, Status.FAILED, None,
                      params=prm, meta=meta)
    # Reserve time for the final replay (about one verification).
    reserve = 3.0 * t_verify  # our final replay and the registry's
    stop = deadline - reserve
    lb = (_lower_bound(instance, cost, min(BOUND_SHARE * limit,
                                           stop - now()))
          if now() < stop else None)
    if instance.n <= exact_max_n and now() < stop:
        best, best_cost, lb, proved = _exact(instance, cost, best, best_cost,
                                             lb, min(exact_share * limit,
                                                     stop - now()), clock)
        meta["exact"] = "optimal" if proved else "stopped"
        if proved:
            meta.update(certified_ratio=1.0, final_cost=best_cost,
                        vs_paper_best=(best_cost / meta["paper_best"]
                                       if meta["paper_best"] else None))
            return Result("portfolio", instance.name, Status.OPTIMAL, best,
                          lower_bound=lb, params=prm, meta=meta)
    ts = nb.TripSchedule(instance, best, cost)
    ts.stop, ts.now = stop, now
    rng = random.Random(seed)
    names = [x for x in neighbourhoods
             if x != "windows" or instance.n <= window_max_n]
    # Selection by gain per second: score = (G + g0) / (T + t0) with G,
    # T the (decaying) gain and seconds of a neighbourhood so far; g0, t0
    # are priors that keep every neighbourhood alive. A neighbourhood is
    # picked with odds score / (its mean seconds per call), so that each
    # one's share of the *time* follows its score (a 3 s window slice and
    # a 0.02 s resequence pass with equal odds would give the windows
    # 99 % of the time whatever they gain).
    g_sum = dict.fromkeys(names, 0.0)
    t_sum = dict.fromkeys(names, 0.0)
    calls = dict.fromkeys(names, 0)
    t_all = dict.fromkeys(names, 0.0)  # seconds as counted (see below)
    g0, t0_prior = 1e-3 * best_cost, 0.2
    rounds = 0
    spent: dict[str, float] = {}
    planners = _repair_planners(repair_convoy)
    verified, verified_cost = best, best_cost
    t_c = now()
    if "compact" in names and now() + reserve < stop:
        nb.compact(ts, rng)
    t_compact = now() - t_c  # about one whole-schedule segment move
    # Threshold acceptance: a change may cost up to ``slack`` more, the
    # slack falling linearly to 0 over the search (the last part is plain
    # descent); the best trips seen are kept, and the search returns to
    # them after a tenth of the search without a new best.
    slack0 = threshold * (cost.move_empty + cost.move_loaded + cost.pickup
                          + cost.dropoff) / 4.0
    p2_t0, p2_span = now(), max(stop - now(), 1e-9)
    best_total, snap = ts.total(), list(ts.trips)
    start_total = verified_cost  # before the first compaction
    last_best_t, last_best_round = p2_t0, 0
    while now() < stop and names:
        if lb is not None and best_total <= lb + _EPS:
            break
        if max_rounds is not None and rounds >= max_rounds:
            break
        frac = (rounds / max_rounds if max_rounds
                else (now() - p2_t0) / p2_span)
        ts.slack = slack0 * max(0.0, 1.0 - frac)
        pick = rng.choices(names, [
            (g_sum[x] + g0) / (t_sum[x] + t0_prior)
            / ((t_all[x] + 0.1) / (calls[x] + 1)) for x in names])[0]
        if pick == "compact" and now() + 2 * t_compact > stop:
            continue
        before = ts.total()
        t_pick = now()
        if pick == "compact":
            nb.compact(ts, rng)
        elif pick == "relay":
            nb.relay(ts, rng)
        elif pick == "reassign":
            nb.reassign(ts, rng)
        elif pick == "resequence":
            nb.resequence(ts, rng)
        elif pick == "split":
            nb.split(ts, rng)
        elif pick == "repair":
            nb.repair(ts, rng, planners,
                      time_limit=max(0.05, min(1.0, stop - now())))
        elif pick == "windows":
            _windows(ts, rng, stop, now, slice_s=max(1.0, 0.1 * limit))
        dt = now() - t_pick
        total = ts.total()
        spent[pick] = spent.get(pick, 0.0) + dt
        for x in names:  # old gains count less and less
            g_sum[x] *= 0.97
            t_sum[x] *= 0.97
        g_sum[pick] += max(before - total, 0.0)
        # with max_rounds (reproducible runs) a call counts as 0.1 s
        # instead of its measured time, so the choices depend on the seed
        counted = dt if max_rounds is None else 0.1
        t_sum[pick] += counted
        t_all[pick] += counted
        calls[pick] += 1
        rounds += 1
        if total < best_total - _EPS:
            best_total, snap = total, list(ts.trips)
            last_best_t, last_best_round = now(), rounds
            continue
        if max_rounds:
            stale = rounds - last_best_round > max(5, max_rounds // 10)
        else:
            stale = now() - last_best_t > 0.1 * p2_span
        if slack0 > 0 and stale:
            ts.trips = list(snap)  # back to the best
            last_best_t, last_best_round = now(), rounds
    ts.trips = snap
    if best_total < start_total - _EPS:  # replay the whole schedule
        cand = ts.schedule()
        v = verify(instance, cand, cost)
        if v.ok and v.cost <= verified_cost + _EPS:
            verified, verified_cost = cand, v.cost
        else:
            meta["final_replay_failed"] = True
    meta.update({
        "rounds": rounds,
        "time_s": {k: round(v, 3) for k, v in sorted(spent.items())},
        "neighbourhoods": {
            k: {"tries": s[0], "wins": s[1],
                "gain": round(ts.gain.get(k, 0.0), 6)}
            for k, s in sorted(ts.stats.items())},
        "final_cost": verified_cost,
        "vs_paper_best": (verified_cost / meta["paper_best"]
                          if meta["paper_best"] else None),
        "certified_ratio": (verified_cost / lb if lb else None),
        "lower_bound_source": "lower_bounds.best_lower_bound",
    })
    status = (Status.OPTIMAL if lb is not None and verified_cost <= lb + _EPS
              else Status.FEASIBLE)
    return Result("portfolio", instance.name, status, verified,
                  lower_bound=lb, params=prm, meta=meta)
