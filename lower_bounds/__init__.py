"""Proven lower bounds on the remaining cost of a reconfiguration
(ALGORITHMS.md §6), and the seed's TSP baseline (§5, not a bound).

Every bound has the call shape ``f(instance, state=None, cost=None) ->
float | None``: ``state`` defaults to the start state, ``cost`` to the
unit model, and ``None`` means the bound declines that input: a cost
model (none of the current ones does: each is proved for arbitrary
non-negative weights, see its docstring) or an instance too large for it
(``marginal`` above 16 tiles, ``flow_lp`` above 400 region cells). A
maximum of valid bounds is valid, so :func:`best_lower_bound` takes the
maximum; bounds are never added.

``tsp_paper`` is deliberately not in :data:`BOUNDS`: it can exceed the
optimum (the caterpillar example).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection

from instances.cost import CostModel
from instances.instance import Instance
from lower_bounds.flow_lp import (
    FlowPotential,
    PotentialSet,
    flow_lp_bound,
    flow_lp_potential,
    flow_lp_potentials,
)
from lower_bounds.marginal import marginal_bound
from lower_bounds.matching import (
    count_bound,
    l1_alpha,
    l1_matching_bound,
    potential_bound,
    trip_matching_bound,
)
from lower_bounds.moment import moment_bound
from lower_bounds.state import State
from lower_bounds.trip import carried_cost, closure, trip_cost
from lower_bounds.tsp_nbhd import count_far_bound, tsp_nbhd_bound
from lower_bounds.tsp_paper import TSPBaseline, tsp_paper

Bound = Callable[[Instance, State | None, CostModel | None], float | None]

#: Name → bound function, in increasing typical cost of evaluation.
BOUNDS: dict[str, Bound] = {
    "count": count_bound,
    "count_far": count_far_bound,
    "potential": potential_bound,
    "moment": moment_bound,
    "l1_matching": l1_matching_bound,
    "trip_matching": trip_matching_bound,
    "tsp_nbhd": tsp_nbhd_bound,
    "flow_lp": flow_lp_bound,
    "marginal": marginal_bound,
}


#: Bounds that take a ``time_limit`` (seconds) and may use all of it.
TIMED = ("flow_lp",)
#: Bounds skipped once a ``time_limit`` given to :func:`all_bounds` is
#: used up (the others take microseconds to milliseconds).
EXPENSIVE = ("flow_lp", "marginal")


def all_bounds(instance: Instance, state: State | None = None,
               cost: CostModel | None = None,
               time_limit: float | None = None,
               skip: Collection[str] = ()) -> dict[str, float]:
    """Every bound of :data:`BOUNDS` that accepts ``cost`` (None skipped)
    and is not named in ``skip`` (e.g. one the caller already holds).

    With ``time_limit`` the :data:`EXPENSIVE` bounds are skipped once the
    time is used up and the :data:`TIMED` ones get what is left (a
    skipped or unfinished bound is simply absent: the rest stay valid)."""
    deadline = None if time_limit is None else time.perf_counter() + \
        time_limit
    out: dict[str, float] = {}
    for name, f in BOUNDS.items():
        if name in skip:
            continue
        if deadline is not None and name in EXPENSIVE:
            left = deadline - time.perf_counter()
            if left <= 0:
                continue
            v = (f(instance, state, cost, time_limit=left)
                 if name in TIMED else f(instance, state, cost))
        else:
            v = f(instance, state, cost)
        if v is not None:
            out[name] = float(v)
    return out


def best_lower_bound(instance: Instance, state: State | None = None,
                     cost: CostModel | None = None,
                     time_limit: float | None = None) -> float:
    """The maximum of the valid bounds (0 if none applies); ``time_limit``
    as in :func:`all_bounds`."""
    return max(all_bounds(instance, state, cost, time_limit).values(),
               default=0.0)


__all__ = [
    "BOUNDS", "FlowPotential", "PotentialSet", "State", "TSPBaseline",
    "all_bounds", "best_lower_bound", "carried_cost", "closure",
    "count_bound", "count_far_bound", "flow_lp_bound", "flow_lp_potential",
    "flow_lp_potentials",
    "l1_alpha", "l1_matching_bound", "marginal_bound", "moment_bound",
    "potential_bound",
    "trip_cost", "trip_matching_bound", "tsp_nbhd_bound", "tsp_paper",
]
