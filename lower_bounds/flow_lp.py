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

5. walk cuts (``cuts=True``, separated): let Y be the cells holding a
   tile in the state (r ∈ Y), and split every cell c ∉ Y into c⁻ → c⁺,
   an arc weighted by the drops into c; traversal c → q becomes the arc
   c⁺ → q⁻ weighted t(c,a) (c⁺ = c⁻ = c for c ∈ Y). For a misplaced
   cell m (in exactly one of the tiles and T) whose neighbours N(m) do
   not hold the robot, every set K of arcs of this graph that separates r
   from all y⁺, y ∈ N(m), has weight ≥ 1 (``standing=False`` splits no
   cell: then K is the traversals into a cell set X ⊇ N(m), r ∉ X). The
   LP point is cut by a minimum such K (``scipy.sparse.csgraph.
   maximum_flow``) when its weight is below 1; rows are added and HiGHS
   re-solves from its basis, for at most ``max_rounds`` rounds (every
   round's optimum is a valid bound).

Cost: ``me·(t − l) + ml·l`` over all traversals, ``pk·`` pickups, ``dp·``
drops (stays cost nothing).

*Proof [P].* Count, in the clamped image of any schedule, each quantity
above: rows 1–3 are conservation laws of the real schedule (a border
cell sums those of the cells clamped to it), row 4 is the per-stop lemma
summed over the stops at c, row 5 holds because m's tile must be
lifted, or a tile dropped into m, by the robot standing on a cell y of
N(m) (m is in the bounding box, so N(m) ⊆ B holds real cells of Z²),
and the robot stands only on cells that hold a tile: its clamped walk
from r to y, as a path r, …, y⁺ of the split graph, enters a cell c ∉ Y
only after a drop into c (a real cell outside B is never in Y, and a
drop into it is one into the border cell it is clamped to), so K
holds an arc of that path that is a traversal made or the split arc of
a cell with a drop: a weight ≥ 1 in the schedule's counts; and the
cost counts a subset of the real operations with their weights. So
every schedule is a feasible point of no larger cost, and the LP
optimum is ≤ OPT, for every cost model with non-negative weights and
every state. It ignores that the robot stands on tiles except on its
way to work that is due (row 5), that its walk is one walk in time
(row 5 only forces it to reach every place where work is due; a
circulation may still supply stops anywhere), and that a cell holds one
tile at a time (an optimal point may drop into an occupied cell whose
tile is lifted later).

*Potential.* The duals of a solved LP bound the LP of every other state
on the same region from below (only the right-hand sides change), so
:func:`flow_lp_potential` turns one solve into a linear lower bound for
all states: exact A* adds it to its heuristic.

*Measured* (``benchmarks/bench_root_bounds.py --sections small``, 53
random instances with proven optima, n = 6 / 8 / 10): bound ÷ OPT
0.982 / 0.955 / 0.940 with the walk cuts through split empty cells,
0.971 / 0.948 / 0.938 with walk cuts that ignore where the robot may
stand (``standing=False``), 0.971 / 0.931 / 0.921 without cuts, against
0.881 / 0.874 / 0.829 for ``moment`` and 0.940 / 0.928 / 0.889 for
``marginal``, in 0.1–0.6 s a call (about 4× the LP without cuts; load
3.5). The walk cuts (``standing=False``) raise the bound at 28 % of
1,620 random mid-schedule states. Solved as a MIP (all
variables integral, the cuts of the LP rounds, HiGHS 10 s) the same
rows give only +0.3 / +0.2 / +0.4 points more: what the relaxation
lacks is the order in time, not integrality. At the paper's sizes it
is only 1–3 % above ``moment`` where HiGHS finishes (regions of 140–540
cells, 0.2–26 s) and times out beyond, so regions above
:data:`MAX_CELLS` cells are declined. Near that limit a call takes
seconds (3–11 s at n = 14 with 300–400 cells, cuts included).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix

from instances.cost import CostModel
from instances.instance import Instance
from lower_bounds.state import State, resolve

_DIRS = ((1, 0), (-1, 0), (0, 1), (0, -1))
_OPP = (1, 0, 3, 2)
#: Inputs with more region cells than this are declined.
MAX_CELLS = 400
#: Seconds HiGHS may take (all cut rounds); an unfinished first LP gives
#: no bound (``None``), an unfinished cut round the last round's value.
#: Generous, so that the value does not depend on the machine's load (the
#: LPs up to :data:`MAX_CELLS` cells take 0.05–3 s with their cuts);
#: callers with a budget pass their own (``all_bounds(time_limit=)``).
TIME_LIMIT = 20.0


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
                  time_limit: float = TIME_LIMIT, cuts: bool = True,
                  max_rounds: int = 40, standing: bool = True
                  ) -> float | None:
    """The flow LP bound (module docstring); ``None`` (declined) above
    :data:`MAX_CELLS` region cells, or when HiGHS does not prove the LP
    optimum within ``time_limit`` seconds."""
    state, cost = resolve(instance, state, cost)
    if state.is_goal(instance):
        return 0.0
    sol = _solve(instance, state, cost, margin, time_limit, cuts,
                 max_rounds, standing)
    if sol is None:
        return None
    return lp_value_bound(sol.value, cost)


def lp_value_bound(value: float, cost: CostModel) -> float:
    """The bound an LP optimum ``value`` gives: less the solver tolerance,
    rounded up when every weight is an integer (every schedule then costs
    an integer)."""
    val = value - 1e-6   # solver tolerance
    weights = (cost.move_empty, cost.move_loaded, cost.pickup, cost.dropoff)
    if all(float(q).is_integer() for q in weights):
        val = float(np.ceil(val))
    return max(val, 0.0)


#: Subtracted from a potential's value: HiGHS' dual feasibility tolerance
#: (1e-7) times a generous count of operations.
POTENTIAL_TOL = 1e-4


@dataclass(frozen=True)
class FlowPotential:
    """A linear lower bound on the cost-to-go of *every* state, from the
    duals of one solved flow LP (:func:`flow_lp_potential`).

    ``value(tiles, robot, carrying)`` = ``const + Σ_{c ∈ tiles} tile[c̄]
    + robot[r̄] + carrying·carry[r̄] + Σ_k w_k·[cut k holds]`` with c̄ the
    clamp of c into the LP's region, minus :data:`POTENTIAL_TOL`.

    *Proof.* The LP of any state s on this region and target (rows 1–4;
    the clamp maps every state and schedule into it, see the module
    docstring) differs from the solved one only in its right-hand side
    b(s), which is linear in the indicators above. Its cut rows stay valid
    rows for s with right-hand side 1 when their premise holds in s (m
    misplaced in s, the robot on a cell whose both nodes lie on r's side
    of the cut, no tile of s clamped onto a split cell of the cut: then
    every walk of s to N(m) crosses the cut as in row 5's proof), and with
    right-hand side 0 otherwise (trivially). The duals y are feasible for
    the dual of every such LP (same columns, bounds and rows), so by weak
    duality y·b(s) ≤ LP(s) ≤ OPT(s). Tight (up to the tolerance) at the
    state it was solved for; a state far from it gets a weaker value
    (measured 0.43–0.67 of the cost-to-go on random reachable states of
    n = 5–6, against 0.82–0.89 for ``moment``), but along an optimal plan
    from there ``g + value`` stays at 0.92–1.00 of OPT, which is where a
    search needs it.
    """

    origin: tuple[int, int]
    w: int
    h: int
    const: float
    tile: np.ndarray
    robot: np.ndarray
    carry: np.ndarray
    target: frozenset
    cut_w: np.ndarray
    cut_m: tuple
    cut_robot: np.ndarray
    cut_split: tuple
    root: float

    def index(self, c) -> int:
        """The region cell that ``c`` is clamped to."""
        x0, y0 = self.origin
        x = min(max(c[0] - x0, 0), self.w - 1)
        y = min(max(c[1] - y0, 0), self.h - 1)
        return y * self.w + x

    def value(self, tiles, robot, carrying: bool = False) -> float:
        """The bound for the state ``(tiles, robot, carrying)``."""
        ri = self.index(robot)
        v = self.const + self.robot[ri]
        if carrying:
            v += self.carry[ri]
        held = np.zeros(self.w * self.h, dtype=bool)
        for c in tiles:
            i = self.index(c)
            held[i] = True
            v += self.tile[i]
        for k in range(len(self.cut_w)):
            m = self.cut_m[k]
            if (self.cut_robot[k, ri] and not held[self.cut_split[k]].any()
                    and (m in tiles) != (m in self.target)):
                v += self.cut_w[k]
        return float(v) - POTENTIAL_TOL


def flow_lp_potential(instance: Instance, state: State | None = None,
                      cost: CostModel | None = None, margin: int = 2,
                      time_limit: float = TIME_LIMIT, cuts: bool = True,
                      max_rounds: int = 40, standing: bool = True
                      ) -> FlowPotential | None:
    """The flow LP of ``state`` (default: the start) as a
    :class:`FlowPotential` for every state; ``None`` when the LP is
    declined or unsolved, or HiGHS' duals are not dual feasible within
    1e-7."""
    state, cost = resolve(instance, state, cost)
    if state.is_goal(instance):
        return None
    sol = _solve(instance, state, cost, margin, time_limit, cuts,
                 max_rounds, standing)
    if sol is None:
        return None
    st, y = sol.st, sol.duals
    ne, nu = st.n_eq, st.n_ub
    ye, yu, yc = y[:ne], y[ne:ne + nu], y[ne + nu:]
    if (len(yc) != len(sol.cut_meta) or (yu > 1e-7).any()
            or (yc < -1e-7).any()):
        return None
    ncell = sol.w * sol.h
    side = np.zeros(ncell)
    for i, rows in enumerate(st.side_rows):
        if rows:
            side[i] = yu[rows].sum()
    x0, y0 = sol.origin
    tcells = [(c[1] - y0) * sol.w + (c[0] - x0) for c in instance.target]
    keep = [k for k in range(len(yc)) if yc[k] > 1e-12]
    cell = [(i % sol.w + x0, i // sol.w + y0) for i in range(ncell)]
    meta = [sol.cut_meta[k] for k in keep]
    return FlowPotential(
        sol.origin, sol.w, sol.h,
        float(ye[-1] - ye[st.cell_row[tcells]].sum()),
        ye[st.cell_row].copy(), -ye[st.robot_row] + side,
        -ye[st.hand_row], frozenset(instance.target),
        yc[keep].copy(), tuple(cell[m] for m, _, _ in meta),
        (np.array([a for _, a, _ in meta], dtype=bool).reshape(
            len(meta), ncell)),
        tuple(np.asarray(c, dtype=np.int64) for _, _, c in meta),
        float(sol.value))


@dataclass(frozen=True)
class PotentialSet:
    """The maximum of several :class:`FlowPotential` (the flow LPs of
    several states, e.g. along a known schedule): a lower bound on the
    cost-to-go of every state, since each member is one (its docstring).
    Each member is tight near the state it was solved for, so the set is
    tight near all of them. ``root`` is the first member's LP value."""

    members: tuple[FlowPotential, ...]

    @property
    def root(self) -> float:
        return self.members[0].root

    def value(self, tiles, robot, carrying: bool = False) -> float:
        return max(p.value(tiles, robot, carrying) for p in self.members)


def flow_lp_potentials(instance: Instance, states, cost: CostModel | None
                       = None, time_limit: float = TIME_LIMIT,
                       first: FlowPotential | None = None
                       ) -> PotentialSet | None:
    """A :class:`PotentialSet` of ``first`` (if given) and the flow-LP
    potentials of ``states`` (solved in order within ``time_limit`` in
    all; declined or unsolved ones are left out); ``None`` if empty."""
    members = [] if first is None else [first]
    end = time.perf_counter() + time_limit
    for st in states:
        left = end - time.perf_counter()
        if left <= 0:
            break
        p = flow_lp_potential(instance, st, cost, time_limit=left)
        if p is not None:
            members.append(p)
    return PotentialSet(tuple(members)) if members else None


@dataclass
class _Solved:
    """One solved LP: its value, the region and, per row, the duals of
    the last round HiGHS finished; per cut row its premise."""

    value: float
    origin: tuple[int, int]
    w: int
    h: int
    st: _Structure
    duals: np.ndarray
    cut_meta: list[tuple[int, np.ndarray, np.ndarray]]


def _solve(instance: Instance, state: State, cost: CostModel, margin: int,
           time_limit: float, cuts: bool, max_rounds: int,
           standing: bool) -> _Solved | None:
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

    tcells = tuple(sorted((c[1] - y0) * w + (c[0] - x0) for c in target))
    st = _structure(w, h, tcells)
    ri = (r[1] - y0) * w + (r[0] - x0)
    b_eq = np.zeros(st.n_eq)
    b_eq[st.robot_row[ri]] = -1.0
    b_eq[st.hand_row[ri]] = -1.0 if state.carrying else 0.0
    for c in tiles:
        b_eq[st.cell_row[(c[1] - y0) * w + (c[0] - x0)]] += 1.0
    for i in tcells:
        b_eq[st.cell_row[i]] -= 1.0
    b_eq[-1] = 1.0
    b_ub = np.zeros(st.n_ub)
    b_ub[st.side_rows[ri]] = 1.0
    nv, (T_, L_, DR, PK, PS, DS, END) = st.nv, st.bases
    me, ml = cost.move_empty, cost.move_loaded
    obj = np.zeros(nv)
    obj[T_:L_] = me
    obj[L_:DR] = ml - me
    obj[DR:PK] = cost.dropoff
    obj[PK:PS] = cost.pickup
    obj[PS:DS] = cost.pickup
    obj[DS:END] = cost.dropoff
    upper = np.full(nv, np.inf)
    upper[st.fixed] = 0.0
    deadline = time.perf_counter() + time_limit
    lp = _Lp(obj, upper, st, b_eq, b_ub)
    val = lp.solve(deadline)
    if val is None:
        return None
    duals = lp.duals()
    meta: list[tuple[int, np.ndarray, np.ndarray]] = []
    if cuts:
        need = _needs(tiles ^ target, (x0, y0), st, w, ri)
        held = np.ones(ncell, dtype=bool)
        if standing:
            held[:] = False
            for c in tiles:
                held[(c[1] - y0) * w + (c[0] - x0)] = True
        for _ in range(max_rounds):
            rows, new_meta = _violated_cuts(lp.x, st, need, held, ri)
            if not rows:
                break
            lp.add_cuts(rows)
            v = lp.solve(deadline)
            if v is None:
                break          # keep the last proven value
            val = v
            meta += new_meta
            duals = lp.duals()
    return _Solved(val, (x0, y0), w, h, st, duals, meta)


class _Lp:
    """The LP in HiGHS, kept between cut rounds (warm re-solves)."""

    def __init__(self, obj: np.ndarray, upper: np.ndarray, st: _Structure,
                 b_eq: np.ndarray, b_ub: np.ndarray) -> None:
        import highspy

        self.h = h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        nv = len(obj)
        h.addVars(nv, np.zeros(nv), upper)
        h.changeColsCost(nv, np.arange(nv, dtype=np.int32), obj)
        for a, lo, hi in ((st.a_eq, b_eq, b_eq),
                          (st.a_ub, np.full(len(b_ub), -np.inf), b_ub)):
            h.addRows(a.shape[0], lo, hi, a.nnz, a.indptr[:-1]
                      .astype(np.int32), a.indices.astype(np.int32),
                      a.data.astype(np.float64))
        self.x = np.zeros(nv)

    def solve(self, deadline: float) -> float | None:
        import highspy

        left = deadline - time.perf_counter()
        if left <= 0:
            return None
        self.h.setOptionValue("time_limit", float(left))
        self.h.run()
        if self.h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        self.x = np.asarray(self.h.getSolution().col_value)
        return float(self.h.getInfo().objective_function_value)

    def duals(self) -> np.ndarray:
        """The row duals of the last solve (equality rows, side rows, cut
        rows in order): ``Σ duals · rhs`` is the LP value."""
        return np.asarray(self.h.getSolution().row_dual, dtype=float)

    def add_cuts(self, rows: list[np.ndarray]) -> None:
        """``Σ_{j ∈ row} x_j ≥ 1`` for each row (then re-solved from the
        current basis, without presolve)."""
        self.h.setOptionValue("presolve", "off")
        starts = np.cumsum([0, *map(len, rows[:-1])]).astype(np.int32)
        idx = np.concatenate([np.asarray(r, dtype=np.int32) for r in rows])
        self.h.addRows(len(rows), np.ones(len(rows)),
                       np.full(len(rows), np.inf), len(idx), starts, idx,
                       np.ones(len(idx)))


def _needs(misplaced, origin: tuple[int, int], st: _Structure, w: int,
           ri: int) -> list[tuple[int, np.ndarray]]:
    """For every misplaced cell m (a pickup from it or a drop into it is
    due) whose neighbours do not hold the robot: m's index and its
    neighbours' indices in the region (the robot must stand on one)."""
    x0, y0 = origin
    out = []
    for (x, y) in sorted(misplaced):
        m = (y - y0) * w + (x - x0)
        row = st.nbr[m]
        nb = row[row >= 0]
        if ri not in nb:
            out.append((m, nb))
    return out


def _violated_cuts(x: np.ndarray, st: _Structure,
                   need: list[tuple[int, np.ndarray]], held: np.ndarray,
                   ri: int) -> tuple[list[np.ndarray], list[tuple]]:
    """Walk cuts (row 5) the LP point violates: for each needed neighbour
    set N, a minimum cut K between r and N's cells in the split graph
    (cells not ``held`` split by their drops), when its weight is below
    1, gives the row Σ_{t ∈ K} t + Σ_{c split in K} drops into c ≥ 1.
    Also, per row, its premise ``(m, cells whose both nodes are on r's
    side, the split cells cut)``."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order, maximum_flow

    ncell = len(held)
    empty = np.nonzero(~held)[0]
    # node ids: cell c is c⁻ (= c⁺ when held); c⁺ of a split cell is
    # ncell + its rank among the split cells; the sink is last.
    out_node = np.arange(ncell)
    out_node[empty] = ncell + np.arange(len(empty))
    nn = ncell + len(empty)
    sink = nn
    t = x[: 4 * ncell].reshape(ncell, 4)
    src, dst, cap = [], [], []
    for k in range(4):
        i = np.nonzero(t[:, k] > 1e-9)[0]
        src.append(out_node[i])
        dst.append(st.nbr[i, k])
        cap.append(t[i, k])
    if len(empty):
        drops = (st.drops_into @ x)[empty]
        keep = drops > 1e-9
        src.append(empty[keep])
        dst.append(out_node[empty[keep]])
        cap.append(drops[keep])
    scale = 1 << 20
    # One graph per round: the weighted arcs, and an arc c⁺ → sink for
    # every cell c whose capacity is set per needed set N (0 elsewhere).
    src_a = np.concatenate([*src, out_node])
    dst_a = np.concatenate([*dst, np.full(ncell, sink)])
    cap_a = np.concatenate(cap)
    icap = np.floor(np.minimum(cap_a, 1000.0) * scale).astype(np.int32)
    g = csr_matrix((np.concatenate([icap, np.ones(ncell, np.int32)]),
                    (src_a, dst_a)), shape=(nn + 1, nn + 1))
    g.sum_duplicates()
    g.sort_indices()
    # position of each c⁺ → sink arc in g.data (sink is the last column)
    sink_pos = g.indptr[out_node + 1] - 1
    base = g.data.copy()
    base[sink_pos] = 0
    rows, meta = [], []
    seen: set[bytes] = set()
    ok = st.nbr >= 0
    nbr0 = np.where(ok, st.nbr, 0)
    for m, nb in need:
        g.data = base.copy()
        g.data[sink_pos[nb]] = 4 * scale
        res = maximum_flow(g, ri, sink)
        if res.flow_value >= scale - 16:        # cut ≥ 1 (up to rounding)
            continue
        resid = g - res.flow
        resid.data = (resid.data > 0).astype(np.int8)
        resid.eliminate_zeros()
        reach = np.zeros(nn + 1, dtype=bool)
        reach[breadth_first_order(resid, ri, directed=True,
                                  return_predecessors=False)] = True
        if reach[sink]:
            continue
        in_r, out_r = reach[:ncell], reach[out_node]
        # traversals c → q with c⁺ on r's side and q⁻ not (4·c + k) ...
        into = ok & out_r[:, None] & ~in_r[nbr0]
        parts = [np.nonzero(into.ravel())[0]]
        # ... and the drops into every split cell cut between c⁻ and c⁺
        cut_split = np.nonzero(in_r & ~out_r)[0]
        for c in cut_split:
            a, b = st.drops_into.indptr[c:c + 2]
            parts.append(st.drops_into.indices[a:b])
        row = np.sort(np.concatenate(parts))
        key = row.tobytes()
        if len(row) and key not in seen:
            seen.add(key)
            rows.append(row)
            meta.append((m, in_r & out_r, cut_split))
    return rows, meta


@dataclass(frozen=True)
class _Structure:
    """The LP's matrices for one region shape and target (the right-hand
    sides carry the state: robot cell, carried tile, tiles)."""

    nv: int
    bases: tuple[int, ...]
    a_eq: Any
    a_ub: Any
    n_eq: int
    n_ub: int
    fixed: np.ndarray
    robot_row: np.ndarray
    hand_row: np.ndarray
    cell_row: np.ndarray
    side_rows: tuple[list[int], ...]
    nbr: np.ndarray
    drops_into: Any          # cells × variables: the drops into each cell


@lru_cache(maxsize=64)
def _structure(w: int, h: int, tcells: tuple[int, ...]) -> _Structure:
    ncell = w * h

    def idx(x: int, y: int) -> int:
        return y * w + x if 0 <= x < w and 0 <= y < h else -1

    nbr = np.full((ncell, 4), -1, dtype=np.int64)
    for i in range(ncell):
        x, y = i % w, i // w
        for k, (dx, dy) in enumerate(_DIRS):
            nbr[i, k] = idx(x + dx, y + dy)
    border = [i for i in range(ncell) if (nbr[i] < 0).any()]
    T_, L_, DR, PK = 0, 4 * ncell, 8 * ncell, 12 * ncell
    PS = 16 * ncell                       # self pickups, per border cell
    DS = PS + len(border)                 # self drops
    END = DS + len(border)
    nv = END + len(tcells)
    bpos = {i: j for j, i in enumerate(border)}
    end_of = {i: END + j for j, i in enumerate(tcells)}

    def v(base: int, i: int, k: int) -> int:
        return base + 4 * i + k

    eqs, ubs, drops = _Rows(), _Rows(), _Rows()
    eq, ub = eqs.add, ubs.add
    robot_row = np.zeros(ncell, dtype=np.int64)
    hand_row = np.zeros(ncell, dtype=np.int64)
    cell_row = np.zeros(ncell, dtype=np.int64)
    side_rows: list[list[int]] = [[] for _ in range(ncell)]
    fixed = []                 # variables of edges leaving B: fixed to 0
    for i in range(ncell):
        ks = [k for k in range(4) if nbr[i, k] >= 0]
        fixed.extend(v(base, i, k) for base in (T_, L_, DR, PK)
                     for k in range(4) if nbr[i, k] < 0)
        t_in = [v(T_, nbr[i, k], _OPP[k]) for k in ks]
        l_in = [v(L_, nbr[i, k], _OPP[k]) for k in ks]
        pk_by = [v(PK, nbr[i, k], _OPP[k]) for k in ks]
        dr_by = [v(DR, nbr[i, k], _OPP[k]) for k in ks]
        selfp = [PS + bpos[i]] if i in bpos else []
        selfd = [DS + bpos[i]] if i in bpos else []
        # 1. robot flow (rhs −[c = r])
        terms = [(a, 1.0) for a in t_in]
        terms += [(v(T_, i, k), -1.0) for k in ks]
        if i in end_of:
            terms.append((end_of[i], -1.0))
        robot_row[i] = len(eqs.b)
        eq(terms, 0.0)
        # 2. hand (rhs −[c = r]·carrying)
        hand_row[i] = len(eqs.b)
        eq([*[(a, 1.0) for a in l_in],
            *[(v(PK, i, k), 1.0) for k in ks], *[(a, 1.0) for a in selfp],
            *[(v(L_, i, k), -1.0) for k in ks],
            *[(v(DR, i, k), -1.0) for k in ks],
            *[(a, -1.0) for a in selfd]], 0.0)
        # 3. cell (rhs [c ∈ C] − [c ∈ T])
        cell_row[i] = len(eqs.b)
        eq([*[(a, 1.0) for a in pk_by], *[(a, 1.0) for a in selfp],
            *[(a, -1.0) for a in dr_by], *[(a, -1.0) for a in selfd]], 0.0)
        drops.add([(a, 1.0) for a in (*dr_by, *selfd)], 0.0)
        for k in ks:
            ub([(v(L_, i, k), 1.0), (v(T_, i, k), -1.0)], 0.0)
        if i in bpos:
            continue
        # 4. sides, off the border (rhs [c = r])
        for j, k in enumerate(ks):
            d, p = v(DR, i, k), v(PK, i, k)
            side_rows[i].append(len(ubs.b))
            ub([(d, 1.0), (p, -1.0), *[(a, -1.0) for a in t_in],
                (t_in[j], 1.0)], 0.0)
            side_rows[i].append(len(ubs.b))
            ub([(p, 1.0), (d, -1.0), *[(a, -1.0) for a in t_in],
                (v(T_, i, k), 1.0)], 0.0)
    eq([(END + j, 1.0) for j in range(len(tcells))], 1.0)
    return _Structure(nv, (T_, L_, DR, PK, PS, DS, END), eqs.matrix(nv),
                      ubs.matrix(nv), len(eqs.b), len(ubs.b),
                      np.array(fixed, dtype=np.int64), robot_row, hand_row,
                      cell_row, tuple(side_rows), nbr, drops.matrix(nv))
