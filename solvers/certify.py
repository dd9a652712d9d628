"""Certified lower bounds: the closed-form bounds of :mod:`lower_bounds`
raised, within a time budget, by exact search.

:func:`certified_bound` returns every closed-form bound and, when time is
left and the instance is small enough, the bound proven by exact A*
(:mod:`solvers.astar`): the optimum when the search finishes, otherwise
``min over OPEN of g + h`` with its admissible heuristic and re-opening
(some state of an optimal path is always open with its optimal ``g``, so
the minimum never exceeds the optimum). This is the *search bound*
``astar``; it belongs here and not in :mod:`lower_bounds`, which imports
nothing of the solvers. ``source`` names the bound that gave the value.

    >>> from solvers.certify import certified_bound
    >>> cb = certified_bound(inst, time_limit=10)     # doctest: +SKIP
    >>> cb.value, cb.source, cb.bounds                # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from instances.cost import CostModel
from instances.instance import Instance

#: Above this many tiles the search bound is not tried by default (with
#: 10 s at n = 12–30 exact A* did not lift the root bound on any of eight
#: random instances: its warm start takes the first part of the limit).
SEARCH_MAX_TILES = 16


def library_bound(instance: Instance, cost: CostModel,
                  time_limit: float | None = None,
                  held: dict[str, float] | None = None
                  ) -> tuple[float | None, str | None]:
    """The maximum of :func:`lower_bounds.all_bounds` at the start (with
    ``time_limit`` for its expensive bounds) and the bounds in ``held``
    (already computed, taken as they are), and the name of the bound that
    gave it: ``(0.0, None)`` when none applies, ``(None, reason)`` when
    the bounds raise (a broken bound must not stop a solver; the caller
    reports the reason)."""
    held = held or {}
    try:
        from lower_bounds import all_bounds

        vals = {**all_bounds(instance, None, cost, time_limit, skip=held),
                **held}
    except Exception as exc:
        if not held:
            return None, f"lower_bounds failed: {type(exc).__name__}: {exc}"
        vals = dict(held)
    if not vals:
        return 0.0, None
    name = max(vals, key=lambda k: vals[k])
    return float(vals[name]), name


@dataclass(frozen=True)
class CertifiedBound:
    """``value`` = max of ``bounds``; ``source`` = the name that gave it;
    ``search`` = how the exact search ended (``None`` if not run)."""

    value: float
    source: str
    bounds: dict[str, float]
    runtime_s: float
    search: dict | None = None


def certified_bound(instance: Instance, cost: CostModel | None = None,
                    time_limit: float = 30.0,
                    search_max_tiles: int = SEARCH_MAX_TILES,
                    ) -> CertifiedBound:
    """The best proven lower bound on the optimum of ``instance`` under
    ``cost`` within about ``time_limit`` seconds (closed-form bounds
    first; exact A* with the rest of the time when ``n ≤
    search_max_tiles`` and ``time_limit > 0``)."""
    from lower_bounds import all_bounds

    t0 = time.perf_counter()
    bounds = all_bounds(instance, cost=cost)
    search = None
    rest = time_limit - (time.perf_counter() - t0)
    if (rest > 0.5 and instance.n <= search_max_tiles
            and instance.start != instance.target
            and instance.feasible_trivially):
        from solvers.registry import solve

        # The closed-form bounds are in hand: A* takes their maximum.
        res = solve(instance, "astar", cost=cost, time_limit=rest,
                    known_bound=max(bounds.values(), default=0.0))
        if res.lower_bound is not None:
            bounds["astar"] = float(res.lower_bound)
        search = {"status": res.status.value, "runtime_s": res.runtime_s,
                  "cost": res.cost}
    value = max(bounds.values(), default=0.0)
    source = next((k for k, v in bounds.items() if v == value), "none")
    return CertifiedBound(value, source, bounds,
                          time.perf_counter() - t0, search)
