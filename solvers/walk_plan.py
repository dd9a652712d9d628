"""Cheapest walks for a fixed sequence of trips (compiled).

A schedule is a sequence of trips: walk empty to a tile next to ``p``,
pick ``p`` up, walk loaded to a tile next to ``q``, drop at ``q``. Given
the start tiles, the robot cell and the ``(p, q)`` sequence, every
configuration along the way is fixed, so the only freedom left is *where*
the robot stands for each pickup and dropoff (a tile neighbour of the
cell, at most four choices) and the walks between consecutive stands.
:func:`plan_walks` picks all stands at once by dynamic programming over
these layers (the cost of a leg is a breadth-first distance on the
configuration of that moment, weighted by ``move_empty`` or
``move_loaded``), so for a fixed trip sequence its walks are cheapest
possible [P]: any schedule with those trips visits one stand per layer
and walks at least the distance between them.

Connectivity is *not* checked here (a pickup that disconnects the tiles
is still planned); callers replay the result in
:func:`instances.verify.verify`.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np

from instances.geometry import Cell
from instances.jit import njit
from instances.schedule import DROPOFF, MOVE, PICKUP, Op

_DX = np.array([1, 0, -1, 0], dtype=np.int64)
_DY = np.array([0, 1, 0, -1], dtype=np.int64)


@njit(cache=True)
def _bfs_to(occ, sx, sy, tx, ty, nt, dist, queue, out):
    """BFS on ``occ`` from (sx, sy); ``out[k]`` = distance to target k
    (−1 unreachable). Stops when all ``nt`` targets are reached.
    ``dist`` is all −1 on entry and on exit."""
    W, H = occ.shape
    for k in range(nt):
        out[k] = -1
    left = nt
    dist[sx, sy] = 0
    queue[0] = sx * H + sy
    head, tail = 0, 1
    while head < tail and left > 0:
        v = queue[head]
        head += 1
        x = v // H
        y = v % H
        d = dist[x, y]
        for k in range(nt):
            if out[k] < 0 and tx[k] == x and ty[k] == y:
                out[k] = d
                left -= 1
        for k in range(4):
            nx = x + _DX[k]
            ny = y + _DY[k]
            if (0 <= nx < W and 0 <= ny < H and occ[nx, ny] == 1
                    and dist[nx, ny] < 0):
                dist[nx, ny] = d + 1
                queue[tail] = nx * H + ny
                tail += 1
    for i in range(tail):
        v = queue[i]
        dist[v // H, v % H] = -1


@njit(cache=True)
def _path(occ, sx, sy, tx, ty, dist, parent, queue, out, pos):
    """Write a shortest walk (cells after the start) from (sx, sy) to
    (tx, ty) into ``out[pos:]`` as ``x·H + y``; the new position, or −1
    when there is none."""
    W, H = occ.shape
    if sx == tx and sy == ty:
        return pos
    dist[sx, sy] = 0
    parent[sx, sy] = -1
    queue[0] = sx * H + sy
    head, tail = 0, 1
    found = False
    while head < tail and not found:
        v = queue[head]
        head += 1
        x = v // H
        y = v % H
        for k in range(4):
            nx = x + _DX[k]
            ny = y + _DY[k]
            if (0 <= nx < W and 0 <= ny < H and occ[nx, ny] == 1
                    and dist[nx, ny] < 0):
                dist[nx, ny] = dist[x, y] + 1
                parent[nx, ny] = v
                queue[tail] = nx * H + ny
                tail += 1
                if nx == tx and ny == ty:
                    found = True
                    break
    res = -1
    if found:
        n = dist[tx, ty]
        v = tx * H + ty
        for i in range(n - 1, -1, -1):
            out[pos + i] = v
            v = parent[v // H, v % H]
        res = pos + n
    for i in range(tail):
        v = queue[i]
        dist[v // H, v % H] = -1
    return res


@njit(cache=True)
def _plan(occ, blocked, rx, ry, trips, tail_x, tail_y, w_empty, w_loaded,
          want_ops):
    """The DP of the module docstring. ``trips`` is (m, 4): px, py, qx,
    qy in array coordinates; ``tail_x < 0`` means no fixed final stand.
    Returns (status, walk cost, ops) with ops (k, 3): kind (0 move,
    1 pickup, 2 dropoff), x, y (empty unless ``want_ops``); status 0 ok,
    1 bad pickup or dropoff cell, 2 no walk."""
    W, H = occ.shape
    m = trips.shape[0]
    L = 2 * m + 2  # layer 0: robot; 2k+1: pickup stand; 2k+2: drop stand
    lx = np.full((L, 4), -1, dtype=np.int64)
    ly = np.full((L, 4), -1, dtype=np.int64)
    ln = np.zeros(L, dtype=np.int64)
    arg = np.full((L, 4), -1, dtype=np.int64)
    dsel = np.full((L, 4), -1, dtype=np.int64)
    dp = np.full((L, 4), np.inf)
    lx[0, 0] = rx
    ly[0, 0] = ry
    ln[0] = 1
    dp[0, 0] = 0.0
    work = occ.copy()
    dist = np.full((W, H), -1, dtype=np.int64)
    parent = np.empty((W, H), dtype=np.int64)
    queue = np.empty(W * H, dtype=np.int64)
    tx = np.empty(4, dtype=np.int64)
    ty = np.empty(4, dtype=np.int64)
    dd = np.empty(4, dtype=np.int64)
    last = 0
    for k in range(m + 1):
        for half in range(2):
            if k == m and half == 1:
                break
            lay = 2 * k + 1 + half
            if k == m:
                if tail_x < 0:
                    break
                ln[lay] = 1
                lx[lay, 0] = tail_x
                ly[lay, 0] = tail_y
                wgt = w_empty
            else:
                cx = trips[k, 0] if half == 0 else trips[k, 2]
                cy = trips[k, 1] if half == 0 else trips[k, 3]
                if half == 0:
                    if work[cx, cy] != 1:
                        return 1, 0.0, np.empty((0, 3), dtype=np.int64)
                    wgt = w_empty
                else:
                    if work[cx, cy] != 0 or blocked[cx, cy]:
                        return 1, 0.0, np.empty((0, 3), dtype=np.int64)
                    wgt = w_loaded
                c = 0
                for d in range(4):
                    nx = cx + _DX[d]
                    ny = cy + _DY[d]
                    if 0 <= nx < W and 0 <= ny < H and work[nx, ny] == 1:
                        lx[lay, c] = nx
                        ly[lay, c] = ny
                        c += 1
                ln[lay] = c
                if c == 0:
                    return 2, 0.0, np.empty((0, 3), dtype=np.int64)
            prev = lay - 1
            for t in range(ln[lay]):
                tx[t] = lx[lay, t]
                ty[t] = ly[lay, t]
            for s in range(ln[prev]):
                if dp[prev, s] == np.inf:
                    continue
                _bfs_to(work, lx[prev, s], ly[prev, s], tx, ty, ln[lay],
                        dist, queue, dd)
                for t in range(ln[lay]):
                    if dd[t] < 0:
                        continue
                    v = dp[prev, s] + wgt * dd[t]
                    if v < dp[lay, t]:
                        dp[lay, t] = v
                        arg[lay, t] = s
                        dsel[lay, t] = dd[t]
            ok = False
            for t in range(ln[lay]):
                if dp[lay, t] < np.inf:
                    ok = True
            if not ok:
                return 2, 0.0, np.empty((0, 3), dtype=np.int64)
            last = lay
            if k < m:
                if half == 0:
                    work[trips[k, 0], trips[k, 1]] = 0
                else:
                    work[trips[k, 2], trips[k, 3]] = 1
    # backtrack the cheapest stand per layer
    choice = np.zeros(last + 1, dtype=np.int64)
    best = 0
    for t in range(ln[last]):
        if dp[last, t] < dp[last, best]:
            best = t
    choice[last] = best
    if not want_ops:
        return 0, dp[last, best], np.empty((0, 3), dtype=np.int64)
    total = 0
    for lay in range(last, 0, -1):
        total += dsel[lay, choice[lay]]
        choice[lay - 1] = arg[lay, choice[lay]]
    n_ops = total + 2 * m
    cells = np.empty(total, dtype=np.int64)
    ops = np.empty((n_ops, 3), dtype=np.int64)
    work[:, :] = occ
    pos = 0
    o = 0
    for lay in range(1, last + 1):
        a = choice[lay - 1]
        b = choice[lay]
        start = pos
        pos = _path(work, lx[lay - 1, a], ly[lay - 1, a], lx[lay, b],
                    ly[lay, b], dist, parent, queue, cells, pos)
        if pos < 0:
            return 2, 0.0, np.empty((0, 3), dtype=np.int64)
        for i in range(start, pos):
            ops[o, 0] = 0
            ops[o, 1] = cells[i] // H
            ops[o, 2] = cells[i] % H
            o += 1
        k = (lay - 1) // 2
        if k < m:
            if lay % 2 == 1:
                ops[o, 0] = 1
                ops[o, 1] = trips[k, 0]
                ops[o, 2] = trips[k, 1]
                work[trips[k, 0], trips[k, 1]] = 0
            else:
                ops[o, 0] = 2
                ops[o, 1] = trips[k, 2]
                ops[o, 2] = trips[k, 3]
                work[trips[k, 2], trips[k, 3]] = 1
            o += 1
    return 0, dp[last, best], ops[:o]


_KIND = (MOVE, PICKUP, DROPOFF)


class WalkPlan:
    """The cheapest walks for a trip sequence: ``walk_cost`` (weighted
    moves, the tail walk included) at once, the operations on demand."""

    __slots__ = ("_args", "_x0", "_y0", "walk_cost")

    def __init__(self, walk_cost: float, args: tuple, x0: int, y0: int):
        self.walk_cost = walk_cost
        self._args, self._x0, self._y0 = args, x0, y0

    def ops(self) -> list[Op]:
        status, _c, ops = _plan(*self._args, True)
        assert status == 0
        x0, y0 = self._x0, self._y0
        return [Op(_KIND[k], x + x0, y + y0) for k, x, y in ops.tolist()]


def plan(tiles: Collection[Cell], robot: Cell,
         trips: Sequence[tuple[Cell, Cell]], *, w_empty: float = 1.0,
         w_loaded: float = 1.0, tail: Cell | None = None,
         obstacles: Collection[Cell] = ()) -> WalkPlan | None:
    """:func:`plan_walks` in two steps: the cost of the cheapest walks
    now (no operations built), the operations by :meth:`WalkPlan.ops`
    (the DP is run again then; callers that reject most plans on cost
    save the backtracking and the operation objects)."""
    xs = [c[0] for c in tiles]
    ys = [c[1] for c in tiles]
    xs.append(robot[0])
    ys.append(robot[1])
    for p, q in trips:
        xs += (p[0], q[0])
        ys += (p[1], q[1])
    if tail is not None:
        xs.append(tail[0])
        ys.append(tail[1])
    x0, y0 = min(xs) - 1, min(ys) - 1
    W, H = max(xs) - x0 + 2, max(ys) - y0 + 2
    occ = np.zeros((W, H), dtype=np.uint8)
    n = len(tiles)
    occ[np.array(xs[:n], dtype=np.int64) - x0,
        np.array(ys[:n], dtype=np.int64) - y0] = 1
    blocked = np.zeros((W, H), dtype=np.uint8)
    for x, y in obstacles:
        if 0 <= x - x0 < W and 0 <= y - y0 < H:
            blocked[x - x0, y - y0] = 1
    return plan_grid(occ, blocked, (x0, y0), robot, trips, w_empty=w_empty,
                     w_loaded=w_loaded, tail=tail)


def plan_grid(occ: np.ndarray, blocked: np.ndarray, origin: tuple[int, int],
              robot: Cell, trips: Sequence[tuple[Cell, Cell]], *,
              w_empty: float = 1.0, w_loaded: float = 1.0,
              tail: Cell | None = None) -> WalkPlan | None:
    """:func:`plan` on a given occupancy grid: ``occ[x − x0, y − y0]`` is
    1 on the tiles, ``blocked`` 1 on the obstacles, ``origin = (x0, y0)``;
    every cell of ``trips``, ``robot`` and ``tail`` must lie on the grid.
    ``occ`` is not changed, and must not be until :meth:`WalkPlan.ops`
    has been called."""
    x0, y0 = origin
    arr = np.array([(p[0] - x0, p[1] - y0, q[0] - x0, q[1] - y0)
                    for p, q in trips], dtype=np.int64).reshape(-1, 4)
    tx, ty = (-1, -1) if tail is None else (tail[0] - x0, tail[1] - y0)
    args = (occ, blocked, robot[0] - x0, robot[1] - y0, arr, tx, ty,
            float(w_empty), float(w_loaded))
    status, walk_cost, _ops = _plan(*args, False)
    if status != 0:
        return None
    return WalkPlan(float(walk_cost), args, x0, y0)


def plan_walks(tiles: Collection[Cell], robot: Cell,
               trips: Sequence[tuple[Cell, Cell]], *,
               w_empty: float = 1.0, w_loaded: float = 1.0,
               tail: Cell | None = None,
               obstacles: Collection[Cell] = ()) -> list[Op] | None:
    """Operations for ``trips`` from ``(tiles, robot)`` with the cheapest
    stands and walks (module docstring); with ``tail``, the walk ends on
    that cell after the last dropoff (on the final tiles). None when some
    pickup cell holds no tile, a dropoff cell is taken or an obstacle, or
    a walk does not exist. Connectivity is not checked."""
    wp = plan(tiles, robot, trips, w_empty=w_empty, w_loaded=w_loaded,
              tail=tail, obstacles=obstacles)
    return None if wp is None else wp.ops()
