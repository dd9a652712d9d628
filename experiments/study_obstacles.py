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
