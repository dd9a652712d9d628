"""The flow LP bound: a time-free linear relaxation on the grid around
S ∪ T that localises the walks-back argument of ``moment`` (step 2′) to
every cell and side (new in tilemover; proof below).

*Region.* ``B`` = the bounding box of S, T and the robot, grown by
``margin``; every cell of Z² is *clamped* to its nearest cell of B. The
clamp maps adjacent cells to adjacent or equal ones, so a schedule maps
to a walk in B in which some moves become stays (dropped) and some
pickups and drops have both ends on one border cell (*self* operations,
variables of their own). Variables, for every c ∈ B and direction a
with q = c + a ∈ B:

* ``t(c,a)``, ``l(c,a)``: the robot's traversals c → q, and those made
  carrying;
* ``dr(c,a)``, ``pk(c,a)``: drops by the robot on c into q, pickups by
  the robot on c of the tile on q; on border cells also ``ds(c)``,
  ``ps(c)``, the self operations;
* ``end(c)`` for c ∈ T: the robot ends on c.

Rows (``arr(c)`` = traversals into c, ``[c = r]`` the start):

1. robot flow: ``arr(c) + [c = r] = Σ_a t(c,a) + end(c)``, ``Σ end =
   1``; ``l ≤ t``;
2. hand: at c ∈ B, loaded arrivals + pickups by the robot on c (+ the
   carried tile at the start) = loaded departures + drops by it;
3. cells: at c ∈ B, pickups of c's tile − drops into c = [c ∈ C] − [c ∈ T]
   (only the robot's operations next to c change c; on a border cell
   this sums over the cells clamped to it, none of which is in C or T
   but c itself when margin ≥ 1);
4. sides (step 2′ of ``moment``, per cell off the border, where c and
   its four neighbours are single cells of Z²): at every stop on c the net
   drops into q are ≤ 1 − [the stop was entered from q] (q then holds a
   tile at its start, and q's operations alternate), and the net pickups
   from q are ≤ 1 − [it is left toward q] (q must hold a tile at its
   end). Every arrival starts a stop, so with ``s(c) = arr(c) + [c =
   r]``: ``dr(c,a) − pk(c,a) ≤ s(c) − t(q→c)`` and ``pk(c,a) − dr(c,a) ≤
   s(c) − t(c,a)``.

Cost: ``me·(t − l) + ml·l`` over all traversals, ``pk·`` pickups, ``dp·``
drops (stays cost nothing).

*Proof [P].* Count, in the clamped image of any schedule, each quantity
above: rows 1–3 are conservation laws of the real schedule (a border
cell sums those of the cells clamped to it), row 4 is the per-stop lemma
summed over the stops at c, and the cost counts a subset of the real
operations with their weights. So every schedule is a feasible point of
no larger cost, and the LP optimum is ≤ OPT, for every cost model with
non-negative weights and every state. It ignores that the robot stands
on tiles and that its walk is one connected walk (a circulation may
supply stops anywhere).

*Measured* (``benchmarks/bench_root_bounds.py``, 39 random instances
with proven optima, n = 6 / 8 / 10): bound ÷ OPT 0.971 / 0.931 / 0.921
against 0.884 / 0.873 / 0.811 for ``moment`` and 0.940 / 0.924 / 0.882
for ``marginal``, in 0.05–0.35 s. At the paper's sizes it is only 1–3 %
above ``moment`` where HiGHS finishes (regions of 140–540 cells, 0.2–26
s) and times out beyond, so regions above :data:`MAX_CELLS` cells are
declined.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import coo_matrix

from instances.cost import CostModel
from instances.instance import Instance
from lower_bounds.state import State, resolve

_DIRS = ((1, 0), (-1, 0), (0, 1), (0, -1))
_OPP = (1, 0, 3, 2)
#: Inputs with more region cells than this are declined.
MAX_CELLS = 400
#: Seconds HiGHS may take; an unfinished LP gives no bound (``None``).
TIME_LIMIT = 5.0


class _Rows:
    """Sparse rows ``Σ coef·x (op) rhs``, gathered as triplets."""

    def __init__(self) -> None:
        self.r: list[int] = []
        self.c: list[int] = []
        self.v: list[float] = []
        self.b: list[float] = []

    def add(self, terms: list[tuple[int, float]], rhs: float) -> None:
        row = len(self.b)
        for col, val in terms:
            self.r.append(row)
            self.c.append(col)
            self.v.append(val)
        self.b.append(rhs)

    def matrix(self, nv: int):
        return coo_matrix((self.v, (self.r, self.c)),
                          shape=(len(self.b), nv)).tocsr()

    def rhs(self) -> np.ndarray:
        return np.array(self.b)


def flow_lp_bound(instance: Instance, state: State | None = None,
                  cost: CostModel | None = None, margin: int = 2,
                  time_limit: float = TIME_LIMIT) -> float | None:
    """The flow LP bound (module docstring); ``None`` (declined) above
    :data:`MAX_CELLS` region cells, or when HiGHS does not prove the LP
    optimum within ``time_limit`` seconds."""
    state, cost = resolve(instance, state, cost)
    if state.is_goal(instance):
        return 0.0
    tiles, target, r = state.tiles, instance.target, state.robot
    pts = [*tiles, *target, r]
    x0 = min(p[0] for p in pts) - margin
    x1 = max(p[0] for p in pts) + margin
    y0 = min(p[1] for p in pts) - margin
    y1 = max(p[1] for p in pts) + margin
    w, h = x1 - x0 + 1, y1 - y0 + 1
    ncell = w * h
    if ncell > MAX_CELLS:
        return None

    def idx(x: int, y: int) -> int:
        return (y - y0) * w + (x - x0) if x0 <= x <= x1 and y0 <= y <= y1 \
            else -1

    cells = [(x, y) for y in range(y0, y1 + 1) for x in range(x0, x1 + 1)]
    nbr = np.full((ncell, 4), -1, dtype=np.int64)
    for i, (x, y) in enumerate(cells):
        for k, (dx, dy) in enumerate(_DIRS):
            nbr[i, k] = idx(x + dx, y + dy)
    border = [i for i in range(ncell) if (nbr[i] < 0).any()]
    T_, L_, DR, PK = 0, 4 * ncell, 8 * ncell, 12 * ncell
    PS = 16 * ncell                       # self pickups, per border cell
    DS = PS + len(border)                 # self drops
    tcells = [idx(*c) for c in target]
    END = DS + len(border)
    nv = END + len(tcells)
    bpos = {i: j for j, i in enumerate(border)}

    def v(base: int, i: int, k: int) -> int:
        return base + 4 * i + k

    eqs, ubs = _Rows(), _Rows()
    eq, ub = eqs.add, ubs.add

    ri = idx(*r)
    end_of = {i: END + j for j, i in enumerate(tcells)}
    carry = 1.0 if state.carrying else 0.0
    fixed = []                 # variables of edges leaving B: fixed to 0
    for i, c in enumerate(cells):
        start = 1.0 if i == ri else 0.0
        ks = [k for k in range(4) if nbr[i, k] >= 0]
        fixed.extend(v(base, i, k) for base in (T_, L_, DR, PK)
                     for k in range(4) if nbr[i, k] < 0)
        t_in = [v(T_, nbr[i, k], _OPP[k]) for k in ks]
        l_in = [v(L_, nbr[i, k], _OPP[k]) for k in ks]
        pk_by = [v(PK, nbr[i, k], _OPP[k]) for k in ks]
        dr_by = [v(DR, nbr[i, k], _OPP[k]) for k in ks]
        selfp = [PS + bpos[i]] if i in bpos else []
        selfd = [DS + bpos[i]] if i in bpos else []
        # 1. robot flow
        terms = [(a, 1.0) for a in t_in]
        terms += [(v(T_, i, k), -1.0) for k in ks]
        if i in end_of:
            terms.append((end_of[i], -1.0))
        eq(terms, -start)
        # 2. hand
        eq([*[(a, 1.0) for a in l_in],
            *[(v(PK, i, k), 1.0) for k in ks], *[(a, 1.0) for a in selfp],
            *[(v(L_, i, k), -1.0) for k in ks],
            *[(v(DR, i, k), -1.0) for k in ks],
            *[(a, -1.0) for a in selfd]], -(carry * start))
        # 3. cell
        eq([*[(a, 1.0) for a in pk_by], *[(a, 1.0) for a in selfp],
            *[(a, -1.0) for a in dr_by], *[(a, -1.0) for a in selfd]],
           float(c in tiles) - float(c in target))
        for k in ks:
            ub([(v(L_, i, k), 1.0), (v(T_, i, k), -1.0)], 0.0)
        if i in bpos:
            continue
        # 4. sides (off the border)
        for j, k in enumerate(ks):
            d, p = v(DR, i, k), v(PK, i, k)
            ub([(d, 1.0), (p, -1.0), *[(a, -1.0) for a in t_in],
                (t_in[j], 1.0)], start)
            ub([(p, 1.0), (d, -1.0), *[(a, -1.0) for a in t_in],
                (v(T_, i, k), 1.0)], start)
    eq([(END + j, 1.0) for j in range(len(tcells))], 1.0)

    me, ml = cost.move_empty, cost.move_loaded
    obj = np.zeros(nv)
    obj[T_:L_] = me
    obj[L_:DR] = ml - me
    obj[DR:PK] = cost.dropoff
    obj[PK:PS] = cost.pickup
    obj[PS:DS] = cost.pickup
    obj[DS:END] = cost.dropoff
    bounds = np.zeros((nv, 2))
    bounds[:, 1] = np.inf
    bounds[fixed, 1] = 0.0
    res = linprog(obj, A_ub=ubs.matrix(nv), b_ub=ubs.rhs(),
                  A_eq=eqs.matrix(nv), b_eq=eqs.rhs(), bounds=bounds,
                  method="highs", options={"time_limit": float(time_limit)})
    if res.status != 0:
        return None
    val = float(res.fun) - 1e-6   # solver tolerance
    weights = (me, ml, cost.pickup, cost.dropoff)
    if all(float(q).is_integer() for q in weights):
        val = float(np.ceil(val))  # every schedule costs an integer
    return max(val, 0.0)
