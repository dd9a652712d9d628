"""Gait-aware CH2C for the Bill-E robot (a measured prototype of issue
14's item 6: "CH2C augmented to adhere to real-world tile placement
constraints").

CH2C (:func:`heuristics.ch2c.ch2c`, called through its public entry
point only) plans abstract trips by its histogram phases; this module
makes three of its choices for the gait instead of for the abstract cost:

1. *Frames and segment order*: several CH2C variants (bisector axis, base
   row, free-component order, sideways shift; :data:`VARIANTS`) are
   planned and each is converted exactly (:func:`instances.bille.convert`,
   a DP over handling poses, so the *poses* are the gait-cheapest for that
   trip order); the variant with the smallest weighted gait makespan
   (primitives + ``assist_cost`` × assists) is kept, not the one with the
   smallest abstract cost.
2. *Helper tiles and the hard tail*: CH2C's trips are kept up to the first
   trip the robot cannot do alone (the first assisted operation of the
   conversion, or, with ``--no-assist``, the first trip that does not
   convert); from that configuration and pose the gait planner
   (:func:`heuristics.bille_plan.bille_plan`, which places helper tiles
   and chooses its own trips) finishes the shape. The cheaper of the full
   conversion and this hand-over is returned.

Every returned sequence is replayed from the instance's start pose by
:func:`instances.bille.verify_gait` under ``rules``. All within
``time_limit`` (default :data:`DEFAULT_BUDGET` s): the variants get about
40 % of it, the hand-over the rest.
"""

from __future__ import annotations

import time
from typing import Any

from heuristics.bille_plan import bille_plan
from heuristics.ch2c import ch2c
from instances.bille import (
    HANDLING,
    LOCOMOTION,
    BilleRules,
    BilleSolveResult,
    Pose,
    convert,
    convert_trips,
    locomote,
    prim_name,
    verify_gait,
)
from instances.cost import CostModel
from instances.instance import Instance
from instances.result import Status
from lower_bounds.gait import gait_lower_bound

#: Seconds when no time limit is given (as ``solve -a glc --robot bille``).
DEFAULT_BUDGET = 10.0
#: CH2C variants tried, in order (the default first).
VARIANTS: tuple[dict[str, Any], ...] = (
    {},
    {"bisector": "best"},
    {"base": "mid"},
    {"strategy": "all_at_once"},
    {"shift": "crawl"},
    {"base": "start-bottom"},
)


def _end_state(instance: Instance, pose: Pose, prims) -> tuple[set, Pose]:
    """Tiles and pose after ``prims`` (already verified)."""
    tiles = set(instance.start)
    carrying = False
    for p in prims:
        name = prim_name(p)
        if name in LOCOMOTION:
            pose = locomote(pose, name)[0]
            continue
        q = pose.target if isinstance(p, str) else tuple(p[1])
        if HANDLING[name]:
            tiles.discard(q)
        else:
            tiles.add(q)
        carrying = not carrying
    assert not carrying
    return tiles, pose


def _first_hard_trip(instance: Instance, conv, rules: BilleRules
                     ) -> int | None:
    """Index of the first trip with an assisted operation, or ``None``."""
    v = verify_gait(instance, conv.start.back, conv.start.front,
                    conv.primitives, rules)
    if not v.assisted:
        return None
    first = v.assisted[0][0]
    handled = sum(1 for p in conv.primitives[:first]
                  if prim_name(p) in HANDLING)
    return handled // 2


def bille_ch2c(instance: Instance, *, rules: BilleRules | None = None,
               time_limit: float | None = None, seed: int = 0,
               variants: tuple[dict[str, Any], ...] = VARIANTS,
               handover: bool = True) -> BilleSolveResult:
    """Gait-aware CH2C (module docstring).

    Returns
    -------
    BilleSolveResult
        ``feasible`` with verified primitives (``meta["variant"]``: the
        CH2C parameters kept; ``meta["handover"]``: the trip index where
        the gait planner took over, or ``None``; ``meta["tried"]``: gait
        cost or failure per candidate), else ``failed`` with
        ``meta["reason"]``.
    """
    t0 = time.perf_counter()
    rules = rules or BilleRules()
    budget = DEFAULT_BUDGET if time_limit is None else time_limit
    deadline = t0 + budget
    res = BilleSolveResult("bille_ch2c", instance.name, Status.FAILED,
                           meta={"rules": rules.to_dict(), "tried": {}})
    if res.refuse(instance, rules, certificate=False):
        return _done(res, t0)
    pose0 = res.start
    tried = res.meta["tried"]
    best: tuple[float, list, list, dict, int | None] | None = None
    first_fail: tuple[int, list] | None = None  # (trip, trips) no-assist
    seen: set = set()
    cand_end = t0 + 0.4 * budget
    for params in variants:
        left = cand_end - time.perf_counter()
        if left <= 0.05:
            break
        label = ",".join(f"{k}={v}" for k, v in params.items()) or "default"
        r = ch2c(instance, cost=CostModel(), time_limit=left, **params)
        if r.schedule is None:
            tried[label] = str(r.meta.get("reason", r.status))
            continue
        trips = r.schedule.trips()
        key = tuple(trips)
        if key in seen:
            tried[label] = "same trips"
            continue
        seen.add(key)
        conv = convert(instance, r.schedule, rules, deadline=cand_end)
        if not conv.ok:
            tried[label] = f"convert {conv.rule}"
            if conv.rule != "time_limit" and (first_fail is None
                                              or conv.trip > first_fail[0]):
                first_fail = (conv.trip, trips)
            continue
        tried[label] = conv.gait_makespan
        hard = _first_hard_trip(instance, conv, rules)
        if best is None or conv.gait_makespan < best[0]:
            best = (conv.gait_makespan, conv.primitives, trips, params, hard)
    out_prims = out_trips = None
    out_cost = float("inf")
    if best is not None:
        out_cost, out_prims, out_trips = best[0], best[1], best[2]
        res.meta["variant"] = best[3]
        res.meta["handover"] = None
    # hand the hard tail to the gait planner
    cut = None
    if handover:
        if best is not None and best[4] is not None:
            cut = (best[4], best[2])
        elif best is None and first_fail is not None:
            cut = first_fail
    if cut is not None and deadline - time.perf_counter() > 0.3:
        k, trips = cut
        pre = convert_trips(instance, trips[:k], rules,
                            deadline=deadline - 0.2, prefix=True)
        if pre.ok:
            tiles, pose = _end_state(instance, pre.start, pre.primitives)
            sub = Instance(frozenset(tiles), instance.target,
                           robot=pose.back, name=instance.name,
                           bille={"back": pose.back, "front": pose.front})
            p = bille_plan(sub, rules=rules, seed=seed,
                           time_limit=deadline - time.perf_counter())
            if p.status == Status.FEASIBLE:
                prims = list(pre.primitives) + list(p.primitives)
                cost = pre.gait_makespan + p.cost
                tried[f"handover@{k}"] = cost
                if cost < out_cost:
                    out_cost, out_prims = cost, prims
                    out_trips = list(trips[:k]) + list(p.trips)
                    res.meta["handover"] = k
            else:
                tried[f"handover@{k}"] = str(p.meta.get("reason",
                                                         p.status))
    if out_prims is None:
        over = [v for k, v in tried.items() if k.startswith("handover")]
        res.meta["reason"] = (
            "time_limit" if time.perf_counter() > deadline else
            f"no candidate converted; hand-over: {over[0]}" if over else
            "no candidate converted")
        return _done(res, t0)
    v = verify_gait(instance, pose0.back, pose0.front, out_prims, rules)
    if not v.ok:  # pragma: no cover - every piece was verified
        res.meta["reason"] = f"internal error: {v.reason}"
        return _done(res, t0)
    res.status = Status.FEASIBLE
    res.primitives = out_prims
    res.trips = [tuple(map(tuple, t)) for t in out_trips]
    res.cost = v.gait_makespan
    res.counters = v.counters
    res.meta["hard_locations"] = v.hard_locations
    res.lower_bound = gait_lower_bound(instance, rules)
    return _done(res, t0)


def _done(res: BilleSolveResult, t0: float) -> BilleSolveResult:
    res.runtime_s = time.perf_counter() - t0
    return res
