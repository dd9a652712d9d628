"""Walking bounds: the robot must visit the neighbourhood of every
misplaced cell (ALGORITHMS.md §6, ``count_far`` and ``tsp_nbhd``).

For a cell a let N(a) be its 4-neighbourhood. Every cell of ``A = Out ∪
In`` needs a pickup or a dropoff, so the robot must stand in N(a) at some
time. From the robot cell r, reaching N(a) takes at least

    g0(r, a) = |r − a|₁ − 1   (a ≠ r),   g0(r, r) = 1,

moves (r ∉ N(r): a tile under the robot needs a step off first), and
between a cell of N(a) and one of N(b) lie at least

    g(a, b) = min_{x∈N(a), y∈N(b)} |x − y|₁
            = 0 (d ∈ {0, 2}),  1 (d = 1, opposite colours),  d − 2 (d ≥ 3)

moves, d = |a − b|₁. g is not a metric (g(a, c) = 2 > 0 + 0 for d(a, c) =
4 and b the midpoint), so the bounds below use legs between consecutive
first visits directly and never shortcut.

*Weighted models.* Both bounds add the count term ``pickup·|Out| +
dropoff·|In|`` (operations other than moves) to ``w·moves`` with ``w =
min(move_empty, move_loaded)``: a walk may be made carrying, so each move
costs at least w. Valid for every cost model; in the λ-model w = λ.
"""

from __future__ import annotations

import numpy as np

from instances.cost import CostModel
from instances.geometry import Cell
from instances.instance import Instance
from lower_bounds.state import State, out_in, resolve
from lower_bounds.trip import walk_weight

#: Held–Karp is run exactly on at most this many cells.
HELD_KARP_MAX = 14


def _g0(r: Cell, cells: list[Cell]) -> np.ndarray:
    p = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    d = np.abs(p[:, 0] - r[0]) + np.abs(p[:, 1] - r[1])
    return np.where(d == 0, 1, d - 1).astype(float)


def _g(cells: list[Cell]) -> np.ndarray:
    p = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    d = (np.abs(p[:, None, 0] - p[None, :, 0])
         + np.abs(p[:, None, 1] - p[None, :, 1]))
    g = np.where(d == 1, 1, np.maximum(d - 2, 0))
    return g.astype(float)


def _count(instance: Instance, state: State,
           cost: CostModel) -> tuple[list[Cell], float]:
    out, inn = out_in(instance, state)
    return out + inn, float(cost.pickup * len(out)
                            + cost.dropoff * len(inn))


def count_far_bound(instance: Instance, state: State | None = None,
                    cost: CostModel | None = None) -> float | None:
    """``count + w · max_{a ∈ Out∪In} g0(r, a)`` (unit: w = 1).

    *Proof.* The robot must reach N(a) for the farthest misplaced cell a,
    which takes ≥ g0(r, a) moves; moves are disjoint from the pickups and
    dropoffs that :func:`~lower_bounds.matching.count_bound` counts. Valid
    for every cost model with ``w = min(move_empty, move_loaded)``.
    Consistent (``h(s) ≤ w(s → s') + h(s')``) for every model: a move
    changes g0 by ≤ 1 (so the term by ≤ w ≤ the move's weight) and the
    count by 0; a pickup (dropoff) next to the robot lowers the count by
    at most its own weight and removes or adds only a cell with g0 = 0.
    Unit model: ``|h(s) − h(s')| ≤ 1``.
    """
    state, cost = resolve(instance, state, cost)
    cells, base = _count(instance, state, cost)
    if not cells:
        return base
    return base + walk_weight(cost) * float(_g0(state.robot, cells).max())


def held_karp_table(g0: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``V[mask]``: the cheapest path that starts at a virtual node (leg
    costs ``g0``) and visits exactly the nodes of ``mask`` (V[0] = 0), with
    arc costs ``g`` (any non-negative matrix, no triangle inequality
    needed). Exact Held–Karp, O(2^k k²) vectorised; k ≤ ~16."""
    k = len(g0)
    if k == 0:
        return np.zeros(1)
    full = 1 << k
    dp = np.full((full, k), np.inf)
    for j in range(k):
        dp[1 << j, j] = g0[j]
    masks = np.arange(full, dtype=np.int64)
    pc = np.bitwise_count(masks)
    for layer in range(2, k + 1):
        ms = masks[pc == layer]
        for j in range(k):
            sel = ms[(ms >> j) & 1 == 1]
            prev = sel ^ (1 << j)
            dp[sel, j] = (dp[prev] + g[:, j]).min(axis=1)
    v = dp.min(axis=1)
    v[0] = 0.0
    return v


def held_karp_path(g0: np.ndarray, g: np.ndarray) -> float:
    """Cheapest path from the virtual node through *all* nodes."""
    return float(held_karp_table(g0, g)[-1])


def subset_path_bound(g0: np.ndarray, g: np.ndarray) -> float:
    """``max over subsets B`` of the cheapest path through B.

    g is not a metric, so the all-nodes value is not monotone in the node
    set: a subset can need a longer path than the whole set (an extra
    cell next to the robot, g0 = 0, can open a cheaper order).
    Every subset's value bounds the robot's walk (see
    :func:`tsp_nbhd_bound`), so the maximum does too; Held–Karp's table
    gives all of them at once."""
    return float(held_karp_table(g0, g).max())


def mst_path_bound(g0: np.ndarray, g: np.ndarray) -> float:
    """Minimum spanning tree weight of the complete graph on the virtual
    start node and the k cells: ≤ every Hamiltonian path from the start
    (a path is a spanning tree), for symmetric non-negative weights. Dense
    Prim, O(k²) vectorised (≈ 0.1 s at k = 2000)."""
    k = len(g0)
    if k == 0:
        return 0.0
    w = np.empty((k + 1, k + 1))
    w[0, 0] = 0.0
    w[0, 1:] = g0
    w[1:, 0] = g0
    w[1:, 1:] = g
    in_tree = np.zeros(k + 1, dtype=bool)
    in_tree[0] = True
    best = w[0].copy()
    best[0] = np.inf
    total = 0.0
    for _ in range(k):
        j = int(best.argmin())
        total += best[j]
        in_tree[j] = True
        best = np.minimum(best, w[j])
        best[in_tree] = np.inf
    return float(total)


def _spread_subset(r: Cell, cells: list[Cell], size: int) -> list[int]:
    """Farthest-point sample of ``size`` indices, starting from the cell
    farthest from the robot."""
    p = np.asarray(cells, dtype=np.int64)
    d = np.abs(p[:, 0] - r[0]) + np.abs(p[:, 1] - r[1])
    chosen = [int(d.argmax())]
    mind = np.abs(p - p[chosen[0]]).sum(axis=1)
    while len(chosen) < size:
        i = int(mind.argmax())
        chosen.append(i)
        mind = np.minimum(mind, np.abs(p - p[i]).sum(axis=1))
    return chosen


def tsp_nbhd_bound(instance: Instance, state: State | None = None,
                   cost: CostModel | None = None) -> float | None:
    """``count + w · max_{B ⊆ A} min over orders of B of [g0(r, b₁) +
    Σ g(b_i, b_{i+1})]`` with ``A = Out ∪ In``.

    *Proof.* Sort A by the time the robot first stands in N(a). The leg
    from the start to the first such visit takes ≥ g0(r, a₁) moves, and
    the leg between the first visits of N(a_i) and N(a_{i+1}) — from a
    cell of N(a_i) to a cell of N(a_{i+1}) — takes ≥ g(a_i, a_{i+1}).
    Legs are disjoint in time, so each is bounded on its own and no
    triangle inequality is used. The argument holds for every subset B of
    A, and because g is not a metric a subset can give *more* than A
    itself, so the bound is the maximum over subsets.

    Computation: Held–Karp (whose table holds every subset's value) when
    |A| ≤ :data:`HELD_KARP_MAX`, so the value is ``max_B min_order``
    exactly. Beyond, the maximum of two sound relaxations: the minimum
    spanning tree of {r} ∪ A (≤ any Hamiltonian path from r) and the
    subset maximum over a spread-out subset of :data:`HELD_KARP_MAX`
    cells. Weighted models as in the module docstring. Not consistent in
    general (a free λ-model dropoff can lower it); the tests observed no
    violation for unit costs.
    """
    state, cost = resolve(instance, state, cost)
    cells, base = _count(instance, state, cost)
    if not cells:
        return base
    r = state.robot
    if len(cells) <= HELD_KARP_MAX:
        walk = subset_path_bound(_g0(r, cells), _g(cells))
    else:
        walk = mst_path_bound(_g0(r, cells), _g(cells))
        sub = [cells[i] for i in _spread_subset(r, cells, HELD_KARP_MAX)]
        walk = max(walk, subset_path_bound(_g0(r, sub), _g(sub)))
    return base + walk_weight(cost) * walk
