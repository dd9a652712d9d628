"""Bill-E (gait-aware) solving behind the common :class:`Result`.

``solve_bille(instance, algorithm, ...)``:

- ``astar`` — the exact gait A* (:func:`solvers.bille_astar.bille_astar`);
- ``glc`` with ``gait_aware=True`` (the default for ``glc``) — the
  gait-aware GLC planner (:func:`heuristics.bille_plan.bille_plan`);
- any other registered algorithm (and ``glc`` with ``gait_aware=False``) —
  the abstract schedule, then the converter (:func:`instances.bille.convert`)
  to the cheapest Bill-E primitives with the same pickups and dropoffs in
  the same order.

The result's ``schedule`` is an abstract schedule performing the same trips
(checked by the abstract verifier); ``meta["bille"]`` holds the primitive
block of MODEL.md §3 (replayed by :func:`instances.bille.verify_gait`), and
``cost`` is the gait-aware makespan. A conversion that the robot cannot
execute is ``failed`` with ``meta.reason = "gait_infeasible"``, the trip
index, its cells and the blocking rule.
"""

from __future__ import annotations

import time
from typing import Any

from instances import bille
from instances.cost import CostModel
from instances.instance import Instance, InstanceError
from instances.result import Result, Status
from instances.schedule import Schedule
from instances.verify import verify


def _abstract_for_trips(instance: Instance, trips) -> Schedule | None:
    """An abstract schedule doing ``trips`` in order (walks by BFS)."""
    from heuristics.builder import Builder, PlanError

    b = Builder(instance.start, instance.robot)
    try:
        for p, q in trips:
            b.transfer(p, q)
    except PlanError:
        return None
    s = b.schedule()
    return s if verify(instance, s).ok else None


def _trivial(instance: Instance, algorithm: str, cost: CostModel | None,
             seed: int, params: dict[str, Any]) -> Result:
    """The model's trivial cases (S = T: the empty sequence, optimal;
    n = 1 with S ≠ T: infeasible), answered by the registry without the
    gait planners (which do not handle them), with an empty primitive
    block from the default pose."""
    from solvers.registry import solve

    res = solve(instance, algorithm, cost=cost, seed=seed, **params)
    res.meta["robot"] = "bille"
    if res.schedule is not None:
        try:
            pose = bille.default_pose(instance)
        except InstanceError:  # n = 1: both feet on the one tile, idle
            pose = bille.Pose(instance.robot, instance.robot)
        res.meta["bille"] = bille.to_dict(pose, [])
    return res


def solve_bille(instance: Instance, algorithm: str, *,
                cost: CostModel | None = None,
                time_limit: float | None = None, seed: int = 0,
                rules: bille.BilleRules | None = None,
                gait_aware: bool | None = None, **params: Any) -> Result:
    from solvers.registry import solve

    if instance.start == instance.target or not instance.feasible_trivially:
        return _trivial(instance, algorithm, cost, seed, params)
    rules = rules or bille.BilleRules()
    t0 = time.perf_counter()
    if gait_aware is None:
        gait_aware = algorithm == "glc"
    if algorithm == "astar" or (algorithm == "glc" and gait_aware):
        if algorithm == "astar":
            from solvers.bille_astar import bille_astar as fn
        else:
            from heuristics.bille_plan import bille_plan as fn
        g = fn(instance, rules=rules, time_limit=time_limit, seed=seed,
               **params)
        res = Result(algorithm, instance.name, g.status,
                     lower_bound=g.lower_bound, params=dict(params),
                     meta=dict(g.meta))
        res.meta["robot"] = "bille"
        res.meta["planner"] = ("bille_astar" if algorithm == "astar"
                               else "bille_plan")
        if g.primitives is not None:
            gv = bille.verify_gait(instance, g.start.back, g.start.front,
                                   g.primitives, rules)
            sched = _abstract_for_trips(instance, g.trips)
            if not gv.ok or sched is None:
                res.status = Status.FAILED
                res.meta["reason"] = "internal error: gait plan invalid"
            else:
                _attach(res, instance, sched, g.start, g.primitives, gv,
                        cost)
        res.runtime_s = time.perf_counter() - t0
        return res
    base = solve(instance, algorithm, cost=cost, time_limit=time_limit,
                 seed=seed, **params)
    base.meta["robot"] = "bille"
    base.meta["converted_from"] = algorithm
    if base.schedule is None:
        return base
    conv = bille.convert(instance, base.schedule, rules)
    if not conv.ok:
        base.meta.update(reason="gait_infeasible", trip=conv.trip,
                         trip_cells=conv.trip_cells, rule=conv.rule,
                         detail=conv.reason,
                         abstract_cost=base.cost)
        base.status = Status.FAILED
        base.schedule = None
        base.counters = None
        base.cost = None
        return base
    gv = bille.verify_gait(instance, conv.start.back, conv.start.front,
                           conv.primitives, rules)
    if not gv.ok:
        base.status = Status.FAILED
        base.meta["reason"] = f"internal error: conversion invalid " \
                              f"({gv.reason})"
        base.schedule = None
        base.counters = None
        base.cost = None
        return base
    _attach(base, instance, base.schedule, conv.start, conv.primitives, gv,
            cost)
    base.status = Status.FEASIBLE
    base.lower_bound = None  # the abstract bound is not a gait bound
    base.runtime_s = time.perf_counter() - t0
    return base


def _attach(res: Result, instance: Instance, sched: Schedule,
            start: bille.Pose, prims, gv: bille.GaitVerdict,
            cost: CostModel | None) -> None:
    v = verify(instance, sched, cost)
    res.schedule = sched
    res.counters = v.counters
    res.meta["abstract_cost"] = v.cost
    res.meta["bille"] = bille.to_dict(start, prims)
    res.meta["gait"] = {"gait_makespan": gv.gait_makespan,
                        "hard_locations": gv.hard_locations,
                        "counters": dict(gv.counters)}
    res.cost = gv.gait_makespan
