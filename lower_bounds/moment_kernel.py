"""The moment bound and its 1-D travel term as compiled kernels (numba;
plain Python without it).

:func:`moment` is a transcription of :func:`lower_bounds.moment.moment_value`
(same grid of stop gains, same relaxation of the two axes above
``grid_max`` pairs); ``tests/test_astar_kernels.py`` checks them equal.
Used by exact A*'s heuristic (:mod:`solvers.astar_kernels`) and by the
marginal bound (:mod:`lower_bounds.marginal`).

The grid scan is pruned exactly (:func:`_grid_min`; the tests check it
against the full scan of :func:`lower_bounds.moment.moment_value`). On the
states
an A* search evaluates (n = 12, ``bench_astar.py`` separated #0 and
two-bisector #1, 3,623 and 793 recorded calls) it takes 3.1 and 15.8 µs
per call instead of 16.5 and 70.4 µs; the exact A* phase on n = 10
instances runs 15–20 % faster with the same expansions.
"""

from __future__ import annotations

import numpy as np

from instances.jit import njit


@njit(cache=True)
def _outside(f: int, lo: int, hi: int) -> int:
    return max(lo - f, 0) + max(f - hi, 0)


@njit(cache=True)
def _axis(X: int, lo: int, hi: int, use: bool, g: int):
    """``(|F|, e, s)`` of one axis for the stop gain ``g`` (0, 0, 0 when
    the axis is relaxed): ``s`` = the moves its stops need,
    :func:`lower_bounds.moment._stop_moves`."""
    if not use:
        return 0, 0, 0
    f = X - g
    s = 0
    if g > 0:
        s = (g + 1) // 2 - 1 + max(-f, f - hi, 0)
    elif g < 0:
        s = (1 - g) // 2 - 1 + max(f, lo - f, 0)
    return abs(f), _outside(f, lo, hi), s


@njit(cache=True)
def _point(tm: float, ax: int, ay: int, F: int, e: int, base_p: int, c: int,
           pk: float, dp: float, ml: float, me: float, trav: int
           ) -> float:
    """The bound at one ``(G_x, G_y)``: min over ``L ≥ F`` of the convex
    piecewise-linear cost, at its candidate points; ``trav`` is the
    larger of the travel term and the axes' stop moves."""
    p = max(base_p, (ax + ay - c + 1) // 2)
    hand = (pk + dp) * p + dp * c
    s = max((max(ax, ay) + 1) // 2 - 1, trav)
    best = np.inf
    for kk in range(3):
        if kk == 0:
            L = float(F)
        elif kk == 1:
            L = float(max(F, s - e))
        else:
            if ml <= 0:
                continue
            L = max(float(F), (tm - hand) / ml)
        v = max(tm, hand + ml * L) + me * max(float(e), s - L)
        if v < best:
            best = v
    return best


@njit(cache=True)
def _row_floor(tm: float, ax: int, Fx: int, ex: int, aY: int, use_y: bool,
               base_p: int, c: int, pk: float, dp: float, ml: float,
               me: float) -> float:
    """A lower bound on :func:`_point` over the whole row ``G_x`` (every
    ``G_y``): the point's value is ≥ ``max(tm, hand + ml·F) + me·e`` and
    ``e ≥ e_x``; along the row ``|G_y| + |Y − G_y| ≥ |Y|``, and dropping
    the rounding of ``p`` only lowers ``hand``, so the minimum of the
    relaxed convex ``hand + ml·F`` over ``t = |G_y| ∈ [0, |Y|]`` (at
    ``0``, its kink or ``|Y|``) bounds it."""
    top = aY if use_y else 0
    kink = 2.0 * base_p - ax + c
    low = np.inf
    for j in range(3):
        if j == 0:
            t = 0.0
        elif j == 1:
            t = min(max(kink, 0.0), float(top))
        else:
            t = float(top)
        p = max(float(base_p), (ax + t - c) / 2.0)
        v = (pk + dp) * p + dp * c + ml * (Fx + top - t)
        if v < low:
            low = v
    return max(tm, low) + me * ex


@njit(cache=True)
def _grid_min(tm: float, X: int, Y: int, rxlo: int, rxhi: int, rylo: int,
              ryhi: int, use_x: bool, use_y: bool, n_out: int, n_in: int,
              c: int, pk: float, dp: float, ml: float, me: float,
              trav: int) -> float:
    """Minimum of :func:`_point` over the ``(G_x, G_y)`` grid (an axis
    with ``use_*`` false is relaxed to gain, loaded and empty terms 0).

    Exact: rows are visited in increasing order of :func:`_row_floor`
    and the scan stops once that floor reaches the best value found; a
    point is evaluated only when its cheap floor ``max(tm, hand + ml·F)
    + me·e`` is below the best. Both floors are ≤ the point values they
    skip, so the minimum is the full scan's (the tests compare it with
    :func:`lower_bounds.moment.moment_value`, which scans every point)."""
    gx_lo, gx_hi = (min(0, X, X - rxhi), max(0, X, X - rxlo)) if use_x \
        else (0, 0)
    gy_lo, gy_hi = (min(0, Y, Y - ryhi), max(0, Y, Y - rylo)) if use_y \
        else (0, 0)
    base_p = max(n_out, n_in - c, 0)
    nx = gx_hi - gx_lo + 1
    floors = np.empty(nx)
    aY = abs(Y)
    for ix in range(nx):
        gx = gx_lo + ix
        Fx, ex, _ = _axis(X, rxlo, rxhi, use_x, gx)
        floors[ix] = _row_floor(tm, abs(gx), Fx, ex, aY, use_y, base_p, c,
                                pk, dp, ml, me)
    order = np.argsort(floors)
    best = np.inf
    for oi in range(nx):
        ix = order[oi]
        if floors[ix] >= best:
            break
        gx = gx_lo + ix
        ax = abs(gx)
        Fx, ex, sx = _axis(X, rxlo, rxhi, use_x, gx)
        tx = max(trav, sx)
        for gy in range(gy_lo, gy_hi + 1):
            ay = abs(gy)
            Fy, ey, sy = _axis(Y, rylo, ryhi, use_y, gy)
            F = Fx + Fy
            e = ex + ey
            p = max(base_p, (ax + ay - c + 1) // 2)
            cheap = max(tm, (pk + dp) * p + dp * c + ml * F) + me * e
            if cheap >= best:
                continue
            v = _point(tm, ax, ay, F, e, base_p, c, pk, dp, ml, me,
                       max(tx, sy))
            if v < best:
                best = v
    return best


@njit(cache=True)
def moment(tm: float, X: int, Y: int, rxlo: int, rxhi: int, rylo: int,
           ryhi: int, n_out: int, n_in: int, c: int, pk: float, dp: float,
           ml: float, me: float, trav: int, grid_max: int) -> float:
    """:func:`lower_bounds.moment.moment_value` (same arguments, the
    ranges unpacked, ``c`` = 1 when carrying)."""
    nx = max(0, X, X - rxlo) - min(0, X, X - rxhi) + 1
    ny = max(0, Y, Y - rylo) - min(0, Y, Y - ryhi) + 1
    if nx * ny <= grid_max:
        return _grid_min(tm, X, Y, rxlo, rxhi, rylo, ryhi, True, True,
                         n_out, n_in, c, pk, dp, ml, me, trav)
    a = _grid_min(tm, X, Y, rxlo, rxhi, rylo, ryhi, True, False,
                  n_out, n_in, c, pk, dp, ml, me, trav)
    b = _grid_min(tm, X, Y, rxlo, rxhi, rylo, ryhi, False, True,
                  n_out, n_in, c, pk, dp, ml, me, trav)
    return max(a, b)


@njit(cache=True)
def travel_1d(r: int, lo: int, hi: int, e_lo: int, e_hi: int) -> int:
    """Fewest unit steps from r that reach ``≤ lo`` and ``≥ hi`` (either
    order) and end in ``[e_lo, e_hi]``: :func:`lower_bounds.moment.
    _travel_1d` compiled (used by A*'s ``travel`` and by ``marginal``)."""
    x1 = min(r, lo)
    e = max(x1, hi)
    a = (r - x1) + max(hi - x1, 0) + max(e_lo - e, 0) + max(e - e_hi, 0)
    x2 = max(r, hi)
    e = min(x2, lo)
    b = (x2 - r) + max(x2 - lo, 0) + max(e_lo - e, 0) + max(e - e_hi, 0)
    return min(a, b)
