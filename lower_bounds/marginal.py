"""The marginal bound: the exact optimum of a relaxation that keeps the
robot's cell, what it knows of its four neighbour cells, and the tiles'
row and column counts (new in tilemover; proof below).

*The abstraction.* A state (C, r, carrying) maps to

    σ = (row, col, r, k, β)

with ``row[y] = |{c ∈ C : c_y = y}|`` and ``col[x]`` likewise (the
carried tile is not counted), the robot cell r, k = carrying, and for
each side s ∈ {above, below, left, right} of r a value ``β(s) ∈ {0, 1,
?}``: known empty, known tile, or not known. Abstract operations:

* *move* toward s: needs "s may hold a tile" (below); the robot moves,
  the side it came from becomes 1 (it stood on a tile) and the other
  three sides become ?;
* *pickup* from s (not carrying): needs "s may hold a tile"; one tile
  leaves the row and the column of that cell, which must not split the
  support (a row or column may only empty at the top or bottom, since C
  stays connected and so has contiguous rows and columns); β(s) = 0;
* *dropoff* on s (carrying): needs β(s) ≠ 1; adds one tile to that row
  and column; β(s) = 1;
* goal: the counts are T's, not carrying; weights as in the real model.

"s may hold a tile" means β(s) = 1, or β(s) = ? and the row (column) of
that cell is non-empty and the robot's row (column) has room for it: for
left/right, ``row[r_y] ≥ 2 + #{left/right sides known 1}`` (the robot's
tile, the known ones and this one), likewise for above/below with
``col[r_x]``.

*Proof [P].* Map a real schedule step by step, with β starting at the
real occupancy of the four sides and updated as above. By induction
every known β(s) equals the real occupancy of that side: it was read
from the real state, and while the robot stays on its cell only its own
pickups and dropoffs change those cells, exactly as β records. So each
real operation satisfies the abstract precondition: a real tile on side
s with β(s) = ? lies in a non-empty row/column and, with the robot's
tile and the known tiles of that row/column, is counted there; a real
drop needs an empty cell, so β(s) ≠ 1. Counts change exactly as in the
real state, and real connectivity after a pickup implies contiguity.
Hence every schedule maps to an abstract path of the same weight and
the abstract optimum is ≤ the real one, for every cost model with
non-negative weights and from every state (carrying included). None is
declined.

*What it charges.* The abstraction forgets where a tile sits inside its
row and column but keeps the robot's local situation: a stop gains at
most one unit per side toward the target (a side alternates between
tile and hole), a gaining drop needs a hole on the side ahead, and the
robot walks on tiles one cell per move, so after carrying tiles forward
it must climb back, one move per row or column, to the rows and columns
that still have tiles to give: the empty walks back that the matching
and moment bounds do not see. The tests check the two shapes of
``moment.py``: a two-wide band of width w shifted one row gets exactly its
optimum 3w − 1 (≈ 1.5× its matching), and the 3-tile caterpillar, which
crawls at about its matching cost, is not overcharged (19 = OPT).

*Search.* A* over σ (with re-opening) under two admissible heuristics
computed from the marginals and r alone, the larger of which is a
state's key. First, :func:`_h_value`: ``W`` = the 1-D earth-mover
distances between the current row and column counts (the carried tile
at r) and T's, summed over the two axes (an operation moves one tile one
cell along one axis, so it lowers W by ≤ 1); at least ``a`` pickups
(tiles counted on rows or columns with a surplus must leave) and ``b``
drops (deficits), drops = pickups + k; so the rest costs ≥ ``pk·p +
dp·(p + k) + min(ml, (pk + dp)/2)·(W − 2p − k)⁺`` with ``p = max(a, b −
k)``, and ≥ ``min(ml, pk, dp)·W``; also ≥ ``min(me, ml)`` times the moves
needed to come next to the extreme rows and columns whose counts differ
and end on T's rows and columns (a count changes only by an operation
next to the robot). Second, the moment–stop bound of
:mod:`lower_bounds.moment` (the compiled :func:`lower_bounds.moment_kernel.
moment`) with the first value as its trip term: each step of its proof
holds in the abstraction too (an operation gains ≤ 1 on one axis; a
side's pickups and drops alternate, because a pickup leaves β = 0 and a
drop β = 1, so a stop gains ≤ 2 per axis, and ≤ 1 on a side the robot came
from or leaves to, since a move sets that side to 1 and needs it
non-zero (step 2′); loaded moves carry the tile;
the robot ends on T's rows and columns), so it is admissible there; its
values are cached on the scalars they depend on. When the expansion
budget runs out, or a state would leave the 128-cell coordinate window
of the packed keys, the search stops and returns the current minimum key: with
admissible keys and re-opening, some state of an optimal abstract path
is open with its optimal g, so this minimum is ≤ the abstract optimum
and the value stays valid (only weaker). :func:`marginal_py` is a plain
reference (first heuristic only); the tests check that both give the
same optimum. Inputs above :data:`MAX_TILES` tiles are declined
(``None``): a packed key holds compositions of at most 16 tiles. The
relaxation is blind to configurations with the same marginals (S → Z
tetromino: value 0).

Measured (``benchmarks/bench_bounds.py --marginal``, OPT from exact
A*): on separated / two-bisector / overlap instances n = 6 and 8 it is
strictly above every other registered bound on most instances; the
search is exact up to n ≈ 8 in well under a second and mostly ends on
the budget at n = 10 (≈ 2 s per call).
"""

from __future__ import annotations

import heapq
from collections import Counter

import numpy as np

from instances.cost import CostModel
from instances.geometry import Cell
from instances.instance import Instance
from instances.jit import njit
from lower_bounds.moment import GRID_MAX
from lower_bounds.moment_kernel import moment as _moment
from lower_bounds.moment_kernel import travel_1d as _travel_1d
from lower_bounds.state import State, resolve

#: Larger inputs are declined (the packed key's compositions hold 16).
MAX_TILES = 16
#: Default expansion budget of one search.
BUDGET = 200_000
#: Coordinates are shifted into [0, WINDOW) for the packed key.
WINDOW = 128
#: Expansion budget of the pure-Python fallback for inputs spread wider
#: than the packed key's window.
SPREAD_BUDGET = 2_000

_A, _B, _L, _R = 1, 2, 4, 8
# Sides: (bit, dx, dy, opposite bit).
_SIDES = ((_A, 0, 1, _B), (_B, 0, -1, _A), (_L, -1, 0, _R), (_R, 1, 0, _L))


# ------------------------------------------------------------- reference
def _hist(vals) -> tuple[int, tuple[int, ...]]:
    cc = Counter(vals)
    lo = min(cc)
    return lo, tuple(cc.get(v, 0) for v in range(lo, max(cc) + 1))


def _w1_py(lo: int, cnt: tuple[int, ...], extra: int | None, tlo: int,
           tcnt: tuple[int, ...]) -> tuple[int, int, int, int, int]:
    """``(W, pos, neg, dlo, dhi)``: the earth-mover distance between the
    histogram (plus one tile at ``extra``) and the target's, the surplus
    and deficit ``Σ (cnt − T)⁺``, ``Σ (T − cnt)⁺`` without the extra tile,
    and the lowest / highest coordinate where the counts differ (``dlo >
    dhi`` if nowhere)."""
    a: dict[int, int] = {}
    for i, c in enumerate(cnt):
        a[lo + i] = c
    for i, c in enumerate(tcnt):
        a[tlo + i] = a.get(tlo + i, 0) - c
    pos = sum(v for v in a.values() if v > 0)
    neg = -sum(v for v in a.values() if v < 0)
    diff = [v for v, c in a.items() if c != 0]
    dlo, dhi = (min(diff), max(diff)) if diff else (1, 0)
    if extra is not None:
        a[extra] = a.get(extra, 0) + 1
    s = run = 0
    for v in range(min(a), max(a) + 1):
        run += a.get(v, 0)
        s += abs(run)
    return s, pos, neg, dlo, dhi


@njit(cache=True)
def _h_value(w: int, a: int, b: int, k: int, trav: int, me: float,
             ml: float, pk: float, dp: float) -> float:
    """Admissible heuristic from the marginals: ``w`` = W_row + W_col,
    ``a`` / ``b`` = most surplus / deficit over the two axes, k =
    carrying, ``trav`` = moves the robot needs to come next to the extreme
    rows and columns whose counts differ and end on T's rows and columns.
    Every tile counted on a surplus row must be picked up to leave it (≥ a
    pickups), every deficit cell needs a drop (≥ b drops), drops = pickups
    + k, and each operation gains ≤ 1 of w; a unit beyond those operations
    costs ≥ min(loaded move, half a pickup + drop). A count changes only
    by a pickup or drop next to the robot, and a move changes one
    coordinate by one."""
    p = max(a, b - k)
    d = p + k
    c2 = min(ml, 0.5 * (pk + dp))
    cv = min(ml, min(pk, dp))
    v = max(cv * w, pk * p + dp * d + c2 * max(0, w - p - d))
    return max(v, min(me, ml) * trav)


def _get(lo: int, cnt: tuple[int, ...], v: int) -> int:
    i = v - lo
    return cnt[i] if 0 <= i < len(cnt) else 0


def _add(lo: int, cnt: tuple[int, ...], v: int, d: int
         ) -> tuple[int, tuple[int, ...]] | None:
    """Add ``d = ±1`` at coordinate v; None if the support would split."""
    i = v - lo
    n = len(cnt)
    if d > 0:
        if i == n:
            return lo, (*cnt, 1)
        if i == -1:
            return lo - 1, (1, *cnt)
        return lo, (*cnt[:i], cnt[i] + 1, *cnt[i + 1:])
    c = cnt[i] - 1
    if c > 0:
        return lo, (*cnt[:i], c, *cnt[i + 1:])
    if i == n - 1:
        return lo, cnt[:i]
    if i == 0:
        return lo + 1, cnt[1:]
    return None


def _can_one(rlo, rc, clo, cc, x, y, known, val, bit) -> bool:
    """Can side ``bit`` hold a tile (known, or free and consistent)?"""
    if known & bit:
        return bool(val & bit)
    if bit & (_A | _B):
        nb = _get(rlo, rc, y + 1 if bit == _A else y - 1)
        ones = bool(val & _A) + bool(val & _B)
        cap = _get(clo, cc, x) - 1
    else:
        nb = _get(clo, cc, x - 1 if bit == _L else x + 1)
        ones = bool(val & _L) + bool(val & _R)
        cap = _get(rlo, rc, y) - 1
    return nb > 0 and ones + 1 <= cap


def _local_bits(tiles, x: int, y: int) -> int:
    return ((_A if (x, y + 1) in tiles else 0)
            | (_B if (x, y - 1) in tiles else 0)
            | (_L if (x - 1, y) in tiles else 0)
            | (_R if (x + 1, y) in tiles else 0))


def marginal_py(tiles: frozenset[Cell], robot: Cell, carrying: bool,
                target: frozenset[Cell], cost: CostModel,
                budget: int = BUDGET) -> tuple[float, bool, int]:
    """Reference A* over the abstraction: ``(value, exact, expanded)``.

    ``exact`` is False when the budget stopped the search; ``value`` is
    then the minimum f of the open list (still a lower bound)."""
    me, ml = cost.move_empty, cost.move_loaded
    pk, dp = cost.pickup, cost.dropoff
    rlo, rc = _hist(c[1] for c in tiles)
    clo, cc = _hist(c[0] for c in tiles)
    trlo, trc = _hist(c[1] for c in target)
    tclo, tcc = _hist(c[0] for c in target)
    x, y = robot
    s0 = (rlo, rc, clo, cc, x, y, int(carrying), 15,
          _local_bits(tiles, x, y))

    def h(s: tuple) -> float:
        rlo, rc, clo, cc, x, y, k, _, _ = s
        wr, pr, nr, rdl, rdh = _w1_py(rlo, rc, y if k else None, trlo, trc)
        wc, pc, nc, cdl, cdh = _w1_py(clo, cc, x if k else None, tclo, tcc)
        trav = 0
        if rdl <= rdh:
            trav += _travel_1d(y, rdl + 1, rdh - 1, trlo,
                               trlo + len(trc) - 1)
        if cdl <= cdh:
            trav += _travel_1d(x, cdl + 1, cdh - 1, tclo,
                               tclo + len(tcc) - 1)
        return _h_value(wr + wc, max(pr, pc), max(nr, nc), k, trav, me, ml,
                        pk, dp)

    g = {s0: 0.0}
    heap = [(h(s0), 0.0, s0)]
    expanded = 0
    while heap:
        f, nd0, s = heapq.heappop(heap)
        d = -nd0
        if d > g[s]:
            continue
        rlo, rc, clo, cc, x, y, k, known, val = s
        if not k and (rlo, rc, clo, cc) == (trlo, trc, tclo, tcc):
            return d, True, expanded
        expanded += 1
        if expanded > budget:
            return f, False, expanded
        wm = ml if k else me
        succ: list[tuple[float, tuple]] = []
        for bit, dx, dy, opp in _SIDES:
            tx, ty = x + dx, y + dy
            one = _can_one(rlo, rc, clo, cc, x, y, known, val, bit)
            if one:                              # move onto that tile
                succ.append((wm, (rlo, rc, clo, cc, tx, ty, k, opp, opp)))
            if not k and one:                    # pickup
                r2 = _add(rlo, rc, ty, -1)
                c2 = _add(clo, cc, tx, -1)
                if r2 is not None and c2 is not None:
                    succ.append((pk, (*r2, *c2, x, y, 1, known | bit,
                                      val & ~bit)))
            elif k and not (known & val & bit):  # dropoff
                r2 = _add(rlo, rc, ty, 1)
                c2 = _add(clo, cc, tx, 1)
                succ.append((dp, (*r2, *c2, x, y, 0, known | bit,
                                  val | bit)))
        for w, t in succ:
            nd = d + w
            if nd < g.get(t, float("inf")) - 1e-12:
                g[t] = nd
                heapq.heappush(heap, (nd + h(t), -nd, t))
    return float("inf"), True, expanded


# ---------------------------------------------------------------- kernel
# Key layout (61 bits): rmask 0-14, cmask 15-29, rlo 30-36, clo 37-43,
# x − clo 44-47, y − rlo 48-51, known 52-55, values 56-59, k 60. A
# composition of m tiles into contiguous parts is stored as m − 1 bits:
# bit j set iff tile j closes its part (the last tile always does).

@njit(cache=True)
def _decode(mask: int, m: int, out: np.ndarray) -> int:
    n = 0
    c = 0
    for j in range(m):
        c += 1
        if j == m - 1 or (mask >> j) & 1:
            out[n] = c
            n += 1
            c = 0
    return n


@njit(cache=True)
def _encode(cnt: np.ndarray, n: int) -> int:
    mask = 0
    s = 0
    for i in range(n - 1):
        s += cnt[i]
        mask |= 1 << (s - 1)
    return mask


@njit(cache=True)
def _w1(lo: int, cnt: np.ndarray, n: int, extra: int, tlo: int,
        tcnt: np.ndarray, tn: int) -> tuple[int, int, int, int, int]:
    """Kernel of :func:`_w1_py` (``extra`` < 0: none)."""
    a = min(lo, tlo)
    b = max(lo + n, tlo + tn)
    if extra >= 0:
        a = min(a, extra)
        b = max(b, extra + 1)
    s = 0
    run = 0
    pos = 0
    neg = 0
    dlo = 1
    dhi = 0
    for v in range(a, b):
        diff = 0
        i = v - lo
        if 0 <= i < n:
            diff += cnt[i]
        j = v - tlo
        if 0 <= j < tn:
            diff -= tcnt[j]
        if diff > 0:
            pos += diff
        else:
            neg -= diff
        if diff != 0:
            if dlo > dhi:
                dlo = v
            dhi = v
        run += diff
        if v == extra:
            run += 1
        s += abs(run)
    return s, pos, neg, dlo, dhi


@njit(cache=True)
def _kterms(rlo: int, rc: np.ndarray, rn: int, clo: int, cc: np.ndarray,
            cn: int, x: int, y: int, k: int, trlo: int, trc: np.ndarray,
            tclo: int, tcc: np.ndarray):
    """``(W, a, b, trav)`` of :func:`_h_value` for one abstract state:
    the earth-mover distance of the counts, the pickups and drops they
    force, and the moves to the extreme rows and columns to change."""
    ex = x if k else -1
    ey = y if k else -1
    trn = trc.shape[0]
    tcn = tcc.shape[0]
    wr, pr, nr, rdl, rdh = _w1(rlo, rc, rn, ey, trlo, trc, trn)
    wc, pc, nc, cdl, cdh = _w1(clo, cc, cn, ex, tclo, tcc, tcn)
    trav = 0
    if rdl <= rdh:
        trav += _travel_1d(y, rdl + 1, rdh - 1, trlo, trlo + trn - 1)
    if cdl <= cdh:
        trav += _travel_1d(x, cdl + 1, cdh - 1, tclo, tclo + tcn - 1)
    return wr + wc, max(pr, pc), max(nr, nc), trav


@njit(cache=True)
def _kh(rlo: int, rc: np.ndarray, rn: int, clo: int, cc: np.ndarray,
        cn: int, x: int, y: int, k: int, trlo: int, trc: np.ndarray,
        tclo: int, tcc: np.ndarray, me: float, ml: float, pk: float,
        dp: float) -> float:
    w, a, b, trav = _kterms(rlo, rc, rn, clo, cc, cn, x, y, k, trlo, trc,
                            tclo, tcc)
    return _h_value(w, a, b, k, trav, me, ml, pk, dp)


@njit(cache=True)
def _kget(lo: int, cnt: np.ndarray, n: int, v: int) -> int:
    i = v - lo
    if 0 <= i < n:
        return cnt[i]
    return 0


@njit(cache=True)
def _kadd(lo: int, cnt: np.ndarray, n: int, v: int, d: int,
          out: np.ndarray) -> tuple[int, int]:
    """``out`` = counts with ``d`` added at v: ``(new lo, new n)``, n = −1
    when the support would split."""
    i = v - lo
    if d > 0:
        if i == n:
            out[:n] = cnt[:n]
            out[n] = 1
            return lo, n + 1
        if i == -1:
            out[0] = 1
            out[1:n + 1] = cnt[:n]
            return lo - 1, n + 1
        out[:n] = cnt[:n]
        out[i] += 1
        return lo, n
    c = cnt[i] - 1
    if c > 0:
        out[:n] = cnt[:n]
        out[i] = c
        return lo, n
    if i == n - 1:
        out[:n - 1] = cnt[:n - 1]
        return lo, n - 1
    if i == 0:
        out[:n - 1] = cnt[1:n]
        return lo + 1, n - 1
    return lo, -1


@njit(cache=True)
def _key(rmask: int, cmask: int, rlo: int, clo: int, x: int, y: int,
         known: int, val: int, k: int) -> int:
    return (rmask | (cmask << 15) | (rlo << 30) | (clo << 37)
            | ((x - clo) << 44) | ((y - rlo) << 48) | (known << 52)
            | (val << 56) | (k << 60))


@njit(cache=True)
def _kfull(rlo: int, rc: np.ndarray, rn: int, clo: int, cc: np.ndarray,
           cn: int, x: int, y: int, k: int, trlo: int, trc: np.ndarray,
           tclo: int, tcc: np.ndarray, tsx: int, tsy: int, me: float,
           ml: float, pk: float, dp: float, cache: dict) -> float:
    """The moment–stop bound of :mod:`lower_bounds.moment` inside the
    abstraction (admissible there: see the module docstring), with the
    marginal heuristic as its trip term; evaluated when a state is
    popped, not when it is generated."""
    w, a, b, trav = _kterms(rlo, rc, rn, clo, cc, cn, x, y, k, trlo, trc,
                            tclo, tcc)
    trn = trc.shape[0]
    tcn = tcc.shape[0]
    sx = k * x
    for i in range(cn):
        sx += (clo + i) * cc[i]
    sy = k * y
    for i in range(rn):
        sy += (rlo + i) * rc[i]
    ck = (tsx - sx, tsy - sy, w, a, b, k, trav, x, y)
    if ck in cache:
        return cache[ck]
    tm = _h_value(w, a, b, k, 0, me, ml, pk, dp)
    v = _moment(tm, tsx - sx, tsy - sy, tclo - x, tclo + tcn - 1 - x,
                trlo - y, trlo + trn - 1 - y, a, b, k, pk, dp, ml, me,
                trav, GRID_MAX)
    v = max(v, min(me, ml) * trav)
    cache[ck] = v
    return v


@njit(cache=True)
def _kcan_one(rlo: int, rc: np.ndarray, rn: int, clo: int, cc: np.ndarray,
              cn: int, x: int, y: int, known: int, val: int,
              bit: int) -> bool:
    if known & bit:
        return (val & bit) != 0
    if bit <= 2:
        nb = _kget(rlo, rc, rn, y + 1 if bit == 1 else y - 1)
        ones = ((val & 1) != 0) + ((val & 2) != 0)
        cap = _kget(clo, cc, cn, x) - 1
    else:
        nb = _kget(clo, cc, cn, x - 1 if bit == 4 else x + 1)
        ones = ((val & 4) != 0) + ((val & 8) != 0)
        cap = _kget(rlo, rc, rn, y) - 1
    return nb > 0 and ones + 1 <= cap


@njit(cache=True)
def _search(n_tiles: int, rlo0: int, rc0: np.ndarray, clo0: int,
            cc0: np.ndarray, x0: int, y0: int, k0: int, bits0: int,
            trlo: int, trc: np.ndarray, tclo: int, tcc: np.ndarray,
            me: float, ml: float, pk: float, dp: float, budget: int
            ) -> tuple[float, bool, int]:
    trn = trc.shape[0]
    tcn = tcc.shape[0]
    tsx = 0
    for i in range(tcn):
        tsx += (tclo + i) * tcc[i]
    tsy = 0
    for i in range(trn):
        tsy += (trlo + i) * trc[i]
    full = 1 << 62          # heap flag: the full heuristic was applied
    z = 0
    cache = {(z, z, z, z, z, z, z, z, z): 0.0}   # typed: 9 ints → float
    cache.pop((z, z, z, z, z, z, z, z, z))
    size = n_tiles + 2
    rc = np.zeros(size, dtype=np.int64)
    cc = np.zeros(size, dtype=np.int64)
    r2 = np.zeros(size, dtype=np.int64)
    c2 = np.zeros(size, dtype=np.int64)
    rn0 = rc0.shape[0]
    cn0 = cc0.shape[0]
    key0 = _key(_encode(rc0, rn0), _encode(cc0, cn0), rlo0, clo0, x0, y0,
                15, bits0, k0)
    h0 = _kh(rlo0, rc0, rn0, clo0, cc0, cn0, x0, y0, k0, trlo, trc, tclo,
             tcc, me, ml, pk, dp)
    g = {key0: 0.0}
    heap = [(h0, 0.0, key0)]
    expanded = 0
    dxs = (0, 0, -1, 1)
    dys = (1, -1, 0, 0)
    sbits = (1, 2, 4, 8)
    opps = (2, 1, 8, 4)
    tgt_r = _encode(trc, trn)
    tgt_c = _encode(tcc, tcn)
    while len(heap) > 0:
        f, nd0, fkey = heapq.heappop(heap)
        d = -nd0
        key = fkey & (full - 1)
        if d > g[key]:
            continue
        rmask = key & 0x7FFF
        cmask = (key >> 15) & 0x7FFF
        rlo = (key >> 30) & 0x7F
        clo = (key >> 37) & 0x7F
        x = clo + ((key >> 44) & 0xF)
        y = rlo + ((key >> 48) & 0xF)
        known = (key >> 52) & 0xF
        val = (key >> 56) & 0xF
        k = (key >> 60) & 1
        m = n_tiles - k
        rn = _decode(rmask, m, rc)
        cn = _decode(cmask, m, cc)
        if (k == 0 and rlo == trlo and clo == tclo and rn == trn
                and cn == tcn and rmask == tgt_r and cmask == tgt_c):
            return d, True, expanded
        if fkey & full == 0:
            hf = _kfull(rlo, rc, rn, clo, cc, cn, x, y, k, trlo, trc, tclo,
                        tcc, tsx, tsy, me, ml, pk, dp, cache)
            if d + hf > f + 1e-9:
                heapq.heappush(heap, (d + hf, nd0, key | full))
                continue
        expanded += 1
        if expanded > budget:
            return f, False, expanded
        if (rlo < 2 or clo < 2 or rlo + rn > WINDOW - 2
                or clo + cn > WINDOW - 2):
            return f, False, expanded
        wm = ml if k == 1 else me
        for s in range(4):
            bit = sbits[s]
            tx = x + dxs[s]
            ty = y + dys[s]
            one = _kcan_one(rlo, rc, rn, clo, cc, cn, x, y, known, val, bit)
            if one:
                # move onto that tile: only the opposite side is known
                opp = opps[s]
                nk = _key(rmask, cmask, rlo, clo, tx, ty, opp, opp, k)
                nd = d + wm
                if nd < g.get(nk, np.inf) - 1e-12:
                    g[nk] = nd
                    hh = _kfull(rlo, rc, rn, clo, cc, cn, tx, ty, k, trlo,
                                trc, tclo, tcc, tsx, tsy, me, ml, pk, dp,
                                cache)
                    heapq.heappush(heap, (nd + hh, -nd, nk | full))
            if (k == 0 and one) or (k == 1 and not (known & val & bit)):
                dd = -1 if k == 0 else 1
                nrlo, nrn = _kadd(rlo, rc, rn, ty, dd, r2)
                nclo, ncn = _kadd(clo, cc, cn, tx, dd, c2)
                if nrn < 0 or ncn < 0:
                    continue
                nval = val & ~bit if k == 0 else val | bit
                nkk = 1 - k
                nk = _key(_encode(r2, nrn), _encode(c2, ncn), nrlo, nclo, x,
                          y, known | bit, nval, nkk)
                nd = d + (pk if k == 0 else dp)
                if nd < g.get(nk, np.inf) - 1e-12:
                    g[nk] = nd
                    hh = _kfull(nrlo, r2, nrn, nclo, c2, ncn, x, y, nkk,
                                trlo, trc, tclo, tcc, tsx, tsy, me, ml, pk,
                                dp, cache)
                    heapq.heappush(heap, (nd + hh, -nd, nk | full))
    return np.inf, True, expanded


def marginal_optimum(tiles: frozenset[Cell], robot: Cell, carrying: bool,
                     target: frozenset[Cell], cost: CostModel,
                     budget: int = BUDGET) -> tuple[float, bool, int]:
    """:func:`marginal_py` through the compiled kernel: ``(value, exact,
    expanded)``. Needs ``len(target) ≤ MAX_TILES``."""
    n = len(target)
    if n > MAX_TILES:
        raise ValueError(f"at most {MAX_TILES} tiles")
    cells = [*tiles, *target, robot]
    xs = [c[0] for c in cells]
    ys = [c[1] for c in cells]
    ox = (min(xs) + max(xs)) // 2 - WINDOW // 2
    oy = (min(ys) + max(ys)) // 2 - WINDOW // 2
    if max(xs) - min(xs) > WINDOW - 8 or max(ys) - min(ys) > WINDOW - 8:
        # Too spread for the packed key: fall back to the reference, with
        # at most SPREAD_BUDGET expansions (its frontier minimum is still
        # a valid bound; the full budget took ~30 s in pure Python on a
        # 4-tile instance spread over 1,000 cells, 2,000 take ~1 s).
        return marginal_py(tiles, robot, carrying, target, cost,
                           min(budget, SPREAD_BUDGET))
    rlo, rc = _hist(c[1] - oy for c in tiles)
    clo, cc = _hist(c[0] - ox for c in tiles)
    trlo, trc = _hist(c[1] - oy for c in target)
    tclo, tcc = _hist(c[0] - ox for c in target)
    x, y = robot
    v, exact, e = _search(
        n, rlo, np.asarray(rc, dtype=np.int64), clo,
        np.asarray(cc, dtype=np.int64), x - ox, y - oy, int(carrying),
        _local_bits(tiles, x, y), trlo, np.asarray(trc, dtype=np.int64),
        tclo, np.asarray(tcc, dtype=np.int64), float(cost.move_empty),
        float(cost.move_loaded), float(cost.pickup), float(cost.dropoff),
        int(budget))
    return float(v), bool(exact), int(e)


def marginal_bound(instance: Instance, state: State | None = None,
                   cost: CostModel | None = None,
                   budget: int = BUDGET) -> float | None:
    """The marginal bound (module docstring: statement and proof).

    Valid for every state and every cost model with non-negative weights;
    ``None`` (declined) above :data:`MAX_TILES` tiles. With the budget
    exhausted the value is the search's frontier minimum (valid, weaker).
    """
    state, cost = resolve(instance, state, cost)
    if instance.n > MAX_TILES:
        return None
    if state.is_goal(instance):
        return 0.0
    v, _, _ = marginal_optimum(state.tiles, state.robot, state.carrying,
                               instance.target, cost, budget)
    return v
