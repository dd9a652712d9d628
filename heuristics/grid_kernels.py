"""Walking distances on a tile occupancy array, compiled (numba).

:class:`Occupancy` mirrors a tile set as a 2-D array over a bounding box
that grows on demand; :meth:`Occupancy.carry_len` equals
:func:`heuristics.local.carry_len` (a compiled breadth-first search) and
:meth:`Occupancy.walk` is the walk of :func:`heuristics.local.walk_next_to`
(the same A*, compiled); both are tested against those references on
random shapes. They make GLC and MWPMexpand affordable on thousands of
tiles.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable

import numpy as np

from instances.geometry import Cell
from instances.jit import njit


@njit(cache=True)
def _carry_bfs(occ: np.ndarray, tx: int, ty: int, gx: int, gy: int,
               limit: int, dist: np.ndarray, queue: np.ndarray) -> int:
    """BFS on ``occ`` without cell (tx, ty) from its tile neighbours to a
    tile neighbour of (gx, gy); −1 when none is within ``limit`` (< 0: no
    limit). ``dist`` (all −1 on entry and on exit) and ``queue`` are
    scratch arrays of ``occ``'s size."""
    W, H = occ.shape
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    head = 0
    tail = 0
    for k in range(4):
        x = tx + dxs[k]
        y = ty + dys[k]
        if 0 <= x < W and 0 <= y < H and occ[x, y] and dist[x, y] < 0:
            dist[x, y] = 0
            queue[tail] = x * H + y
            tail += 1
    found = -1
    while head < tail:
        v = queue[head]
        head += 1
        x = v // H
        y = v % H
        d = dist[x, y]
        if limit >= 0 and d > limit:
            break
        if abs(x - gx) + abs(y - gy) == 1:
            found = d
            break
        for k in range(4):
            nx = x + dxs[k]
            ny = y + dys[k]
            if (0 <= nx < W and 0 <= ny < H and occ[nx, ny]
                    and dist[nx, ny] < 0 and not (nx == tx and ny == ty)):
                dist[nx, ny] = d + 1
                queue[tail] = nx * H + ny
                tail += 1
    for i in range(tail):  # reset the scratch array
        v = queue[i]
        dist[v // H, v % H] = -1
    return found


@njit(cache=True)
def _walk_astar(occ: np.ndarray, rx: int, ry: int, cx: int, cy: int,
                best: np.ndarray, parent: np.ndarray, touched: np.ndarray
                ) -> np.ndarray:
    """:func:`heuristics.local.walk_next_to`'s A* (same keys, same order,
    hence the same walk) from (rx, ry) to a tile next to (cx, cy): the
    cells after the start, encoded ``x·H + y``; ``[-1]`` when there is no
    walk. ``best`` (all −1), ``parent`` and ``touched`` are scratch."""
    W, H = occ.shape
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    nt = 0
    best[rx, ry] = 0
    parent[rx, ry] = -1
    touched[nt] = rx * H + ry
    nt += 1
    hr = abs(rx - cx) + abs(ry - cy) - 1
    heap = [(hr if hr > 0 else 0, 0, rx, ry)]
    end = -1
    while len(heap) > 0:
        _f, ng, x, y = heapq.heappop(heap)
        g = -ng
        if g > best[x, y]:
            continue
        if abs(x - cx) + abs(y - cy) == 1:
            end = x * H + y
            break
        g1 = g + 1
        for k in range(4):
            nx = x + dxs[k]
            ny = y + dys[k]
            if not (0 <= nx < W and 0 <= ny < H) or not occ[nx, ny]:
                continue
            old = best[nx, ny]
            if old < 0 or g1 < old:
                if old < 0:
                    touched[nt] = nx * H + ny
                    nt += 1
                best[nx, ny] = g1
                parent[nx, ny] = x * H + y
                h = abs(nx - cx) + abs(ny - cy) - 1
                heapq.heappush(heap, (g1 + (h if h > 0 else 0), -g1, nx, ny))
    if end < 0:
        out = np.full(1, -1, dtype=np.int64)
    else:
        k = 0
        v = end
        while parent[v // H, v % H] >= 0:
            k += 1
            v = parent[v // H, v % H]
        out = np.empty(k, dtype=np.int64)
        v = end
        for i in range(k - 1, -1, -1):
            out[i] = v
            v = parent[v // H, v % H]
    for i in range(nt):
        v = touched[i]
        best[v // H, v % H] = -1
    return out


class Occupancy:
    """A tile set as a ``uint8`` array over a box that grows on demand."""

    def __init__(self, cells: Iterable[Cell], margin: int = 2):
        cells = list(cells)
        self.margin = margin
        xs = [c[0] for c in cells] or [0]
        ys = [c[1] for c in cells] or [0]
        self._alloc(min(xs), min(ys), max(xs), max(ys))
        for c in cells:
            self.occ[c[0] - self.x0, c[1] - self.y0] = 1

    def _alloc(self, x0: int, y0: int, x1: int, y1: int) -> None:
        m = self.margin
        self.x0, self.y0 = x0 - m, y0 - m
        w, h = x1 - x0 + 1 + 2 * m, y1 - y0 + 1 + 2 * m
        self.occ = np.zeros((w, h), dtype=np.uint8)
        self.dist = np.full((w, h), -1, dtype=np.int64)
        self.queue = np.empty(w * h, dtype=np.int64)
        self.parent = np.empty((w, h), dtype=np.int64)

    def _fit(self, c: Cell) -> None:
        x, y = c[0] - self.x0, c[1] - self.y0
        W, H = self.occ.shape
        if 0 <= x < W and 0 <= y < H:
            return
        old, ox, oy = self.occ, self.x0, self.y0
        x0, y0 = min(ox, c[0]), min(oy, c[1])
        x1, y1 = max(ox + W - 1, c[0]), max(oy + H - 1, c[1])
        self.margin = max(self.margin, (x1 - x0 + y1 - y0) // 4)
        self._alloc(x0, y0, x1, y1)
        self.occ[ox - self.x0:ox - self.x0 + W,
                 oy - self.y0:oy - self.y0 + H] = old

    def add(self, c: Cell) -> None:
        self._fit(c)
        self.occ[c[0] - self.x0, c[1] - self.y0] = 1

    def remove(self, c: Cell) -> None:
        self.occ[c[0] - self.x0, c[1] - self.y0] = 0

    def carry_len(self, t: Cell, g: Cell, limit: int | None = None
                  ) -> int | None:
        """:func:`heuristics.local.carry_len` of the mirrored tiles."""
        if limit is not None and limit < 0:
            return None
        self._fit(g)
        self._fit(t)
        d = _carry_bfs(self.occ, t[0] - self.x0, t[1] - self.y0,
                       g[0] - self.x0, g[1] - self.y0,
                       -1 if limit is None else limit, self.dist,
                       self.queue)
        return None if d < 0 else int(d)

    def walk(self, r: Cell, c: Cell) -> list[Cell] | None:
        """The walk of :func:`heuristics.local.walk_next_to` from ``r`` to
        a tile next to ``c`` (cells after ``r``), or None."""
        self._fit(c)
        out = _walk_astar(self.occ, r[0] - self.x0, r[1] - self.y0,
                          c[0] - self.x0, c[1] - self.y0, self.dist,
                          self.parent, self.queue)
        if len(out) and out[0] < 0:
            return None
        H = self.occ.shape[1]
        x0, y0 = self.x0, self.y0
        return [(v // H + x0, v % H + y0) for v in out.tolist()]
