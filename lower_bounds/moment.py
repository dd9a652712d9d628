"""The moment–stop bound: tiles can outrun the robot only two cells per
stop (new in tilemover; proof below).

Fix an axis, say x. For a state let ``X = Σ_{t∈T} t_x − Σ_{tiles} t_x``
(a carried tile counts at the robot's cell): the moment the tiles still
have to gain. Every operation changes the moment by the *gain* of the one
tile it moves:

* a pickup of p from the robot cell a gains ``a_x − p_x ∈ {−1, 0, 1}``,
  a dropoff on q from a gains ``q_x − a_x``;
* a loaded move gains its own ``Δx`` (the carried tile moves with the
  robot); an empty move gains 0.

A *stop* is a maximal run of operations with the robot on one cell a.
*Lemma:* the pickups and dropoffs of one stop gain at most 2 together.
Only a pickup from ``W = a − x̂`` or a dropoff on ``E = a + x̂`` gains
+1, a dropoff on W or a pickup from E gains −1, the rest 0. At W
pickups and dropoffs alternate (a pickup empties W, only a dropoff refills
it), so W's operations gain ≤ 1; likewise E's. ∎

Write ``G_x, G_y`` for the total gains of all stops per axis and ``F_x,
F_y`` for the net displacement of the loaded moves, so ``X = G_x + F_x``
and ``Y = G_y + F_y``. For a completion with ``P`` pickups, ``D``
dropoffs (``D = P + [carrying]``), ``L`` loaded and ``E`` empty moves:

1. ``P + D ≥ |G_x| + |G_y|`` (an operation gains ≤ 1 on one axis),
   ``P ≥ |Out|``, ``D ≥ |In|``;
2. at least ``⌈max(|G_x|, |G_y|)/2⌉`` stops gain something (lemma), and
   distinct stops are separated by moves: ``L + E ≥ s`` with ``s =
   ⌈max(|G_x|, |G_y|)/2⌉ − 1``;
2′. sharper, per axis (new this session): a stop *entered* by a move
   against the direction of its gains (from ``a + ŷ`` while gaining in
   +y) starts with a tile on that side, so that side's alternating
   operations gain ≤ 0; a stop *left* by such a move ends with a tile on
   the other side (the robot steps onto it), so that side gains ≤ 0.
   Every move leaves one stop and enters the next, so with ``A_y`` moves
   against the gain direction ``|G_y| ≤ 2(L + E + 1) − 2A_y``. The
   robot's net displacement ``Δ_y`` lies in ``R_y``; with ``a, b``
   loaded and ``c, d`` empty moves up and down, ``F_y = a − b`` and ``Δ_y
   = a + c − b − d``, so for ``G_y > 0``: ``A_y = b + d ≥ max(0, −F_y,
   F_y − max R_y)`` (mirrored for ``G_y < 0``). Hence ``L + E ≥
   ⌈|G_y|/2⌉ − 1 + A_y``, likewise for x. This charges the walk back:
   carrying tiles forward costs moves against the direction, and the
   stops next to them gain less (far transport ``1.2 →`` about ``4/3``
   of the moment);
3. ``L ≥ |F_x| + |F_y|``; the empty moves make up the rest of the
   robot's own displacement, which ends on a cell of T: ``E ≥ e =
   dist(F_x, R_x) + dist(F_y, R_y)``, ``R_x = [min_T x − r_x, max_T x −
   r_x]`` (likewise y);
4. ``pk·P + dp·D + ml·L ≥ TM``, the trip matching (its chain argument
   counts exactly the pickups, dropoffs and loaded moves);
5. ``L + E ≥ travel``: the robot must stand next to every cell of
   ``Out ∪ In``, so per axis it must reach their minimum + 1 and maximum
   − 1 and end on T (:func:`travel_moves`, exact in one dimension).

So ``cost ≥ min_{G, L} max(TM, hand(G) + ml·L) + me·max(e, S − L)``
with ``S = max(s, s′_x, s′_y, travel)`` (``s′`` of step 2′)
over ``L ≥ |F|``, with ``hand(G)`` the cheapest ``pk·P + dp·D`` under 1.
For fixed G this is convex piecewise linear in L (evaluated at its
breakpoints); over G it is non-decreasing outside ``[min(0, X, X − max
R_x), max(0, X, X − min R_x)]`` (each unit further raises ``|F|`` or
``e`` by 1 and ``s`` by ≤ 1/2), which is scanned, likewise for y. Valid
for every cost model with non-negative weights, any state.

What it captures that the matchings do not: the robot's own travel along
with the tiles. On separated random instances it adds 5–12 % to the trip
matching (n = 10–30, ``benchmarks/bench_bounds.py``); it is no stronger
on tiny ones. It is loose where the robot cannot follow the tiles (a
domino ``{0, 1} → {D, D+1}``: bound 2D, optimum 3D, because a loaded move
needs a tile to step on), and it cannot see full return walks: a 3-tile
line crawls lengthwise at cost equal to its matching, and two-wide bands
sweep at 1.5 × the matching, so no bound built only from moments and
matchings can charge 2 × the matching.
"""

from __future__ import annotations

import numpy as np

from instances.cost import CostModel
from instances.instance import Instance
from lower_bounds.matching import trip_matching_bound
from lower_bounds.moment_kernel import moment as _kernel_moment
from lower_bounds.state import State, out_in, resolve


def _gains(X: int, lo: int, hi: int) -> np.ndarray:
    return np.arange(min(0, X, X - hi), max(0, X, X - lo) + 1)


def _outside(f: np.ndarray, lo: int, hi: int) -> np.ndarray:
    return np.maximum(lo - f, 0) + np.maximum(f - hi, 0)


def _stop_moves(g: np.ndarray, f: np.ndarray, lo: int,
                hi: int) -> np.ndarray:
    """Moves needed for the stops of one axis to gain ``g`` (step 2′ of
    the module docstring): ``⌈|g|/2⌉ − 1 + A`` with ``A`` the fewest
    moves against the gain's direction, given the loaded net ``f`` and
    the robot's net displacement in ``[lo, hi]``; 0 where ``g = 0``."""
    a_pos = np.maximum(np.maximum(-f, f - hi), 0)
    a_neg = np.maximum(np.maximum(f, lo - f), 0)
    a = np.where(g > 0, a_pos, a_neg)
    return np.where(g != 0, (np.abs(g) + 1) // 2 - 1 + a, 0)


#: Above this many ``(G_x, G_y)`` pairs the two axes are relaxed apart
#: (per-state calls of A* and ``marginal``, and the numpy reference).
GRID_MAX = 250_000
#: The same for :func:`moment_bound`, which scans with the compiled,
#: exactly pruned kernel (about 3 ms for the 2.4 M pairs of a 90-tile
#: Boxy instance, where the relaxed axes lose 13 %).
ROOT_GRID_MAX = 10**12


def moment_value(tm: float, X: int, Y: int, rx: tuple[int, int],
                 ry: tuple[int, int], n_out: int, n_in: int,
                 carrying: bool, cost: CostModel, travel: int = 0
                 ) -> float:
    """The bound of the module from its ingredients: ``tm`` the trip
    matching, ``(X, Y)`` the moment still to gain, ``rx``/``ry`` the
    robot's allowed net displacement per axis, ``travel`` a proven lower
    bound on the number of moves (:func:`travel_moves`).

    The ``(G_x, G_y)`` grid is scanned exactly when it has at most
    :data:`GRID_MAX` points. Beyond, the result is the larger of two
    relaxations that drop one axis's terms (they only lower ``|G|``,
    ``|F|``, ``e`` and ``s``, so each is ≤ the exact value): still valid,
    O(range) time.
    """
    gx = _gains(X, *rx)
    gy = _gains(Y, *ry)
    if len(gx) * len(gy) <= GRID_MAX:
        return _grid_min(tm, X, Y, rx, ry, gx[:, None], gy[None, :],
                         n_out, n_in, carrying, cost, travel)
    return max(
        _grid_min(tm, X, Y, rx, ry, gx, None, n_out, n_in, carrying, cost,
                  travel),
        _grid_min(tm, X, Y, rx, ry, None, gy, n_out, n_in, carrying, cost,
                  travel))


def _grid_min(tm: float, X: int, Y: int, rx: tuple[int, int],
              ry: tuple[int, int], gx: np.ndarray | None,
              gy: np.ndarray | None, n_out: int, n_in: int,
              carrying: bool, cost: CostModel, travel: int = 0) -> float:
    """Minimum over the given gains; an axis given as ``None`` is
    relaxed (its gain, loaded and empty terms set to 0)."""
    pk, dp = cost.pickup, cost.dropoff
    ml, me = cost.move_loaded, cost.move_empty
    c = 1 if carrying else 0
    zero = np.zeros(1, dtype=np.int64)
    ax_ = np.abs(gx) if gx is not None else zero
    ay_ = np.abs(gy) if gy is not None else zero
    a = ax_ + ay_
    p = np.maximum(max(n_out, n_in - c, 0), (a - c + 1) // 2)
    hand = (pk + dp) * p + dp * c
    F = zero
    e = zero
    s = np.maximum((np.maximum(ax_, ay_) + 1) // 2 - 1, travel)
    if gx is not None:
        fx = X - gx
        F = F + np.abs(fx)
        e = e + _outside(fx, *rx)
        s = np.maximum(s, _stop_moves(gx, fx, *rx))
    if gy is not None:
        fy = Y - gy
        F = F + np.abs(fy)
        e = e + _outside(fy, *ry)
        s = np.maximum(s, _stop_moves(gy, fy, *ry))
    best = None
    cands = [F, np.maximum(F, s - e)]
    if ml > 0:
        cands.append(np.maximum(F, (tm - hand) / ml))
    for L in cands:
        v = np.maximum(tm, hand + ml * L) + me * np.maximum(e, s - L)
        best = v if best is None else np.minimum(best, v)
    return float(np.min(best))


def _travel_1d(r: int, lo: int, hi: int, e_lo: int, e_hi: int) -> int:
    """Fewest unit steps on Z from r that reach ``≤ lo`` and ``≥ hi``
    (either order) and end in ``[e_lo, e_hi]``."""
    def to_end(x: int) -> int:
        return max(e_lo - x, 0) + max(x - e_hi, 0)

    x1 = min(r, lo)
    a = (r - x1) + max(hi - x1, 0) + to_end(max(x1, hi))
    x2 = max(r, hi)
    b = (x2 - r) + max(x2 - lo, 0) + to_end(min(x2, lo))
    return min(a, b)


def travel_moves(robot: tuple[int, int], cells: list, target) -> int:
    """A lower bound on the moves of any completion: the robot must stand
    next to every misplaced cell (``cells`` = Out ∪ In), so per axis it
    must reach ``min + 1`` and ``max − 1`` of their coordinates, and it
    ends on a tile of T; each move changes one coordinate by one."""
    if not cells:
        return 0
    total = 0
    for ax in (0, 1):
        cs = [c[ax] for c in cells]
        ts = [c[ax] for c in target]
        total += _travel_1d(robot[ax], min(cs) + 1, max(cs) - 1,
                            min(ts), max(ts))
    return total


def moment_bound(instance: Instance, state: State | None = None,
                 cost: CostModel | None = None) -> float | None:
    """The moment–stop bound (module docstring: statement and proof).

    Valid for every cost model with non-negative weights and for any
    state (carrying included); never below the trip matching.
    """
    state, cost = resolve(instance, state, cost)
    out, inn = out_in(instance, state)
    if not out and not inn:
        return 0.0
    tm = trip_matching_bound(instance, state, cost) or 0.0
    r = state.robot
    xy, rng = [], []
    for ax in (0, 1):
        have = sum(c[ax] for c in state.tiles)
        if state.carrying:
            have += r[ax]
        xy.append(sum(c[ax] for c in instance.target) - have)
        coords = [c[ax] for c in instance.target]
        rng.append((min(coords) - r[ax], max(coords) - r[ax]))
    travel = travel_moves(r, out + inn, instance.target)
    return float(_kernel_moment(
        float(tm), xy[0], xy[1], rng[0][0], rng[0][1], rng[1][0],
        rng[1][1], len(out), len(inn), int(state.carrying),
        float(cost.pickup), float(cost.dropoff), float(cost.move_loaded),
        float(cost.move_empty), travel, ROOT_GRID_MAX))
