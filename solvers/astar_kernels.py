"""Compiled inner loops of the A* heuristic (numba; pure Python without it).

Each kernel is a line-by-line transcription of a reference implementation
elsewhere in the package, and the tests compare them on random inputs:

* :func:`trip_L` — :class:`solvers.astar.TripMetric` (closed form);
* :func:`matching` — the trip-metric perfect matching ``Out → In`` (the
  reference is :func:`scipy.optimize.linear_sum_assignment`); a Hungarian
  algorithm in O(k³);
* :func:`far_moves` — the far term of ``count_far``;
* :func:`travel` — :func:`lower_bounds.moment.travel_moves`;
* :func:`moment` — :func:`lower_bounds.moment.moment_value` (same grid,
  same relaxation above ``grid_max`` pairs); it lives in
  :mod:`lower_bounds.moment_kernel` (``lower_bounds.marginal`` uses it
  too, and ``lower_bounds`` imports nothing of ``solvers``).

Without numba (``instances.jit.HAVE_NUMBA`` false) the same functions
run as plain Python: slower, same values.
"""

from __future__ import annotations

import numpy as np

from instances.jit import njit
from lower_bounds.moment_kernel import moment
from lower_bounds.moment_kernel import travel_1d as _travel_1d


@njit(cache=True)
def trip_L(d: int, pd: float, ml: float) -> float:
    """The trip metric ``L(d) = min_k k·pd + ml·max(d − 2k, d mod 2)``."""
    if d == 0:
        return 0.0
    odd = d % 2
    k = max(1, d // 2)
    a = pd + ml * max(d - 2, odd)
    b = k * pd + ml * max(d - 2 * k, odd)
    return a if a < b else b


@njit(cache=True)
def _hungarian(a: np.ndarray) -> float:
    """Minimum-cost perfect matching value of the square matrix ``a``."""
    k = a.shape[0]
    if k == 0:
        return 0.0
    inf = np.inf
    u = np.zeros(k + 1)
    v = np.zeros(k + 1)
    p = np.zeros(k + 1, dtype=np.int64)
    way = np.zeros(k + 1, dtype=np.int64)
    minv = np.empty(k + 1)
    used = np.zeros(k + 1, dtype=np.bool_)
    for i in range(1, k + 1):
        p[0] = i
        j0 = 0
        for j in range(k + 1):
            minv[j] = inf
            used[j] = False
        while True:
            used[j0] = True
            i0 = p[j0]
            delta = inf
            j1 = 0
            for j in range(1, k + 1):
                if not used[j]:
                    cur = a[i0 - 1, j - 1] - u[i0] - v[j]
                    if cur < minv[j]:
                        minv[j] = cur
                        way[j] = j0
                    if minv[j] < delta:
                        delta = minv[j]
                        j1 = j
            for j in range(k + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while j0:
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
    total = 0.0
    for j in range(1, k + 1):
        total += a[p[j] - 1, j - 1]
    return total


@njit(cache=True)
def matching(oxy: np.ndarray, ixy: np.ndarray, pd: float, ml: float
             ) -> float:
    """Trip-metric min-cost perfect matching between the rows of ``oxy``
    and ``ixy`` (equal counts, integer coordinates)."""
    k = oxy.shape[0]
    a = np.empty((k, k))
    for i in range(k):
        for j in range(k):
            d = abs(oxy[i, 0] - ixy[j, 0]) + abs(oxy[i, 1] - ixy[j, 1])
            a[i, j] = trip_L(d, pd, ml)
    if k == 1:
        return a[0, 0]
    if k == 2:
        return min(a[0, 0] + a[1, 1], a[0, 1] + a[1, 0])
    return _hungarian(a)


@njit(cache=True)
def far_moves(mis: np.ndarray, rx: int, ry: int) -> int:
    """``max_a g0(r, a)`` over the misplaced cells: ``d(r, a) − 1``, and 1
    for ``a = r``."""
    far = 0
    for i in range(mis.shape[0]):
        x = mis[i, 0]
        y = mis[i, 1]
        g0 = 1 if x == rx and y == ry else abs(x - rx) + abs(y - ry) - 1
        if g0 > far:
            far = g0
    return far


@njit(cache=True)
def travel(mis: np.ndarray, rx: int, ry: int, tlo_x: int, thi_x: int,
           tlo_y: int, thi_y: int) -> int:
    """:func:`lower_bounds.moment.travel_moves` for the misplaced cells
    ``mis`` and the target's bounding box."""
    if mis.shape[0] == 0:
        return 0
    lox = hix = mis[0, 0]
    loy = hiy = mis[0, 1]
    for i in range(1, mis.shape[0]):
        lox = min(lox, mis[i, 0])
        hix = max(hix, mis[i, 0])
        loy = min(loy, mis[i, 1])
        hiy = max(hiy, mis[i, 1])
    return (_travel_1d(rx, lox + 1, hix - 1, tlo_x, thi_x)
            + _travel_1d(ry, loy + 1, hiy - 1, tlo_y, thi_y))


@njit(cache=True)
def _decode(b: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Coordinates of the set bits of the little-endian bytes ``b``."""
    k = 0
    for byte in b:
        v = int(byte)
        while v:
            v &= v - 1
            k += 1
    out = np.empty((k, 2), dtype=np.int64)
    k = 0
    for j in range(b.shape[0]):
        v = int(b[j])
        bit = 0
        while v:
            if v & 1:
                out[k, 0] = xy[8 * j + bit, 0]
                out[k, 1] = xy[8 * j + bit, 1]
                k += 1
            v >>= 1
            bit += 1
    return out


@njit(cache=True)
def bounds_xy(o: np.ndarray, i: np.ndarray, rx: int, ry: int,
              m_known: float, pk: float, dp: float, ml: float, me: float,
              tlo_x: int, thi_x: int, tlo_y: int, thi_y: int,
              use_moment: bool, grid_max: int):
    """``(M, far, moment)`` for Out / In given as coordinate rows ``o`` /
    ``i`` and the robot on ``(rx, ry)``: the trip matching (``m_known``
    when ≥ 0), the far term of count_far (:func:`far_moves`) and the
    moment bound (:func:`moment`, 0 when ``use_moment`` is false or
    nothing is misplaced). Shared by both A* engines."""
    k = o.shape[0]
    m = m_known if m_known >= 0 else matching(o, i, pk + dp, ml)
    mis = np.empty((2 * k, 2), dtype=np.int64)
    mis[:k] = o
    mis[k:] = i
    far = far_moves(mis, rx, ry)
    mom = 0.0
    if use_moment and k + i.shape[0] > 0:
        X = 0
        Y = 0
        for j in range(i.shape[0]):
            X += i[j, 0]
            Y += i[j, 1]
        for j in range(k):
            X -= o[j, 0]
            Y -= o[j, 1]
        trav = travel(mis, rx, ry, tlo_x, thi_x, tlo_y, thi_y)
        mom = moment(m, X, Y, tlo_x - rx, thi_x - rx, tlo_y - ry,
                     thi_y - ry, k, i.shape[0], 0, pk, dp, ml, me, trav,
                     grid_max)
    return m, far, mom


@njit(cache=True)
def state_bounds(ob: np.ndarray, ib: np.ndarray, xy: np.ndarray, rx: int,
                 ry: int, m_known: float, pk: float, dp: float, ml: float,
                 me: float, tlo_x: int, thi_x: int, tlo_y: int, thi_y: int,
                 use_moment: bool, grid_max: int):
    """:func:`bounds_xy` for Out / In given as bitmask bytes ``ob`` /
    ``ib`` over the cell coordinates ``xy``."""
    return bounds_xy(_decode(ob, xy), _decode(ib, xy), rx, ry, m_known, pk,
                     dp, ml, me, tlo_x, thi_x, tlo_y, thi_y, use_moment,
                     grid_max)
