"""Bill-E (gait-aware) solving behind the common :class:`Result`.

``solve_bille(instance, algorithm, ...)``:

- ``astar`` — the exact gait A* (:func:`solvers.bille_astar.bille_astar`);
- ``ch2c`` with ``gait_aware=True`` (``--param gait_aware=true``; off by
  default) — the gait-aware CH2C prototype
  (:func:`heuristics.bille_ch2c.bille_ch2c`: CH2C variants chosen by gait
  cost, the hard tail handed to the gait planner);
- ``glc`` with ``gait_aware=True`` (the default for ``glc``) — the better
  (by gait cost) of two candidates within one time budget
  (``time_limit``, default :data:`DEFAULT_BUDGET` s): the gait-aware GLC
  planner (:func:`heuristics.bille_plan.bille_plan`), then the abstract
  GLC schedule converted exactly in the time kept back for it;
- any other registered algorithm (and ``glc`` with ``gait_aware=False``) —
  the abstract schedule, then the converter (:func:`instances.bille.convert`)
  to the cheapest Bill-E primitives (primitives + ``assist_cost`` ×
  assists) with the same pickups and dropoffs in the same order.

The result's ``schedule`` is an abstract schedule performing the same trips
(checked by the abstract verifier); ``meta["bille"]`` holds the primitive
block of MODEL.md §3 (replayed by :func:`instances.bille.verify_gait`),
``meta["gait"]`` the verifier's counts (``assists``, ``hard_locations``,
``primitives``), and ``cost`` is the gait-aware makespan; ``lower_bound`` is
:func:`lower_bounds.gait.gait_lower_bound`. A conversion that the robot
cannot execute is ``failed`` with ``meta.reason = "gait_infeasible"``, the
trip index, its cells and the blocking rule (with assists on this only
happens where the feet cannot walk between poses).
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
from lower_bounds.gait import gait_lower_bound

#: Seconds for ``glc --robot bille`` when no time limit is given.
DEFAULT_BUDGET = 10.0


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
    """Solve ``instance`` for the Bill-E robot (module docstring)."""
    if instance.start == instance.target or not instance.feasible_trivially:
        return _trivial(instance, algorithm, cost, seed, params)
    rules = rules or bille.BilleRules()
    t0 = time.perf_counter()
    if gait_aware is None:
        gait_aware = algorithm == "glc"
    if algorithm == "astar":
        from solvers.bille_astar import bille_astar

        g = bille_astar(instance, rules=rules, time_limit=time_limit,
                        seed=seed, **params)
        res = _from_gait(instance, algorithm, g, rules, cost, params)
    elif algorithm == "glc" and gait_aware:
        res = _glc_gait(instance, cost, time_limit, seed, rules, params, t0)
    elif algorithm == "ch2c" and gait_aware:
        from heuristics.bille_ch2c import bille_ch2c

        g = bille_ch2c(instance, rules=rules, time_limit=time_limit,
                       seed=seed, **params)
        res = _from_gait(instance, algorithm, g, rules, cost, params)
    else:
        res = _converted(instance, algorithm, cost, time_limit, seed, rules,
                         params)
    res.meta["robot"] = "bille"
    res.meta["rules"] = rules.to_dict()
    res.runtime_s = time.perf_counter() - t0
    return res


def _from_gait(instance: Instance, algorithm: str, g, rules, cost,
               params) -> Result:
    """A :class:`Result` from a gait planner's ``BilleSolveResult``."""
    res = Result(algorithm, instance.name, g.status,
                 lower_bound=g.lower_bound, params=dict(params),
                 meta=dict(g.meta))
    res.meta["planner"] = g.algorithm
    if g.primitives is not None:
        gv = bille.verify_gait(instance, g.start.back, g.start.front,
                               g.primitives, rules)
        sched = _abstract_for_trips(instance, g.trips)
        if not gv.ok or sched is None:
            res.status = Status.FAILED
            res.meta["reason"] = "internal error: gait plan invalid"
        else:
            _attach(res, instance, sched, g.start, g.primitives, gv, cost)
    return res


def _converted(instance: Instance, algorithm: str, cost, time_limit, seed,
               rules, params, deadline: float | None = None) -> Result:
    """The abstract schedule of ``algorithm``, converted exactly (the
    conversion stops at ``deadline``, a ``perf_counter`` value)."""
    from solvers.registry import solve

    base = solve(instance, algorithm, cost=cost, time_limit=time_limit,
                 seed=seed, **params)
    base.meta["converted_from"] = algorithm
    if base.schedule is None:
        return base
    abstract_s = base.runtime_s
    t1 = time.perf_counter()
    conv = bille.convert(instance, base.schedule, rules, deadline=deadline)
    base.meta["convert_s"] = round(time.perf_counter() - t1, 4)
    base.meta["abstract_runtime_s"] = abstract_s
    if not conv.ok and conv.rule == "time_limit":
        base.meta.update(reason="time_limit", detail=conv.reason)
        _drop(base, Status.FAILED)
        return base
    if not conv.ok:
        base.meta.update(reason="gait_infeasible", trip=conv.trip,
                         trip_cells=conv.trip_cells, rule=conv.rule,
                         detail=conv.reason, abstract_cost=base.cost)
        _drop(base, Status.FAILED)
        return base
    gv = bille.verify_gait(instance, conv.start.back, conv.start.front,
                           conv.primitives, rules)
    if not gv.ok:  # pragma: no cover - a bug in the converter
        base.meta["reason"] = (f"internal error: conversion invalid "
                               f"({gv.reason})")
        _drop(base, Status.FAILED)
        return base
    _attach(base, instance, base.schedule, conv.start, conv.primitives, gv,
            cost)
    base.status = Status.FEASIBLE
    base.lower_bound = gait_lower_bound(instance, rules)
    return base


def _glc_gait(instance: Instance, cost, time_limit, seed, rules, params,
              t0: float) -> Result:
    """The cheaper of the gait planner and converted GLC, both within
    ``time_limit`` (default :data:`DEFAULT_BUDGET`): the planner first,
    keeping back ``min(budget / 2, 1 + n / 50)`` s for GLC + conversion
    (the fallback, complete with assists)."""
    from heuristics.bille_plan import bille_plan

    budget = DEFAULT_BUDGET if time_limit is None else time_limit
    reserve = min(0.5 * budget, 1.0 + 0.02 * instance.n)
    tried: dict[str, Any] = {}
    best = None
    plan_limit = budget - reserve - (time.perf_counter() - t0)
    if plan_limit > 0.2:
        g = bille_plan(instance, rules=rules, time_limit=plan_limit,
                       seed=seed, **params)
        plan = _from_gait(instance, "glc", g, rules, cost, params)
        tried["bille_plan"] = (plan.cost if plan.schedule is not None else
                               plan.meta.get("reason", str(plan.status)))
        if plan.status == Status.INFEASIBLE:
            plan.meta["candidates"] = tried
            return plan
        if plan.schedule is not None:
            best = plan
    else:
        tried["bille_plan"] = "skipped: no time left"
    left = budget - (time.perf_counter() - t0) - 0.2
    conv = None
    if left > 0.1:
        # the abstract run gets half of what is left, the conversion the
        # rest up to the budget (it stops there: the limit holds even when
        # the machine is loaded)
        conv = _converted(instance, "glc", cost, 0.5 * left, seed, rules,
                          {}, deadline=t0 + budget - 0.1)
        tried["glc+convert"] = (conv.cost if conv.schedule is not None else
                                conv.meta.get("reason", str(conv.status)))
        if conv.schedule is not None and (best is None
                                          or conv.cost < best.cost):
            best = conv
    else:
        tried["glc+convert"] = "skipped: no time left"
    if best is None:
        res = Result("glc", instance.name, Status.FAILED,
                     params=dict(params), meta={"candidates": tried})
        res.meta["reason"] = (conv.meta.get("reason", "gait_stuck")
                              if conv is not None else "time_limit")
        for k in ("trip", "trip_cells", "rule", "detail"):
            if conv is not None and k in conv.meta:
                res.meta[k] = conv.meta[k]
        return res
    best.algorithm = "glc"
    best.meta["candidates"] = tried
    best.meta["planner"] = ("glc+convert" if best is conv
                            else "bille_plan")
    best.lower_bound = gait_lower_bound(instance, rules)
    best.status = Status.FEASIBLE
    return best


def _drop(res: Result, status: Status) -> None:
    res.status = status
    res.schedule = None
    res.counters = None
    res.cost = None


def _attach(res: Result, instance: Instance, sched: Schedule,
            start: bille.Pose, prims, gv: bille.GaitVerdict,
            cost: CostModel | None) -> None:
    v = verify(instance, sched, cost)
    res.schedule = sched
    res.counters = v.counters
    res.meta["abstract_cost"] = v.cost
    res.meta["bille"] = bille.to_dict(start, prims)
    res.meta["gait"] = {"gait_makespan": gv.gait_makespan,
                        "primitives": gv.counters["primitives"],
                        "assists": gv.assists,
                        "hard_locations": gv.hard_locations,
                        "counters": dict(gv.counters)}
    res.cost = gv.gait_makespan
