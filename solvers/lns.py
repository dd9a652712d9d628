"""Anytime: weighted A*, then large-neighbourhood search with exact A*
windows around the incumbent (:mod:`solvers.windows`).

The incumbent (weighted A*, itself seeded with GLC) is cut into trips and
improved by window moves (:func:`improve`: ``w`` consecutive trips
re-solved by exact A*, spliced back, kept only when the verifier finds the
whole schedule strictly cheaper under the run's cost model).

Guarantee: every schedule returned is verified and costs no more than the
incumbent. The lower bound is the larger of the proven bounds of weighted
A* (which includes :func:`lower_bounds.best_lower_bound` at the root) and
of a short exact A* run; ``optimal`` only when the cost meets it or exact
A* proves it.
"""

from __future__ import annotations

import time
from typing import Any

from instances.cost import CostModel
from instances.instance import Instance
from instances.result import Result, Status
from instances.schedule import Schedule
from instances.verify import verify
from solvers import windows
from solvers.astar import astar, astar_window
from solvers.windows import boundaries, splice

__all__ = ["boundaries", "improve", "lns", "splice"]

_EPS = 1e-9


def improve(instance: Instance, schedule: Schedule, cost: CostModel,
            **kw: Any) -> tuple[Schedule, dict[str, Any]]:
    """:func:`solvers.windows.improve` with exact-A* windows."""
    return windows.improve(instance, schedule, cost,
                           solve_window=astar_window, **kw)


def lns(instance: Instance, *, cost: CostModel | None = None,
        time_limit: float | None = 60.0, seed: int = 0,
        astar_share: float = 0.3, weight: float = 2.0,
        bound_share: float = 0.15, root_share: float = 0.06,
        window_time: float = 1.5, clock: str = "wall",
        **params: Any) -> Result:
    """The library's root bounds for ``root_share`` of the time limit
    (default 60 s; measured at n = 20, 60 s: a share of 0.2 instead of
    0.06 raised the bound by 0–3 but cost the windows more), weighted A*
    for ``astar_share``, exact A* from its schedule for ``bound_share``
    (its open list raises the proven bound: on an n = 20 overlap instance
    44 → 49 in 15 s), then LNS with exact A* windows (module docstring).

    Returns ``optimal`` only when the final cost equals the proven lower
    bound; otherwise ``timeout`` with the best verified schedule.
    """
    cost = cost or CostModel.unit()
    limit = 60.0 if time_limit is None else float(time_limit)
    now = time.process_time if clock == "process" else time.perf_counter
    t0 = now()
    share = astar_share + root_share
    first = astar(instance, cost=cost, time_limit=share * limit,
                  weight=weight, clock=clock, seed=seed,
                  root_share=root_share / share if share > 0 else 0.0)
    prm = dict(params, astar_share=astar_share, weight=weight,
               bound_share=bound_share, root_share=root_share,
               window_time=window_time, clock=clock, time_limit=limit)
    # A*'s bound already includes lower_bounds.best_lower_bound at the
    # root (root_bounds=True); computing it again here cost seconds past
    # the limit on 1,000 tiles.
    lb = first.lower_bound or 0.0
    if first.schedule is None:
        return Result("lns", instance.name, first.status, None,
                      lower_bound=lb, params=prm,
                      meta={"reason": first.meta.get("reason",
                                                     "no incumbent")})
    if first.status == Status.OPTIMAL:
        return Result("lns", instance.name, Status.OPTIMAL,
                      first.schedule, lower_bound=first.lower_bound,
                      params=prm, meta={"astar": "optimal"})
    incumbent = first.schedule
    if bound_share > 0:
        exact = astar(instance, cost=cost, time_limit=bound_share * limit,
                      initial=incumbent, use_glc=False, warm=0.0,
                      root_bounds=False,
                      clock=clock, seed=seed)
        if exact.lower_bound is not None:
            lb = max(lb, exact.lower_bound)
        if exact.schedule is not None:  # never worse than its initial
            incumbent = exact.schedule
        if exact.status == Status.OPTIMAL:
            return Result("lns", instance.name, Status.OPTIMAL,
                          exact.schedule, lower_bound=exact.lower_bound,
                          params=prm, meta={"astar": "optimal (exact)"})
    sched, stats = improve(instance, incumbent, cost,
                           deadline=t0 + limit, seed=seed,
                           window_time=window_time, clock=now)
    c = verify(instance, sched, cost).cost
    status = Status.OPTIMAL if c <= lb + _EPS else Status.TIMEOUT
    return Result("lns", instance.name, status, sched, lower_bound=lb,
                  params=prm, meta=stats)
