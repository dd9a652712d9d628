"""The moment bound and its 1-D travel term as compiled kernels (numba;
plain Python without it).

:func:`moment` is a transcription of :func:`lower_bounds.moment.moment_value`
(same grid of stop gains, same relaxation of the two axes above
``grid_max`` pairs); ``tests/test_astar_kernels.py`` checks them equal.
Used by exact A*'s heuristic (:mod:`solvers.astar_kernels`) and by the
marginal bound (:mod:`lower_bounds.marginal`).
"""

from __future__ import annotations

import numpy as np

from instances.jit import njit


@njit(cache=True)
def _outside(f: int, lo: int, hi: int) -> int:
    return max(lo - f, 0) + max(f - hi, 0)


@njit(cache=True)
def _axis(X: int, lo: int, hi: int, use: bool, g: int):
    """``(|F|, e)`` of one axis for the stop gain ``g`` (0, 0 when the
    axis is relaxed)."""
    if not use:
        return 0, 0
    f = X - g
    return abs(f), _outside(f, lo, hi)


@njit(cache=True)
def _grid_min(tm: float, X: int, Y: int, rxlo: int, rxhi: int, rylo: int,
              ryhi: int, use_x: bool, use_y: bool, n_out: int, n_in: int,
              c: int, pk: float, dp: float, ml: float, me: float,
              trav: int) -> float:
    gx_lo, gx_hi = (min(0, X, X - rxhi), max(0, X, X - rxlo)) if use_x \
        else (0, 0)
    gy_lo, gy_hi = (min(0, Y, Y - ryhi), max(0, Y, Y - rylo)) if use_y \
        else (0, 0)
    base_p = max(n_out, n_in - c, 0)
    best = np.inf
    for gx in range(gx_lo, gx_hi + 1):
        ax = abs(gx)
        Fx, ex = _axis(X, rxlo, rxhi, use_x, gx)
        for gy in range(gy_lo, gy_hi + 1):
            ay = abs(gy)
            Fy, ey = _axis(Y, rylo, ryhi, use_y, gy)
            p = max(base_p, (ax + ay - c + 1) // 2)
            hand = (pk + dp) * p + dp * c
            F = Fx + Fy
            e = ex + ey
            s = max((max(ax, ay) + 1) // 2 - 1, trav)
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
