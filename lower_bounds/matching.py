"""Count, matching and potential bounds (ALGORITHMS.md §6).

Every function here is a valid lower bound on the remaining cost from a
state under *any* cost model (none declines): the weighted versions are
derived in the docstrings. For a state (C, r, carrying) let ``Out = C ∖ T``
and ``In = T ∖ C``.

*Chain argument (used throughout) [P].* Label tiles physically: every
pickup lifts a definite tile, so each tile's trips form a chain from its
current cell to its final cell in T, and the chains use disjoint pickups,
dropoffs and loaded moves. The chain end points form a perfect matching
π: C → T (a tile that never moves is matched to itself at cost 0), so the
remaining cost is ≥ Σ c*(v, π(v)) (:mod:`lower_bounds.trip`). For a metric
some minimum matching fixes every cell of C ∩ T: if x ∈ C ∩ T has π(x) = y
≠ x and π(s) = x, re-matching x → x and s → y changes the cost by c*(s,y)
− c*(s,x) − c*(x,y) ≤ 0 and fixes one more point. So the minimum over
Out → In is a bound, and lowering entries pointwise afterwards keeps it a
bound. The carried tile is one more source v whose chain costs at least
κ(t) = min_{q≠r} [dropoff + L·(|r − q|₁ − 1) + c*(q, t)] to end on t (its
first drop is at some q ≠ r); κ is 1-Lipschitz for c*, so the exchange
step holds for it too, and :func:`lower_bounds.trip.carried_cost` is κ in
closed form (checked against the enumeration over q in the tests).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
from scipy.optimize import linear_sum_assignment

from instances.cost import CostModel
from instances.geometry import Cell
from instances.instance import Instance
from lower_bounds.state import State, out_in, resolve
from lower_bounds.trip import carried_cost, closure, trip_weights


def _dist(a: list[Cell], b: list[Cell]) -> np.ndarray:
    """Pairwise L1 distances, shape (len(a), len(b)), int64."""
    if not a or not b:
        return np.zeros((len(a), len(b)), dtype=np.int64)
    pa = np.asarray(a, dtype=np.int64)
    pb = np.asarray(b, dtype=np.int64)
    return (np.abs(pa[:, None, 0] - pb[None, :, 0])
            + np.abs(pa[:, None, 1] - pb[None, :, 1]))


def _rdist(r: Cell, b: list[Cell]) -> np.ndarray:
    if not b:
        return np.zeros(0, dtype=np.int64)
    pb = np.asarray(b, dtype=np.int64)
    return np.abs(pb[:, 0] - r[0]) + np.abs(pb[:, 1] - r[1])


def _assignment(matrix: np.ndarray) -> float:
    if matrix.size == 0:
        return 0.0
    rows, cols = linear_sum_assignment(matrix)
    return float(matrix[rows, cols].sum())


def count_bound(instance: Instance, state: State | None = None,
                cost: CostModel | None = None) -> float | None:
    """``pickup·|Out| + dropoff·|In|`` (unit: ``|Out| + |In|``).

    *Proof.* The tile on a cell of Out must leave it: one pickup at that
    cell; a cell of In must be filled: one dropoff there. These operations
    are distinct. Valid for every cost model; it is 0 in the λ-model,
    where pickups and dropoffs are free.
    """
    state, cost = resolve(instance, state, cost)
    out, inn = out_in(instance, state)
    return float(cost.pickup * len(out) + cost.dropoff * len(inn))


def l1_alpha(cost: CostModel | None) -> float:
    """``α = min(move_loaded, (pickup + dropoff)/2) = inf_{D≥1} c*(D)/D``
    (1 for the unit model)."""
    p, lo = trip_weights(cost)
    return min(lo, p / 2)


def l1_matching_bound(instance: Instance, state: State | None = None,
                      cost: CostModel | None = None) -> float | None:
    """``α · M``: M is the min-cost perfect matching Out → In under the L1
    distance d, α = :func:`l1_alpha` (1 for unit costs).

    *Proof.* M is the papers' carry bound: a tile's trips displace it by ≥
    d(start, end), so M bounds ``tile_displacement`` (the Σ d(pickup,
    dropoff) of any completion; fixing S∩T is fine since d is a metric).
    As a cost bound: c*(D) ≥ α·D for all D (α is the infimum of c*(D)/D:
    L when P ≥ 2L, P/2 otherwise), so the chain argument gives cost ≥ α·M.
    With the unit model, or any model with ``move_loaded ≥ 1`` and ``pickup
    + dropoff ≥ 2`` (exactly the models with α ≥ 1), the plain M is a bound
    on the cost; with α < 1 it is not in general (in the λ-model α = 0:
    2-cell relays are free, and the value returned is 0). At a state that
    is not carrying, ``cost=None`` returns exactly M, which then also
    bounds the remaining ``tile_displacement``. While carrying, the carried
    tile is a source at cost ``dropoff + α·(|r − t|₁ − 1)`` (one more
    dropoff and ≥ |r − t| − 1 further loaded-or-relayed distance); that
    row is a cost bound, not a displacement bound.
    """
    state, cost = resolve(instance, state, cost)
    out, inn = out_in(instance, state)
    alpha = l1_alpha(cost)
    m = alpha * _dist(out, inn).astype(float)
    if state.carrying:
        extra = cost.dropoff + alpha * np.maximum(
            _rdist(state.robot, inn) - 1, 0)
        m = np.vstack([m, extra[None, :]])
    return _assignment(m)


def trip_cost_matrix(instance: Instance, state: State,
                     cost: CostModel | None) -> np.ndarray:
    """The Out(+carried) × In matrix of :func:`trip_matching_bound`."""
    out, inn = out_in(instance, state)
    m = closure(_dist(out, inn), cost)
    if state.carrying:
        m = np.vstack([m, carried_cost(_rdist(state.robot, inn),
                                       cost)[None, :]])
    return m


def trip_matching_bound(instance: Instance, state: State | None = None,
                        cost: CostModel | None = None) -> float | None:
    """Min-cost perfect matching Out → In under the trip metric c*, with the
    carried tile as an extra source (unit: cost ``|r − t|₁``).

    *Proof.* The chain argument of this module; c* is the metric closure
    of the weighted trip cost ``pickup + dropoff + move_loaded·m(d)``, so
    the bound holds for every cost model (ALGORITHMS.md §6, "Other cost
    models"). With cheap pickups (P < 2·move_loaded) c* collapses toward
    ``move_loaded·(D mod 2)``: in the λ-model the value only counts odd
    displacements. Only S∩T-fixed matchings are searched, which is exact
    because c* is a metric; the assignment is SciPy's
    ``linear_sum_assignment`` on the |Out| × |In| matrix (O(k³), k =
    |Out|; 0.2 s at n = 1000). Unit model: consistent, one operation
    changes it by ≤ 1 (ALGORITHMS.md §6). Weighted models: ``h(s) ≤ w(s →
    s') + h(s')`` held on every edge of the random walks in the tests
    (observed, not proved).
    """
    state, cost = resolve(instance, state, cost)
    key = (instance.target, state, cost)
    v = _TM_CACHE.get(key)
    if v is None:
        v = _assignment(trip_cost_matrix(instance, state, cost))
        _TM_CACHE[key] = v
        if len(_TM_CACHE) > 8:
            _TM_CACHE.popitem(last=False)
    return v


#: The last few trip matchings (``moment_bound`` and ``best_lower_bound``
#: ask for the same one); keyed on (target, state, cost), all immutable.
_TM_CACHE: OrderedDict = OrderedDict()


def potential_bound(instance: Instance, state: State | None = None,
                    cost: CostModel | None = None) -> float | None:
    """``max(Σ_{v∈Out} φ_T(v) [+ carried], Σ_{q∈In} φ_C(q))`` with the
    potentials ``φ_T(v) = min_{t∈T} c*(v, t)`` and ``φ_C(q) = min over the
    current tiles and the carried tile of the cost to end on q``.

    *Proof.* Each tile's chain ends somewhere in T, so it costs ≥ φ_T of
    its current cell (0 on T): the first sum relaxes the matching's
    "each target once" constraint. Each cell of In is filled by the last
    trip of some chain that starts at a tile of C (or at the carried
    tile), distinct cells by distinct chains: the second sum relaxes
    "each source once". Both are ≤ :func:`trip_matching_bound` and valid
    for every cost model; cheap to compute (no assignment). Not
    consistent (one drop can lower the second sum by several units).
    """
    state, cost = resolve(instance, state, cost)
    out, inn = out_in(instance, state)
    target = sorted(instance.target)
    tiles = sorted(state.tiles)
    a = 0.0
    if out:
        a = float(closure(_dist(out, target), cost).min(axis=1).sum())
    if state.carrying:
        a += float(carried_cost(_rdist(state.robot, target), cost).min())
    b = 0.0
    if inn:
        m = closure(_dist(inn, tiles), cost).min(axis=1)
        if state.carrying:
            m = np.minimum(m, carried_cost(_rdist(state.robot, inn), cost))
        b = float(m.sum())
    return max(a, b)
