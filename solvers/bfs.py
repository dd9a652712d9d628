"""Plain breadth-first search (Dijkstra under weights): the brute force.

The search runs over the *elementary* states ``(tiles, robot, carrying)``
of MODEL.md §1, with one edge per operation (move, pickup, dropoff). It
shares no code with :mod:`solvers.astar` (no macro trips, no heuristic, no
bit encoding), so the two serve as independent checks of each other in
the tests, and :func:`bfs_optimum` is the baseline of the A* speed-up
benchmark.

Guarantee: the first goal state (``tiles = T``, not carrying) settled is
optimal under the given cost model (BFS for the unit model, Dijkstra for
any non-negative weights). The state space is unbounded (tiles may wander
off), so the search stops after ``max_states`` settled states and then
reports ``None``.
"""

from __future__ import annotations

import heapq
from collections import deque

from instances.config import is_connected
from instances.cost import CostModel
from instances.geometry import Cell, neighbours
from instances.instance import Instance
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule

State = tuple[frozenset[Cell], Cell, bool]


def _successors(state: State, obstacles: frozenset[Cell]):
    """Yield ``(op, next_state)`` for every legal operation."""
    tiles, r, carrying = state
    for c in neighbours(r):
        if c in tiles:
            yield Op(MOVE, *c), (tiles, c, carrying)
    if carrying:
        for c in neighbours(r):
            if c not in tiles and c not in obstacles:
                yield Op(DROPOFF, *c), (tiles | {c}, r, False)
    else:
        for c in neighbours(r):
            if c in tiles:
                rest = tiles - {c}
                if is_connected(rest):
                    yield Op(PICKUP, *c), (rest, r, True)


def _weight(op: Op, carrying: bool, cost: CostModel) -> float:
    if op.kind == MOVE:
        return cost.move_loaded if carrying else cost.move_empty
    if op.kind == PICKUP:
        return cost.pickup
    return cost.dropoff


def bfs_search(instance: Instance, cost: CostModel | None = None,
               max_states: int = 2_000_000
               ) -> tuple[float, Schedule] | None:
    """An optimal schedule by exhaustive search, or ``None``.

    Parameters
    ----------
    instance : Instance
        Obstacles are honoured (no tile is ever dropped on one).
    cost : CostModel, optional
        Unit costs (plain BFS) when omitted or unit; Dijkstra otherwise.
    max_states : int
        Give up (return ``None``) after this many expanded states.

    Returns
    -------
    (cost, schedule) or None
        The optimal cost under ``cost`` and one optimal schedule, or
        ``None`` when the limit was hit or no schedule exists (only
        possible with obstacles or ``n = 1``) within the explored states.
    """
    cost = cost or CostModel.unit()
    obstacles = frozenset(instance.obstacles)
    start: State = (frozenset(instance.start), instance.robot, False)
    target = frozenset(instance.target)
    parent: dict[State, tuple[State, Op] | None] = {start: None}

    def unwind(s: State) -> Schedule:
        ops: list[Op] = []
        while parent[s] is not None:
            s, op = parent[s]  # type: ignore[misc]
            ops.append(op)
        ops.reverse()
        return Schedule(instance.robot, tuple(ops))

    if start[0] == target:
        return 0.0, Schedule(instance.robot, ())
    expanded = 0
    if cost.is_unit:
        dist = {start: 0}
        queue = deque([start])
        while queue:
            s = queue.popleft()
            expanded += 1
            if expanded > max_states:
                return None
            d = dist[s] + 1
            for op, t in _successors(s, obstacles):
                if t in dist:
                    continue
                dist[t] = d
                parent[t] = (s, op)
                if not t[2] and t[0] == target:
                    return float(d), unwind(t)
                queue.append(t)
        return None
    best: dict[State, float] = {start: 0.0}
    done: set[State] = set()
    heap: list[tuple[float, int, State]] = [(0.0, 0, start)]
    tick = 1
    while heap:
        g, _, s = heapq.heappop(heap)
        if s in done:
            continue
        done.add(s)
        if not s[2] and s[0] == target:
            return g, unwind(s)
        expanded += 1
        if expanded > max_states:
            return None
        for op, t in _successors(s, obstacles):
            w = g + _weight(op, s[2], cost)
            if w < best.get(t, float("inf")):
                best[t] = w
                parent[t] = (s, op)
                heapq.heappush(heap, (w, tick, t))
                tick += 1
    return None


def bfs_optimum(instance: Instance, cost: CostModel | None = None,
                max_states: int = 2_000_000) -> float | None:
    """The optimal cost by exhaustive search (see :func:`bfs_search`), or
    ``None`` when ``max_states`` expansions did not settle a goal."""
    out = bfs_search(instance, cost, max_states)
    return None if out is None else out[0]
