"""Exact gait-aware A* for tiny instances (ALGORITHMS.md §8, idea 3).

States are ``(tiles, back, front, carrying)``; edges are the ten Bill-E
primitives of :mod:`instances.bille` under the given rules and weights. The
goal is ``tiles = T`` and not carrying (the end pose is free).

Handling edges follow the rules: unassisted pickups/dropoffs at the cells
``reach`` allows (and ``front_clear``/``max_neighbours`` pass), assisted
ones (weight ``assist_cost``) at any cell next to the front foot but the
back foot when ``assist`` is on; each handling edge names its cell.

Heuristic [P]: :class:`lower_bounds.gait.GaitBound`, a minimum matching
from the misplaced tiles (and the carried tile, if any) to the empty target
cells under a weighted chain bound (primitives and assists both). Nodes are
reopened when a cheaper path appears, so the first goal popped is optimal
for any admissible heuristic.

The search is over Z² (no region) unless ``margin`` is given; then tiles
may only occupy ``bbox(S ∪ T)`` grown by ``margin`` and "optimal" and
"infeasible" hold within that region only (``meta["region"]``). A gait
state space without any legal pickup is finite, so e.g. ``n = 2`` is proved
infeasible; :func:`instances.bille.infeasibility_certificate` (no possible
first pickup or last dropoff) is checked first.
"""

from __future__ import annotations

import heapq
import itertools
import time
from typing import Any

from instances.bille import (
    ASSISTED_DROPOFF,
    ASSISTED_PICKUP,
    DROPOFF,
    LOCOMOTION,
    PICKUP,
    BilleRules,
    BilleSolveResult,
    Pose,
    handling_check,
    handling_token,
    locomote,
    trips_of,
    verify_gait,
    zero_counters,
)
from instances.geometry import Cell, bounding_box
from instances.instance import Instance
from instances.result import Status
from lower_bounds.gait import GaitBound

State = tuple[frozenset[Cell], Pose, bool]


def bille_astar(instance: Instance, *, cost: Any = None,
                rules: BilleRules | None = None,
                time_limit: float | None = None,
                max_states: int = 500_000, margin: int | None = None,
                seed: int = 0) -> BilleSolveResult:
    """Gait-optimal primitive sequence by A*.

    Parameters
    ----------
    instance : Instance
    cost : ignored
        Accepted for the common call shape; the gait cost model is
        ``rules.weights``.
    rules : BilleRules, default ``BilleRules()``
    time_limit : float, optional
        Seconds; on expiry the status is ``timeout`` (no schedule).
    max_states : int
        Expansion cap; on reaching it the status is ``timeout``.
    margin : int, optional
        Restrict tiles to ``bbox(S ∪ T)`` grown by ``margin`` (see module
        docstring); ``None`` searches Z².

    Returns
    -------
    BilleSolveResult
        ``optimal`` with the primitives, ``infeasible`` when the reachable
        state space is exhausted (within the region if one is set), or
        ``timeout``.
    """
    t0 = time.perf_counter()
    rules = rules or BilleRules()
    name = instance.name
    res = BilleSolveResult("bille_astar", name, Status.FAILED,
                           meta={"rules": rules.to_dict()})
    if margin is not None:
        res.meta["region"] = f"bbox(S u T) + {margin}"
    if instance.start == instance.target:
        res.status, res.primitives, res.cost = Status.OPTIMAL, [], 0.0
        res.lower_bound = 0.0
        res.counters = zero_counters()
        return _done(res, t0)
    if res.refuse(instance, rules, no_pose=Status.INFEASIBLE, prefix=""):
        if res.meta["reason"].startswith("gait_infeasible"):
            res.meta["expanded"] = 0
        return _done(res, t0)
    pose0 = res.start
    target = frozenset(instance.target)
    obstacles = frozenset(instance.obstacles)
    if margin is not None:
        x0, y0, x1, y1 = bounding_box(instance.start | instance.target)
        x0, y0, x1, y1 = x0 - margin, y0 - margin, x1 + margin, y1 + margin

        def inside(c: Cell) -> bool:
            return x0 <= c[0] <= x1 and y0 <= c[1] <= y1
    else:
        def inside(c: Cell) -> bool:
            return True
    heur = GaitBound(target, rules)
    wl = [rules.weight(p) for p in LOCOMOTION]

    start: State = (frozenset(instance.start), pose0, False)
    h0 = heur(*start)
    res.lower_bound = h0
    g: dict[State, float] = {start: 0.0}
    parent: dict[State, tuple[State, str] | None] = {start: None}
    tie = itertools.count()
    heap = [(h0, 0.0, next(tie), start)]
    expanded = 0
    while heap:
        f, neg_g, _t, state = heapq.heappop(heap)
        gs = -neg_g
        if gs > g[state]:
            continue
        tiles, pose, carrying = state
        if not carrying and tiles == target:
            prims = _unwind(parent, state)
            v = verify_gait(instance, pose0.back, pose0.front, prims, rules)
            if not v.ok:  # pragma: no cover - a bug in the search
                res.meta["reason"] = (f"internal error: primitive {v.index}:"
                                      f" {v.reason}")
                return _done(res, t0)
            res.status = Status.OPTIMAL
            res.primitives = prims
            res.cost = v.gait_makespan
            res.lower_bound = v.gait_makespan
            res.counters = v.counters
            res.trips = trips_of(pose0, prims)
            res.meta["expanded"] = expanded
            return _done(res, t0)
        expanded += 1
        if expanded > max_states or (
                time_limit is not None and expanded % 256 == 0
                and time.perf_counter() - t0 > time_limit):
            res.status = Status.TIMEOUT
            res.lower_bound = max(h0, f) if h0 is not None else f
            res.meta["reason"] = ("state limit" if expanded > max_states
                                  else "time limit")
            res.meta["expanded"] = expanded
            return _done(res, t0)
        succ: list[tuple[object, State, float]] = []
        for k, prim in enumerate(LOCOMOTION):
            new, c = locomote(pose, prim)
            if c in tiles:
                succ.append((prim, (tiles, new, carrying), wl[k]))
        for q in pose.around():
            if carrying and not inside(q):
                continue
            tok = _handling(tiles, pose, q, rules, not carrying, obstacles)
            if tok is not None:
                nxt = ((tiles | {q}, pose, False) if carrying
                       else (tiles - {q}, pose, True))
                succ.append((tok[0], nxt, tok[1]))
        for prim, nxt, w in succ:
            ng = gs + w
            if ng < g.get(nxt, float("inf")):
                g[nxt] = ng
                parent[nxt] = (state, prim)
                heapq.heappush(heap, (ng + heur(*nxt), -ng, next(tie), nxt))
    res.status = Status.INFEASIBLE
    res.lower_bound = None
    res.meta["reason"] = ("gait_infeasible: no primitive sequence reaches "
                          "the target" + ("" if margin is None else
                                          " within the region"))
    res.meta["expanded"] = expanded
    return _done(res, t0)


def _handling(tiles: frozenset[Cell], pose: Pose, q: Cell,
              rules: BilleRules, pickup: bool, obstacles: frozenset[Cell]):
    """The cheapest legal handling primitive at ``q`` from ``pose``
    (token, weight), or ``None``."""
    name, aname = (PICKUP, ASSISTED_PICKUP) if pickup else (DROPOFF,
                                                            ASSISTED_DROPOFF)
    best = None
    if handling_check(tiles, pose, rules, pickup=pickup,
                      obstacles=obstacles, q=q)[0] is None:
        best = (handling_token(name, q, pose), rules.weight(name))
    if rules.assist and (best is None or rules.assist_cost < best[1]) and (
            handling_check(tiles, pose, rules, pickup=pickup,
                           obstacles=obstacles, q=q,
                           assisted=True)[0] is None):
        best = ((aname, q), rules.assist_cost)
    return best


def _unwind(parent: dict, state: State) -> list[str]:
    prims = []
    while parent[state] is not None:
        state, prim = parent[state]
        prims.append(prim)
    prims.reverse()
    return prims


def _done(res: BilleSolveResult, t0: float) -> BilleSolveResult:
    res.runtime_s = time.perf_counter() - t0
    return res
