"""Shared fast pieces for GLC, MWPMexpand and RRT*.

- :func:`free_field`: multi-source BFS distances over the free grid (the
  complement of the obstacles) inside a box that is provably large enough
  for exact Z² distances;
- :func:`carry_len`: the "carry cost" tie-break of ALGORITHMS.md §3.2, the
  walking distance in ``C∖{t}`` from ``N(t)`` to ``N(g)`` (A*);
- :class:`Zobrist`: 64-bit incremental configuration hashes (cycle guard);
- :class:`IncrementalAssignment`: a min-weight perfect matching kept
  optimal under row replacement and row/column deletion by one
  shortest augmenting path per update (dual variables kept feasible);
- :func:`schedule_stats`: pickup/dropoff pairs and tile displacement.

Removable tiles are not maintained incrementally: a drop can close a cycle
far away (turning distant cut tiles into non-cut ones) and a pickup can
open one, so the planners recompute them with the O(n) Hopcroft–Tarjan
pass of :func:`instances.config.articulation_points` once per transfer and
keep everything else per step cheap.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Collection, Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linear_sum_assignment

from heuristics.builder import PlanError
from instances.config import lockstep_split, ring_groups
from instances.geometry import Cell, manhattan, neighbours
from instances.jit import njit
from instances.schedule import DROPOFF, PICKUP, Op

if TYPE_CHECKING:
    from heuristics.builder import Builder
    from heuristics.grid_kernels import Occupancy

INF = float("inf")


# ---------------------------------------------------------------- fields
def field_box(*cell_sets: Iterable[Cell]) -> tuple[int, int, int, int]:
    """Bounding box of all given cells, expanded by one cell.

    Free-grid BFS restricted to this box equals BFS on all of Z² minus the
    obstacles [P]: clamping a walk's coordinates into the box is
    1-Lipschitz in L1 and maps every cell outside the box onto the outer
    ring, which holds no obstacle, so no shortest walk needs to leave it.
    """
    xs: list[int] = []
    ys: list[int] = []
    for cells in cell_sets:
        for x, y in cells:
            xs.append(x)
            ys.append(y)
    return min(xs) - 1, min(ys) - 1, max(xs) + 1, max(ys) + 1


def free_field(sources: Iterable[Cell], obstacles: Collection[Cell],
               box: tuple[int, int, int, int]) -> dict[Cell, int]:
    """BFS distances from the nearest source over free cells of ``box``.

    Cells that cannot be reached are absent from the returned dict.
    """
    x0, y0, x1, y1 = box
    dist: dict[Cell, int] = {}
    queue: deque[Cell] = deque()
    for s in sources:
        if s not in dist:
            dist[s] = 0
            queue.append(s)
    while queue:
        c = queue.popleft()
        d = dist[c] + 1
        for nb in neighbours(c):
            if (nb not in dist and x0 <= nb[0] <= x1 and y0 <= nb[1] <= y1
                    and nb not in obstacles):
                dist[nb] = d
                queue.append(nb)
    return dist


# ---------------------------------------------------------------- walks
def carry_len(tiles: Collection[Cell], t: Cell, g: Cell,
              limit: int | None = None) -> int | None:
    """Walking distance within ``tiles∖{t}`` from ``N(t)`` to ``N(g)``.

    The robot picks ``t`` up from a tile next to it and drops at ``g`` from
    a tile next to it; this is the number of loaded moves of the shortest
    such carry. ``None`` if no walk exists (or it is longer than
    ``limit``). A* with the Manhattan distance to the nearest goal.
    """
    srcs = [c for c in neighbours(t) if c in tiles and c != t]
    goals = [c for c in neighbours(g) if c in tiles and c != t]
    if not srcs or not goals:
        return None
    gset = set(goals)
    gx, gy = g
    # Heuristic max(d(·, g) − 1, 0): admissible and consistent since every
    # goal cell touches g. Heap key (f, −g): among equal f, deeper first,
    # which keeps A* close to the path on open grids.
    best: dict[Cell, int] = {}
    heap: list[tuple[int, int, Cell]] = []
    for s in srcs:
        best[s] = 0
        hs = abs(s[0] - gx) + abs(s[1] - gy) - 1
        heap.append((hs if hs > 0 else 0, 0, s))
    heapq.heapify(heap)
    pop = heapq.heappop
    push = heapq.heappush
    while heap:
        f, nd, c = pop(heap)
        d = -nd
        if d > best[c]:
            continue
        if limit is not None and f > limit:
            return None
        if c in gset:
            return d
        x, y = c
        d1 = d + 1
        for nb in ((x + 1, y), (x, y + 1), (x - 1, y), (x, y - 1)):
            if nb in tiles and nb != t and d1 < best.get(nb, 1 << 60):
                best[nb] = d1
                h = abs(nb[0] - gx) + abs(nb[1] - gy) - 1
                push(heap, (d1 + (h if h > 0 else 0), -d1, nb))
    return None


# ---------------------------------------------------------------- hashing
_MASK = (1 << 64) - 1


def _splitmix64(z: int) -> int:
    z = (z + 0x9E3779B97F4A7C15) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


class Zobrist:
    """XOR of per-cell 64-bit keys: ``h(C ∪ {c}) = h(C) ^ key(c)``.

    Collisions have probability about ``m²/2⁶⁴`` for ``m`` stored
    configurations; a collision can only make a cycle guard fire early.
    """

    @staticmethod
    def key(c: Cell) -> int:
        return _splitmix64(((c[0] & 0xFFFFFFFF) << 32) | (c[1] & 0xFFFFFFFF))

    @classmethod
    def of(cls, cells: Iterable[Cell]) -> int:
        h = 0
        for c in cells:
            h ^= cls.key(c)
        return h


# ---------------------------------------------------------------- matching
class MatchingUpdates:
    """The deletion step shared by the incremental assignments
    (:class:`IncrementalAssignment`, :class:`heuristics.l1match.
    L1Assignment`): both keep ``row_alive``, ``col_alive``, ``col4row``,
    ``row4col`` and re-optimise by one augmenting path (``_augment``)."""

    row_alive: np.ndarray
    col_alive: np.ndarray
    col4row: np.ndarray
    row4col: np.ndarray

    def _augment(self, cur: int) -> None:
        raise NotImplementedError

    def delete(self, i: int, j: int) -> None:
        """Delete row ``i`` and column ``j`` and re-optimise."""
        ji = int(self.col4row[i])
        ij = int(self.row4col[j])
        self.row_alive[i] = False
        self.col_alive[j] = False
        self.col4row[i] = -1
        self.row4col[j] = -1
        if ji == j:
            return
        self.row4col[ji] = -1
        self.col4row[ij] = -1
        self._augment(ij)


class IncrementalAssignment(MatchingUpdates):
    """Min-weight perfect matching of a square cost matrix, kept optimal
    under updates by shortest augmenting paths (successive shortest paths,
    as in Crouse's LAPJV variant used by SciPy).

    The initial matching comes from :func:`scipy.optimize.
    linear_sum_assignment`; duals ``u, v`` with ``c[i,j] ≥ u[i]+v[j]``
    (tight on matched pairs) are recovered by Bellman–Ford on the residual
    graph (no negative cycle because the matching is optimal). Each update
    breaks at most one matched pair and restores optimality with one
    augmentation, O(k²) vectorised work instead of a fresh O(k³) solve.

    Rows and columns are deleted by masking; indices stay stable.
    """

    def __init__(self, cost: np.ndarray):
        c = np.asarray(cost, dtype=np.float64)
        k = c.shape[0]
        if c.shape != (k, k):
            raise ValueError("cost matrix must be square")
        self.c = c.copy()
        self.k = k
        self.row_alive = np.ones(k, dtype=bool)
        self.col_alive = np.ones(k, dtype=bool)
        self.col4row = np.full(k, -1, dtype=np.int64)
        self.row4col = np.full(k, -1, dtype=np.int64)
        self.u = np.zeros(k)
        self.v = np.zeros(k)
        self.augmentations = 0
        if k == 0:
            return
        rows, cols = linear_sum_assignment(self.c)
        self.col4row[rows] = cols
        self.row4col[cols] = rows
        # Bellman–Ford over columns: an arc j' -> j costs
        # c[row(j'), j] - c[row(j'), j'] (leave j' through its row).
        r = self.c[self.row4col]               # r[j'] = row matched to j'
        w = r - np.diag(r)[:, None]
        dist = np.zeros(k)
        for _ in range(k + 1):
            nd = np.minimum(dist, (dist[:, None] + w).min(axis=0))
            if np.array_equal(nd, dist):
                break
            dist = nd
        self.v = dist
        self.u = self.c[np.arange(k), self.col4row] - self.v[self.col4row]

    # ------------------------------------------------------------ queries
    def partner(self, i: int) -> int:
        return int(self.col4row[i])

    def weight(self, i: int) -> float:
        return float(self.c[i, self.col4row[i]])

    def weights(self, rows: np.ndarray) -> np.ndarray:
        """Matched costs of ``rows``."""
        return self.c[rows, self.col4row[rows]]

    def total(self) -> float:
        rows = np.nonzero(self.row_alive)[0]
        return float(self.weights(rows).sum())

    # ------------------------------------------------------------ updates
    def replace_row(self, i: int, row: np.ndarray) -> None:
        """Give row ``i`` new costs and re-optimise."""
        j = self.col4row[i]
        self.row4col[j] = -1
        self.col4row[i] = -1
        self.c[i] = row
        red = np.where(self.col_alive, self.c[i] - self.v, INF)
        self.u[i] = red.min()
        self._augment(i)

    def _augment(self, cur: int) -> None:
        self.augmentations += 1
        ok = _augment_kernel(self.c, self.u, self.v, self.col4row,
                             self.row4col, self.col_alive, cur)
        if not ok:
            raise ValueError("no perfect matching")

    def _augment_numpy(self, cur: int) -> None:
        """:meth:`_augment` in numpy (the reference the compiled kernel
        is tested against: same arithmetic, same ties)."""
        self.augmentations += 1
        k = self.k
        spc = np.full(k, INF)
        path = np.full(k, -1, dtype=np.int64)
        remaining = self.col_alive.copy()
        free = self.col_alive & (self.row4col < 0)
        sc = np.zeros(k, dtype=bool)
        sr: list[int] = []
        min_val = 0.0
        i = cur
        sink = -1
        while sink < 0:
            sr.append(i)
            r = min_val + self.c[i] - self.u[i] - self.v
            upd = remaining & (r < spc)
            spc[upd] = r[upd]
            path[upd] = i
            cand = np.where(remaining, spc, INF)
            j = int(np.argmin(cand))
            min_val = float(cand[j])
            if min_val == INF:
                raise ValueError("no perfect matching")
            # Prefer a free column among the ties (shorter augmentation).
            tie_free = np.nonzero(free & (cand == min_val))[0]
            if tie_free.size:
                j = int(tie_free[0])
            sc[j] = True
            remaining[j] = False
            if self.row4col[j] < 0:
                sink = j
            else:
                i = int(self.row4col[j])
        self.u[cur] += min_val
        for i in sr[1:]:
            self.u[i] += min_val - spc[self.col4row[i]]
        self.v[sc] -= min_val - spc[sc]
        j = sink
        while True:
            i = int(path[j])
            self.row4col[j] = i
            self.col4row[i], j = j, int(self.col4row[i])
            if i == cur:
                break


@njit(cache=True)
def flip_path(path, row4col, col4row, sink, cur):
    """Augment along the shortest path found: from ``sink`` back to row
    ``cur`` every column takes the row that reached it (the dense and the
    L1 augmenting kernels share it)."""
    j = sink
    while True:
        i = path[j]
        row4col[j] = i
        nj = col4row[i]
        col4row[i] = j
        j = nj
        if i == cur:
            break


@njit(cache=True)
def _augment_kernel(c: np.ndarray, u: np.ndarray, v: np.ndarray,
                    col4row: np.ndarray, row4col: np.ndarray,
                    col_alive: np.ndarray, cur: int) -> bool:
    """:meth:`IncrementalAssignment._augment_numpy`, compiled: the same
    shortest augmenting path from row ``cur`` (the same floating-point
    expressions in the same order, the first minimal column, preferring
    the first free one among ties), the same dual update. Updates
    ``u, v, col4row, row4col`` in place; False when no column is
    reachable (no perfect matching)."""
    k = c.shape[0]
    spc = np.full(k, np.inf)
    path = np.full(k, -1, dtype=np.int64)
    remaining = col_alive.copy()
    sc = np.zeros(k, dtype=np.bool_)
    sr = np.empty(k + 1, dtype=np.int64)
    nsr = 0
    min_val = 0.0
    i = cur
    sink = -1
    while sink < 0:
        sr[nsr] = i
        nsr += 1
        ui = u[i]
        best = np.inf
        jbest = -1
        jfree = -1
        for j in range(k):
            if not remaining[j]:
                continue
            r = min_val + c[i, j] - ui - v[j]
            if r < spc[j]:
                spc[j] = r
                path[j] = i
            val = spc[j]
            if val < best:
                best = val
                jbest = j
                jfree = j if row4col[j] < 0 else -1
            elif val == best and jfree < 0 and row4col[j] < 0:
                jfree = j
        if jbest < 0 or best == np.inf:
            return False
        min_val = best
        j = jfree if jfree >= 0 else jbest
        sc[j] = True
        remaining[j] = False
        if row4col[j] < 0:
            sink = j
        else:
            i = row4col[j]
    u[cur] += min_val
    for q in range(1, nsr):
        i = sr[q]
        u[i] += min_val - spc[col4row[i]]
    for j in range(k):
        if sc[j]:
            v[j] -= min_val - spc[j]
    flip_path(path, row4col, col4row, sink, cur)
    return True


# ---------------------------------------------------------------- stats
def schedule_stats(ops: Sequence[Op]) -> dict[str, int]:
    """``pairs`` (pickup/dropoff pairs) and ``tile_displacement``
    (Σ d(pickup cell, dropoff cell)), the two extra metrics of
    ALGORITHMS.md §0."""
    pairs = 0
    disp = 0
    last: Cell | None = None
    for op in ops:
        if op.kind == PICKUP:
            last = (op.x, op.y)
        elif op.kind == DROPOFF and last is not None:
            pairs += 1
            disp += manhattan(last, (op.x, op.y))
            last = None
    return {"pairs": pairs, "tile_displacement": disp}


def yx(c: Cell) -> tuple[int, int]:
    return (c[1], c[0])


# ---------------------------------------------------------------- cut tiles
def cut_tiles(cells: set[Cell] | frozenset[Cell]) -> set[Cell]:
    """Articulation points of a connected cell set (iterative
    Hopcroft–Tarjan, O(n)); the same set as
    :func:`instances.config.articulation_points`, with neighbour
    generation inlined (10–20 % faster in CPython)."""
    if len(cells) <= 2:
        return set()
    root = min(cells)
    disc: dict[Cell, int] = {root: 0}
    low: dict[Cell, int] = {root: 0}
    cut: set[Cell] = set()
    root_children = 0
    x, y = root
    stack: list[tuple[Cell, Cell | None, tuple[Cell, ...], int]] = [
        (root, None, ((x + 1, y), (x, y + 1), (x - 1, y), (x, y - 1)), 0)]
    t = 1
    while stack:
        c, parent, nbs, k = stack[-1]
        lc = low[c]
        while k < 4:
            nb = nbs[k]
            k += 1
            if nb not in cells or nb == parent:
                continue
            d = disc.get(nb)
            if d is not None:
                if d < lc:
                    lc = d
                continue
            low[c] = lc
            stack[-1] = (c, parent, nbs, k)
            disc[nb] = low[nb] = t
            t += 1
            x, y = nb
            stack.append((nb, c, ((x + 1, y), (x, y + 1), (x - 1, y),
                                  (x, y - 1)), 0))
            break
        else:
            low[c] = lc
            stack.pop()
            if parent is not None:
                if lc < low[parent]:
                    low[parent] = lc
                if parent == root:
                    root_children += 1
                elif lc >= disc[parent]:
                    cut.add(parent)
    if root_children >= 2:
        cut.add(root)
    return cut


def walk_next_to(b: Builder, c: Cell, occ: Occupancy | None = None
                 ) -> None:
    """Walk ``b``'s robot over its tiles to a tile next to ``c`` (never
    onto ``c``), along a shortest walk found by A* with the consistent
    heuristic ``max(d(·, c) − 1, 0)`` (ties: deeper nodes first). Same
    effect as :meth:`heuristics.builder.Builder.walk_next_to`, fewer
    calls."""
    r = b.robot
    cx, cy = c
    if abs(r[0] - cx) + abs(r[1] - cy) == 1:
        return
    tiles = b.tiles
    goals = {nb for nb in ((cx + 1, cy), (cx, cy + 1), (cx - 1, cy),
                           (cx, cy - 1)) if nb in tiles}
    if not goals:
        raise PlanError(f"no tile next to {c}")
    if occ is not None:  # the same A* compiled, on a mirror of b.tiles
        ops = occ.walk_ops(r, c)
        if ops is None:
            raise PlanError(f"no walk from {r} to a tile next to {c}")
        b.emit_moves(ops)
        return
    parent: dict[Cell, Cell | None] = {r: None}
    best = {r: 0}
    hr = abs(r[0] - cx) + abs(r[1] - cy) - 1
    heap = [(hr if hr > 0 else 0, 0, r)]
    end = None
    while heap:
        _f, ng, cur = heapq.heappop(heap)
        g = -ng
        if g > best[cur]:
            continue
        if cur in goals:
            end = cur
            break
        x, y = cur
        g1 = g + 1
        for nb in ((x + 1, y), (x, y + 1), (x - 1, y), (x, y - 1)):
            if nb in tiles and g1 < best.get(nb, 1 << 60):
                best[nb] = g1
                parent[nb] = cur
                h = abs(nb[0] - cx) + abs(nb[1] - cy) - 1
                heapq.heappush(heap, (g1 + (h if h > 0 else 0), -g1, nb))
    if end is None:
        raise PlanError(f"no walk from {r} to a tile next to {c}")
    path = [end]
    while parent[path[-1]] is not None:
        path.append(parent[path[-1]])  # type: ignore[arg-type]
    for cell in reversed(path[:-1]):
        b.move(cell)


def transfer(b: Builder, u: Cell, v: Cell,
             oracle: RemovableOracle | None = None,
             occ: Occupancy | None = None) -> None:
    """:meth:`Builder.transfer` with the faster :func:`walk_next_to`:
    step off ``u`` if needed (first tile neighbour in the order +x, +y,
    −x, −y), walk next to ``u``, pick it up, carry it next to ``v`` within
    the remaining tiles and drop it at ``v``; ``oracle`` and the mirror
    ``occ`` (whose compiled walks are then used) follow both changes."""
    if b.robot == u:
        off = [nb for nb in neighbours(u) if nb in b.tiles]
        if not off:
                raise PlanError(f"robot stranded on {u}")
        b.move(off[0])
    walk_next_to(b, u, occ)
    b.pickup(u)
    if oracle is not None:
        oracle.picked(u)
    if occ is not None:
        occ.remove(u)
    walk_next_to(b, v, occ)
    b.dropoff(v)
    if oracle is not None:
        oracle.dropped(v)
    if occ is not None:
        occ.add(v)


# ---------------------------------------------------------------- oracle
class RemovableOracle:
    """Exact "is tile ``t`` removable?" queries without a full Tarjan pass
    per transfer in the common case.

    A query is answered, in order, by
    1. the 3×3 ring test: if the occupied 4-neighbours of ``t`` are joined
       within the ring, ``t`` is removable (sound);
    2. a cached *cut witness*: a set ``W`` of tiles that is a non-empty
       union of components of ``C∖{t}`` while some tile lies outside
       ``W ∪ {t}`` — then ``t`` is a cut tile. Witnesses are updated
       exactly on every pickup/drop (:meth:`picked`, :meth:`dropped`): a
       pickup of ``p ∈ W`` shrinks ``W`` (dropped when empty), one outside
       is harmless unless the outside becomes empty; a drop ``g`` next to
       ``W`` joins ``W`` unless it also touches the outside, which
       invalidates the witness (that drop may have closed a cycle);
    3. a lock-step BFS from each locally separated neighbour group of
       ``t``: groups that meet merge; a group class that is exhausted is
       a witness (cached), one remaining class means removable;
    4. once the lock-step work of the current step exceeds ``2n``, one
       O(n) Tarjan pass answers all further queries of the step.
    A lock-step search on a cut tile visits at most about ``k·|W|`` cells
    for ``k ≤ 4`` groups and the smallest side ``W``, so the witness it
    leaves behind is paid for once and then kept up to date in O(1) per
    transfer (per witness, for at most ``cache_size`` witnesses holding at
    most ``cache_cells`` cells in total).
    Non-cut status is never cached (a pickup can open a cycle far away).

    ``tiles`` is the planner's live tile set; call :meth:`new_step` before
    the queries of a step and :meth:`picked`/:meth:`dropped` after every
    pickup and drop.

    With ``occ`` (a :class:`heuristics.grid_kernels.Occupancy` mirror of
    ``tiles`` that the planner keeps up to date) steps 2–4 are replaced by
    one compiled articulation pass per step (:meth:`Occupancy.cut_mask`,
    O(n) at tens of nanoseconds a tile, cheaper than the interpreted
    lock-step searches it replaces); the answers are the same.
    """

    def __init__(self, tiles: set[Cell], cache_size: int = 256,
                 cache_cells: int | None = None,
                 occ: Occupancy | None = None):
        self.tiles = tiles
        self.occ = occ
        self.cache_size = cache_size
        self.cache_cells = (cache_cells if cache_cells is not None
                            else 32 * len(tiles) + 4096)
        self.wit: dict[Cell, set[Cell]] = {}
        self._cut: set[Cell] | None = None
        self.work = 0
        self.stats = {"ring": 0, "witness": 0, "lockstep": 0, "tarjan": 0}
        self._cut_version = -1

    def new_step(self) -> None:
        self._cut = None
        self.work = 0

    def is_removable(self, t: Cell) -> bool:
        tiles = self.tiles
        n = len(tiles)
        if n <= 2:
            return n == 2
        if self._cut is not None:
            return t not in self._cut
        reps = ring_groups(tiles, t)
        if len(reps) <= 1:
            self.stats["ring"] += 1
            return True
        if self.occ is not None:
            if self._cut_version != self.occ.version:
                self.stats["tarjan"] += 1
                self._cut_version = self.occ.version
            return not self.occ.is_cut(t)
        w = self.wit.pop(t, None)
        if w is not None:  # hit: move to the back (least recently used out)
            self.wit[t] = w
            self.stats["witness"] += 1
            return False
        budget = 2 * n - self.work
        if budget > 0:
            res = self._lockstep(t, reps, budget)
            if res is not None:
                self.stats["lockstep"] += 1
                return res
        self.stats["tarjan"] += 1
        self._cut = cut_tiles(tiles)
        return t not in self._cut

    def _lockstep(self, t: Cell, reps: list[Cell],
                  budget: int) -> bool | None:
        res, w, work = lockstep_split(self.tiles, t, reps, budget,
                                      witness=True)
        self.work += work
        if res is False and w is not None:
            self._store(t, w)
        return res

    def _store(self, t: Cell, w: set[Cell]) -> None:
        total = sum(len(x) for x in self.wit.values()) + len(w)
        while self.wit and (len(self.wit) >= self.cache_size
                            or total > self.cache_cells):
            total -= len(self.wit.pop(next(iter(self.wit))))
        self.wit[t] = w

    def picked(self, p: Cell) -> None:
        """Call after a pickup at ``p`` (``p`` already left ``tiles``)."""
        self._cut = None
        if not self.wit:
            return
        n = len(self.tiles)
        dead = []
        for v, w in self.wit.items():
            if v == p:
                dead.append(v)
            elif p in w:
                w.discard(p)
                if not w:
                    dead.append(v)
            elif n - len(w) - 1 <= 0:
                dead.append(v)
        for v in dead:
            del self.wit[v]

    def dropped(self, g: Cell) -> None:
        """Call after a drop at ``g`` (``g`` already in ``tiles``)."""
        self._cut = None
        if not self.wit:
            return
        tiles = self.tiles
        x, y = g
        nbs = [c for c in ((x + 1, y), (x, y + 1), (x - 1, y), (x, y - 1))
               if c in tiles]
        dead = []
        for v, w in self.wit.items():
            in_w = out_w = False
            for c in nbs:
                if c in w:
                    in_w = True
                elif c != v:
                    out_w = True
            if in_w and out_w:
                dead.append(v)
            elif in_w:
                w.add(g)
        for v in dead:
            del self.wit[v]


class CellArray:
    """A set of cells with O(1) add/remove and a numpy ``(m, 2)`` view."""

    def __init__(self, cells: Iterable[Cell], capacity: int):
        cells = list(cells)
        self.arr = np.zeros((max(capacity, len(cells), 1), 2),
                            dtype=np.int64)
        self.pos: dict[Cell, int] = {}
        self.size = 0
        for c in cells:
            self.add(c)

    def __len__(self) -> int:
        return self.size

    def __contains__(self, c: object) -> bool:
        return c in self.pos

    def add(self, c: Cell) -> None:
        if c in self.pos:
            return
        if self.size == len(self.arr):
            self.arr = np.concatenate([self.arr, np.zeros_like(self.arr)])
        self.arr[self.size] = c
        self.pos[c] = self.size
        self.size += 1

    def remove(self, c: Cell) -> None:
        i = self.pos.pop(c)
        last = self.size - 1
        if i != last:
            lc = (int(self.arr[last, 0]), int(self.arr[last, 1]))
            self.arr[i] = self.arr[last]
            self.pos[lc] = i
        self.size = last

    def view(self) -> np.ndarray:
        return self.arr[:self.size]

    def cell(self, i: int) -> Cell:
        return (int(self.arr[i, 0]), int(self.arr[i, 1]))
