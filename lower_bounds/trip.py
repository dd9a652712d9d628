"""The trip metric (ALGORITHMS.md §6) and its weighted metric closure.

One *trip* lifts a tile at p and drops it at q. The robot stands in N(p)
at the pickup and in N(q) at the dropoff, so it makes at least

    m(d) = max(d − 2, [d = 1]),   d = |p − q|₁ ≥ 1,

loaded moves (for d = 1 the two standing cells have opposite colours in
the bipartite grid, so at least one). Under weights ``P = pickup +
dropoff`` and ``L = move_loaded`` a trip therefore costs at least

    f(d) = P + L·m(d).

A tile may be *relayed*: its trips form a chain p₀ → p₁ → … → p_k whose
cost is at least Σ f(d_i). The cheapest relay chain, the metric closure
of f over Z², depends only on D = |p₀ − p_k|₁ and is

    c*(0) = 0,  c*(1) = P + L,
    c*(D) = min(P + L·(D − 2),  ⌊D/2⌋·P + (D mod 2)·L)   for D ≥ 2.

*Proof [P].* Lower bound: k trips with lengths d_i have Σ d_i ≥ D
(triangle inequality) and Σ d_i ≡ D (mod 2) (parity of L1 lengths); as
m(d) ≥ d − 2 and m(d) ≡ d (mod 2) for d ≥ 1, Σ m(d_i) ≥ max(D − 2k,
D mod 2). So a k-trip chain costs ≥ kP + L·max(D − 2k, D mod 2); for
k ≤ ⌊D/2⌋ this is linear in k, so its minimum is at k = 1 (a direct
trip) or k = ⌊D/2⌋ (relays of length 2, which need no loaded move, plus
one trip of length 3 when D is odd); more trips only add P. Attained:
split the displacement into unit steps and group them. c* is a shortest
relay cost, hence a metric. For the unit model (P = 2, L = 1) it is
ALGORITHMS.md's ``c``: 3 for D = 1, D for D ≥ 2. When P ≥ 2L the direct
trip is always cheapest; when P < 2L (e.g. the λ-model, P = 0) relays
win and the carry bound collapses to L·(D mod 2).
"""

from __future__ import annotations

import numpy as np

from instances.cost import CostModel
from instances.geometry import Cell


def trip_weights(cost: CostModel | None) -> tuple[float, float]:
    """``(P, L) = (pickup + dropoff, move_loaded)``."""
    if cost is None:
        return 2.0, 1.0
    return float(cost.pickup + cost.dropoff), float(cost.move_loaded)


def closure(dist: np.ndarray | int, cost: CostModel | None = None
            ) -> np.ndarray:
    """``c*(D)`` elementwise for integer L1 distances ``D ≥ 0``."""
    p, lo = trip_weights(cost)
    d = np.asarray(dist, dtype=np.int64)
    direct = p + lo * (d - 2)
    relay = (d // 2) * p + (d % 2) * lo
    out = np.minimum(direct, relay).astype(float)
    out = np.where(d == 1, p + lo, out)
    return np.where(d == 0, 0.0, out)


def trip_cost(p: Cell, q: Cell, cost: CostModel | None = None) -> float:
    """The trip metric ``c*(p, q)``: a lower bound on the cost (pickups,
    dropoffs and loaded moves only) of moving one tile from p to q, relays
    included. Unit model: 0, 3 or d. See the module docstring."""
    d = abs(p[0] - q[0]) + abs(p[1] - q[1])
    return float(closure(d, cost))


def carried_cost(dist: np.ndarray | int, cost: CostModel | None = None
                 ) -> np.ndarray:
    """Lower bound on the remaining cost of the carried tile to end on a
    cell t at distance ``R = |r − t|₁`` from the robot.

    The first drop is at some q ≠ r (r holds a tile until that drop): it
    costs ``dropoff + L·(e − 1)`` with ``e = |r − q|₁ ≥ 1``, and the rest of
    the chain costs ≥ ``c*(D')`` with ``D' ≥ |R − e|`` and ``D' ≡ R − e (mod
    2)``. c* is non-decreasing within each parity class, so for R ≥ 1 the
    minimum is ``dropoff + min_{1≤e≤R} [L·(e − 1) + c*(R − e)]`` (e > R is
    never cheaper than e = R); for R = 0 it is ``dropoff + P + L``. The
    function is, like c*, evaluated elementwise. Unit model: R (R ≥ 1).
    """
    p, lo = trip_weights(cost)
    wd = 1.0 if cost is None else float(cost.dropoff)
    r = np.asarray(dist, dtype=np.int64)
    rmax = int(r.max()) if r.size else 0
    j = np.arange(max(rmax, 1))
    g = closure(j, cost) - lo * j           # g(j) = c*(j) − L·j
    gmin = np.minimum.accumulate(g)         # min_{j' ≤ j} g(j')
    idx = np.clip(r - 1, 0, None)
    val = wd + lo * (r - 1) + gmin[idx]
    return np.where(r == 0, wd + p + lo, val)


def walk_weight(cost: CostModel | None) -> float:
    """``min(move_empty, move_loaded)``: what any move costs at least
    (a walk may be made carrying)."""
    if cost is None:
        return 1.0
    return float(min(cost.move_empty, cost.move_loaded))
