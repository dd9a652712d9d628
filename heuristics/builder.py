"""Schedule construction shared by all planners: walks and transfers.

A :class:`Builder` tracks the current tiles, the robot and the load, and
emits operations. It checks the cheap preconditions (adjacency, occupancy,
load) and raises :class:`PlanError` on violation; connectivity is the
planner's responsibility and is re-checked by the verifier afterwards.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Collection, Iterable
from typing import TYPE_CHECKING

from instances.geometry import Cell, manhattan, neighbours
from instances.schedule import (
    _MOVES,
    DROPOFF,
    MOVE,
    PICKUP,
    Op,
    Schedule,
    move_op,
)

if TYPE_CHECKING:
    from heuristics.grid_kernels import Occupancy


class PlanError(RuntimeError):
    """A planner tried an illegal step or found no walk."""


def bfs_from(sources: Iterable[Cell], passable: Collection[Cell],
             limit: int | None = None) -> dict[Cell, int]:
    """Walking distances from the nearest of ``sources`` over ``passable``
    cells (multi-source BFS; sources count as passable)."""
    dist = dict.fromkeys(sources, 0)
    queue = deque(dist)
    while queue:
        c = queue.popleft()
        d = dist[c] + 1
        if limit is not None and d > limit:
            continue
        for nb in neighbours(c):
            if nb in passable and nb not in dist:
                dist[nb] = d
                queue.append(nb)
    return dist


def bfs_distances(src: Cell, passable: Collection[Cell],
                  limit: int | None = None) -> dict[Cell, int]:
    """Walking distances from ``src`` over ``passable`` cells (BFS)."""
    return bfs_from((src,), passable, limit)


def shortest_path(src: Cell, goals: Collection[Cell],
                  passable: Collection[Cell]) -> list[Cell] | None:
    """A shortest walk ``[src, ..., g]`` over ``passable`` to some goal, or
    ``None``. A* with the Manhattan distance to the nearest goal when there
    are few goals, BFS otherwise. Ties are deterministic."""
    if src in goals:
        return [src]
    goals = [g for g in goals if g in passable]
    if not goals:
        return None
    if len(goals) <= 8:
        gset = set(goals)

        def h(c: Cell) -> int:
            return min(manhattan(c, g) for g in goals)

        parent: dict[Cell, Cell | None] = {src: None}
        gbest = {src: 0}
        heap = [(h(src), 0, src)]
        while heap:
            _f, g, c = heapq.heappop(heap)
            if g > gbest[c]:
                continue
            if c in gset:
                return _unwind(parent, c)
            for nb in neighbours(c):
                if nb in passable and g + 1 < gbest.get(nb, 1 << 60):
                    gbest[nb] = g + 1
                    parent[nb] = c
                    heapq.heappush(heap, (g + 1 + h(nb), g + 1, nb))
        return None
    gset = set(goals)
    parent = {src: None}
    queue = deque([src])
    while queue:
        c = queue.popleft()
        for nb in neighbours(c):
            if nb in passable and nb not in parent:
                parent[nb] = c
                if nb in gset:
                    return _unwind(parent, nb)
                queue.append(nb)
    return None


def _unwind(parent: dict[Cell, Cell | None], c: Cell) -> list[Cell]:
    path = [c]
    while parent[path[-1]] is not None:
        path.append(parent[path[-1]])  # type: ignore[arg-type]
    path.reverse()
    return path


class Builder:
    """Incrementally builds a schedule from a start state."""

    def __init__(self, tiles: Iterable[Cell], robot: Cell,
                 obstacles: Collection[Cell] = ()):
        self.tiles: set[Cell] = set(tiles)
        self.robot: Cell = tuple(robot)  # type: ignore[assignment]
        self.start_robot: Cell = self.robot
        self.carrying: Cell | None = None  # pickup cell of the load
        self.obstacles = frozenset(obstacles)
        self.ops: list[Op] = []
        self.pairs = 0
        self.occ: Occupancy | None = None

    def mirror(self) -> Occupancy:
        """A compiled :class:`heuristics.grid_kernels.Occupancy` of the
        tiles that every later pickup and drop keeps up to date."""
        if self.occ is None:
            from heuristics.grid_kernels import Occupancy  # numba: lazy

            self.occ = Occupancy(self.tiles)
        return self.occ

    # ------------------------------------------------------------ atoms
    def move(self, c: Cell) -> None:
        if c not in self.tiles or manhattan(c, self.robot) != 1:
            raise PlanError(f"illegal move to {c} from {self.robot}")
        self.ops.append(Op(MOVE, c[0], c[1]))
        self.robot = c

    def pickup(self, p: Cell) -> None:
        if (self.carrying is not None or p not in self.tiles
                or manhattan(p, self.robot) != 1):
            raise PlanError(f"illegal pickup at {p} from {self.robot}")
        self.tiles.remove(p)
        self.carrying = p
        self.ops.append(Op(PICKUP, p[0], p[1]))
        if self.occ is not None:
            self.occ.remove(p)

    def dropoff(self, q: Cell) -> None:
        if (self.carrying is None or q in self.tiles or q in self.obstacles
                or manhattan(q, self.robot) != 1):
            raise PlanError(f"illegal dropoff at {q} from {self.robot}")
        self.tiles.add(q)
        self.carrying = None
        self.pairs += 1
        self.ops.append(Op(DROPOFF, q[0], q[1]))
        if self.occ is not None:
            self.occ.add(q)

    def emit_walk(self, cells: list[Cell]) -> None:
        """Append ``move`` to each of ``cells`` (the cells after the
        robot's) without the per-move checks: for walks that a search
        over the current tiles has just produced (the verifier still
        replays them)."""
        if not cells:
            return
        ops = self.ops
        get = _MOVES.get
        for c in cells:
            op = get(c)
            ops.append(op if op is not None else move_op(c))
        self.robot = cells[-1]

    def emit_moves(self, ops: list[Op]) -> None:
        """:meth:`emit_walk` for ``move`` operations made already
        (:meth:`heuristics.grid_kernels.Occupancy.walk_ops`)."""
        if ops:
            self.ops.extend(ops)
            self.robot = (ops[-1].x, ops[-1].y)

    # ------------------------------------------------------------ walks
    def walk_path(self, path: list[Cell]) -> None:
        for c in path[1:]:
            self.move(c)

    def walk_to(self, goals: Collection[Cell]) -> None:
        """Walk on the current tiles to the nearest cell of ``goals``."""
        path = shortest_path(self.robot, goals, self.tiles)
        if path is None:
            raise PlanError(f"no walk from {self.robot} to {sorted(goals)}")
        self.walk_path(path)

    def walk_next_to(self, c: Cell) -> None:
        """Walk to a tile adjacent to ``c`` (never onto ``c`` itself)."""
        if manhattan(self.robot, c) == 1:
            return
        goals = [nb for nb in neighbours(c) if nb in self.tiles]
        self.walk_to(goals)

    def transfer(self, u: Cell, v: Cell) -> None:
        """Step off ``u`` if needed, walk next to it, pick it up, carry it
        next to ``v`` within the remaining tiles and drop it at ``v``.
        The caller guarantees that removing ``u`` keeps connectivity."""
        if self.robot == u:
            off = [nb for nb in neighbours(u) if nb in self.tiles]
            if not off:
                raise PlanError(f"robot stranded on {u}")
            self.move(off[0])
        self.walk_next_to(u)
        self.pickup(u)
        self.walk_next_to(v)
        self.dropoff(v)

    # ------------------------------------------------------------ output
    def schedule(self, trim: bool = True) -> Schedule:
        ops = list(self.ops)
        if trim:
            while ops and ops[-1].kind == MOVE:
                ops.pop()
        return Schedule(self.start_robot, tuple(ops))
