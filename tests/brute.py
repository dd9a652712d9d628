"""A tiny plain exact search for bound tests (n ≤ 5), written without any
bound or heuristic so that it cannot inherit their mistakes.

States are ``(tiles, robot, carrying)``; edges are the model's operations
with the cost model's weights; the search is Dijkstra (BFS order for unit
weights). Tiles are restricted to a *region*: the bounding box of S ∪ T
(and of the state's tiles) grown by ``margin``. A bounded region can only
remove plans, so every value returned here is ≥ the true optimum (equal
when some optimal plan stays inside, which a margin of 2 makes typical).
For bound tests ``bound ≤ brute`` is what is checked: it is implied by
``bound ≤ OPT ≤ brute``, so a failure is always a real violation.

Configurations are bitmasks over the region with one padding column, so
a flood fill is a few shifts; connectivity is checked only after pickups.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable

from instances.cost import CostModel
from instances.geometry import Cell, neighbours
from instances.instance import Instance
from lower_bounds.state import State


class Region:
    """Cell ↔ bit indexing of a rectangle with a padding column."""

    def __init__(self, cells: Iterable[Cell], margin: int = 2):
        cells = list(cells)
        xs = [c[0] for c in cells]
        ys = [c[1] for c in cells]
        self.x0, self.y0 = min(xs) - margin, min(ys) - margin
        self.w = max(xs) + margin - self.x0 + 1
        self.h = max(ys) + margin - self.y0 + 1
        self.stride = self.w + 1          # padding column at x index w
        self.size = self.stride * self.h
        self.nbrs: list[tuple[int, ...]] = []
        for i in range(self.size):
            x, y = i % self.stride, i // self.stride
            if x == self.w:
                self.nbrs.append(())
                continue
            out = []
            for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1)):
                xx, yy = x + dx, y + dy
                if 0 <= xx < self.w and 0 <= yy < self.h:
                    out.append(yy * self.stride + xx)
            self.nbrs.append(tuple(out))

    def index(self, c: Cell) -> int:
        x, y = c[0] - self.x0, c[1] - self.y0
        if not (0 <= x < self.w and 0 <= y < self.h):
            raise KeyError(c)
        return y * self.stride + x

    def cell(self, i: int) -> Cell:
        return (i % self.stride + self.x0, i // self.stride + self.y0)

    def mask(self, cells: Iterable[Cell]) -> int:
        m = 0
        for c in cells:
            m |= 1 << self.index(c)
        return m

    def cells(self, mask: int) -> frozenset[Cell]:
        out = []
        i = 0
        while mask:
            if mask & 1:
                out.append(self.cell(i))
            mask >>= 1
            i += 1
        return frozenset(out)

    def connected(self, mask: int) -> bool:
        if not mask:
            return True
        f = mask & -mask
        s = self.stride
        while True:
            g = (f | (f << 1) | (f >> 1) | (f << s) | (f >> s)) & mask
            if g == f:
                return f == mask
            f = g


def _weights(cost: CostModel | None) -> tuple[float, float, float, float]:
    c = cost or CostModel.unit()
    return (c.move_empty, c.move_loaded, c.pickup, c.dropoff)


def _expand(reg: Region, key: tuple[int, int, int],
            w: tuple[float, float, float, float]):
    """Successors ``(weight, key)``; ``w = (empty, loaded, remove, add)``
    where *remove* weighs taking a tile (pickup) and *add* putting one."""
    mask, r, k = key
    we, wl, wrem, wadd = w
    wm = wl if k else we
    for j in reg.nbrs[r]:
        bit = 1 << j
        if mask & bit:
            yield wm, (mask, j, k)
            if not k:
                rest = mask ^ bit
                if reg.connected(rest):
                    yield wrem, (rest, r, 1)
        elif k:
            yield wadd, (mask | bit, r, 0)


def _key(reg: Region, state: State) -> tuple[int, int, int]:
    return (reg.mask(state.tiles), reg.index(state.robot),
            int(state.carrying))


def _region(instance: Instance, state: State | None,
            margin: int) -> Region:
    cells = set(instance.start) | set(instance.target)
    if state is not None:
        cells |= set(state.tiles)
    return Region(cells, margin)


def optimum(instance: Instance, state: State | None = None,
            cost: CostModel | None = None, margin: int = 2,
            max_states: int = 3_000_000) -> float:
    """Cheapest cost from ``state`` (default: start) to the goal within the
    region (an upper estimate of the true optimum; see the module note)."""
    return optimal_path(instance, state, cost, margin, max_states)[0]


def optimal_path(instance: Instance, state: State | None = None,
                 cost: CostModel | None = None, margin: int = 2,
                 max_states: int = 3_000_000
                 ) -> tuple[float, list[State]]:
    """``(cost, states along one cheapest path)`` by forward Dijkstra."""
    if state is None:
        state = State.initial(instance)
    reg = _region(instance, state, margin)
    goal_mask = reg.mask(instance.target)
    w = _weights(cost)
    src = _key(reg, state)
    dist = {src: 0.0}
    parent: dict[tuple[int, int, int], tuple[int, int, int] | None] = {
        src: None}
    heap = [(0.0, 0, src)]
    tick = 0
    while heap:
        d, _, key = heapq.heappop(heap)
        if d > dist[key]:
            continue
        if key[0] == goal_mask and not key[2]:
            path = []
            node: tuple[int, int, int] | None = key
            while node is not None:
                path.append(State(reg.cells(node[0]), reg.cell(node[1]),
                                  bool(node[2])))
                node = parent[node]
            return d, path[::-1]
        if len(dist) > max_states:
            raise RuntimeError("brute force: state limit reached")
        for wt, nxt in _expand(reg, key, w):
            nd = d + wt
            if nd < dist.get(nxt, float("inf")):
                dist[nxt] = nd
                parent[nxt] = key
                tick += 1
                heapq.heappush(heap, (nd, tick, nxt))
    raise RuntimeError("brute force: goal unreachable in the region")


class CostToGo:
    """Exact-within-region cost-to-go of every state with value ≤
    ``limit``, by one backward Dijkstra from all goal states. Without a
    limit the search stops once the start state is settled, or, with
    ``extra``, once values exceed ``value(start) + extra``; ``start_value``
    holds the start state's cost-to-go (the optimum within the region).

    Backward edges: the reverse of a move is a move (same weight); the
    reverse of a pickup is a dropoff at the same cell and vice versa, so a
    backward search is a forward search with the pickup and dropoff
    weights swapped (legality coincides: the pickup's connectivity test
    is the dropoff-predecessor's validity test).
    """

    def __init__(self, instance: Instance, cost: CostModel | None = None,
                 limit: float | None = None, margin: int = 2,
                 max_states: int = 3_000_000, extra: float | None = None):
        self.instance = instance
        self.region = reg = _region(instance, None, margin)
        we, wl, wp, wd = _weights(cost)
        w = (we, wl, wd, wp)
        start = _key(reg, State.initial(instance))
        goal = reg.mask(instance.target)
        dist: dict[tuple[int, int, int], float] = {}
        heap = []
        for t in instance.target:
            heap.append((0.0, (goal, reg.index(t), 0)))
        heapq.heapify(heap)
        best = {k: 0.0 for _, k in heap}
        toward: dict[tuple[int, int, int], tuple[int, int, int]] = {}
        self.start_value: float | None = None
        while heap:
            d, key = heapq.heappop(heap)
            if key in dist:
                continue
            if limit is not None and d > limit:
                break
            dist[key] = d
            if key == start:
                self.start_value = d
                if limit is None:
                    if extra is None:
                        break
                    limit = d + extra
            if len(dist) > max_states:
                raise RuntimeError("brute force: state limit reached")
            for wt, nxt in _expand(reg, key, w):
                nd = d + wt
                if nxt not in dist and nd < best.get(nxt, float("inf")):
                    best[nxt] = nd
                    toward[nxt] = key
                    heapq.heappush(heap, (nd, nxt))
        self.dist = dist
        self._toward = toward

    def get(self, state: State) -> float | None:
        """The cost-to-go, or None when the state lies beyond the limit or
        outside the region."""
        try:
            key = _key(self.region, state)
        except KeyError:
            return None
        return self.dist.get(key)

    def _state(self, key: tuple[int, int, int]) -> State:
        m, r, k = key
        return State(self.region.cells(m), self.region.cell(r), bool(k))

    def sample(self, rng, k: int) -> list[tuple[State, float]]:
        """``k`` random (state, cost-to-go) pairs of the table."""
        keys = list(self.dist)
        picked = rng.sample(keys, min(k, len(keys)))
        return [(self._state(key), self.dist[key]) for key in picked]

    def path(self) -> list[State]:
        """One cheapest path from the start (the Dijkstra tree's)."""
        key = _key(self.region, State.initial(self.instance))
        out = [key]
        while key in self._toward:
            key = self._toward[key]
            out.append(key)
        return [self._state(k) for k in out]


def successors(state: State, cost: CostModel | None = None
               ) -> list[tuple[float, State]]:
    """All legal successor states on unbounded Z² with edge weights (for
    consistency tests and random walks)."""
    we, wl, wp, wd = _weights(cost)
    out = []
    tiles = state.tiles
    r = state.robot
    for nb in neighbours(r):
        if nb in tiles:
            out.append((wl if state.carrying else we,
                        State(tiles, nb, state.carrying)))
            if not state.carrying:
                rest = tiles - {nb}
                if _connected(rest):
                    out.append((wp, State(rest, r, True)))
        elif state.carrying:
            out.append((wd, State(tiles | {nb}, r, False)))
    return out


def _connected(cells: frozenset[Cell]) -> bool:
    if not cells:
        return True
    seed = next(iter(cells))
    seen = {seed}
    stack = [seed]
    while stack:
        c = stack.pop()
        for nb in neighbours(c):
            if nb in cells and nb not in seen:
                seen.add(nb)
                stack.append(nb)
    return len(seen) == len(cells)
