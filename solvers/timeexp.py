"""The time-expanded model shared by the exact models ``cpsat`` and ``ilp``.

Both backends build their formulation from one :class:`TimeModel` — cell
region, grid arcs, horizon, per-step domain fixings, dominance rules,
integer objective weights — so that the two formulations can be compared
line by line (ALGORITHMS.md §7.2, §7.3). This module also holds what the
two drivers share: bounds, the proven region, hint trajectories, decoding,
and the solve loop :func:`run_exact` with its optimality bookkeeping.

Soundness (proved here, see :func:`proven_region`, :func:`proven_horizon`)
-------------------------------------------------------------------------
Let ``g(d) = w_p + w_d + w_l·m(d)`` with ``m(1) = 1``, ``m(2) = 0`` and
``m(d) = d − 2`` (d ≥ 3) be the least cost of one trip over L1 distance
``d`` (ALGORITHMS.md §6), and let ``c'(D)`` be the cheapest multiset of
hop lengths summing to ``D`` (an unbounded knapsack over ``g``). On Z² any
chain of trips from ``p`` to ``q`` has hop lengths summing to at least
``d(p, q)`` with the same parity, and dropping 2 from a hop never raises
``g``; so ``c'(d(p, q))`` is a lower bound on the chain cost, and ``c'`` is
a metric (concatenating multisets). For unit weights ``c' = c``, the trip
metric of §6. With ``LB' =`` the min-cost perfect matching S→T under
``c'`` and ``UB`` the cost of a known schedule, no plan of cost ≤ UB puts
a tile on a cell ``v`` with ``min_{s,t} c'(s,v) + c'(v,t) − c'(s,t) > UB −
LB'`` (the chain through ``v`` pays that excess above a perfect matching,
§7.1). The robot stands on tiles, so its cells lie in the region as well.
Since ``c'(D) ≥ α·D`` with ``α = min(w_l, (w_p + w_d)/2)`` and ``c'(D) ≤
w_p + w_d + w_l·D``, every such cell lies within L1 distance
``(UB − LB' + w_p + w_d + (w_l − α)·D_max) / (2α)`` of bbox(S ∪ T), so the
region is finite and enumerated exactly when ``α > 0``. A plan of cost
≤ UB has at most ``UB / ω`` operations, ``ω = min(w_me, w_ml, (w_p +
w_d)/2)`` (pickups and dropoffs pair up), which gives the horizon when
``ω > 0``. In the unit model: region as in §7.1 and ``H = UB``. When
``α = 0`` or ``ω = 0`` (e.g. the λ-model, free pickups) neither is
provable: the drivers then use bbox + margin and a given/derived horizon
and never claim ``optimal`` unless the cost meets a proven lower bound.

Dominance rules (valid for all non-negative weights): nops form a suffix;
no pickup of ``p`` directly followed by a dropoff at ``p``, no dropoff at
``q`` directly followed by a pickup of ``q``, no move ``u→w`` directly
followed by ``w→u`` (each pair returns to the same state: delete it); no
move directly before a nop or at the last step (trailing moves can be
trimmed, the end cell is free). Hints are simplified the same way first.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from instances.cost import CostModel
from instances.geometry import Cell, bounding_box, manhattan, neighbours
from instances.instance import Instance
from instances.result import Result, Status
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule
from instances.verify import verify

EPS = 1e-9
#: Share of the time limit the root flow LP (potential rows) may take.
POTENTIAL_SHARE = 0.2
NOP, MV, PK, DP = "nop", "mv", "pk", "dp"


# ---------------------------------------------------------------- weights
def integer_weights(cost: CostModel, max_den: int = 10_000
                    ) -> tuple[tuple[int, int, int, int], int]:
    """Scale the four weights to integers.

    Returns ``((me, ml, pk, dp), scale)`` with ``w = int_w / scale``
    exactly; raises ``ValueError`` when a weight is not a fraction with
    denominator ≤ ``max_den`` (CP-SAT needs integer objective
    coefficients).
    """
    ws = (cost.move_empty, cost.move_loaded, cost.pickup, cost.dropoff)
    fr = [Fraction(w).limit_denominator(max_den) for w in ws]
    for w, f in zip(ws, fr, strict=True):
        if abs(float(f) - w) > 1e-12 * max(1.0, abs(w)):
            raise ValueError(f"cost weight {w} is not a simple fraction")
    scale = math.lcm(*(f.denominator for f in fr))
    ints = tuple(int(f * scale) for f in fr)
    return ints, scale  # type: ignore[return-value]


def trip_cost(cost: CostModel, d: int) -> float:
    """``g(d)``: least cost of one trip over L1 distance ``d ≥ 1``."""
    m = 1 if d == 1 else max(d - 2, 0)
    return cost.pickup + cost.dropoff + cost.move_loaded * m


class ChainMetric:
    """``c'(D)``: the cheapest hop multiset summing to ``D`` (a metric,
    a lower bound on any chain of trips over distance ``D``)."""

    def __init__(self, cost: CostModel):
        self.cost = cost
        self.table = [0.0]

    def __call__(self, d: int) -> float:
        t = self.table
        while len(t) <= d:
            k = len(t)
            t.append(min(trip_cost(self.cost, h) + t[k - h]
                         for h in range(1, k + 1)))
        return t[d]

    @property
    def alpha(self) -> float:
        """``c'(D) ≥ alpha·D`` for all D."""
        c = self.cost
        return min(c.move_loaded, (c.pickup + c.dropoff) / 2)


def op_rate(cost: CostModel) -> float:
    """``ω``: every plan of cost ``C`` has at most ``C/ω`` operations."""
    return min(cost.move_empty, cost.move_loaded,
               (cost.pickup + cost.dropoff) / 2)


def chain_matching(instance: Instance, cost: CostModel,
                   metric: ChainMetric | None = None) -> float:
    """Min-cost perfect matching S→T under ``c'`` (= ``trip_matching`` of
    ALGORITHMS.md §6 in the unit model): a lower bound on the cost."""
    from scipy.optimize import linear_sum_assignment

    metric = metric or ChainMetric(cost)
    s = sorted(instance.start)
    t = sorted(instance.target)
    mat = [[metric(manhattan(a, b)) for b in t] for a in s]
    rows, cols = linear_sum_assignment(mat)
    return float(sum(mat[i][j] for i, j in zip(rows, cols, strict=True)))


# ---------------------------------------------------------------- region
def _box_cells(box: tuple[int, int, int, int], margin: int) -> list[Cell]:
    x0, y0, x1, y1 = box
    return [(x, y) for x in range(x0 - margin, x1 + margin + 1)
            for y in range(y0 - margin, y1 + margin + 1)]


def bbox_region(instance: Instance, margin: int) -> frozenset[Cell]:
    """bbox(S ∪ T) grown by ``margin`` cells on each side."""
    box = bounding_box(instance.start | instance.target)
    return frozenset(_box_cells(box, margin))


#: Cell × pair evaluations above which :func:`proven_region` declines.
REGION_WORK_LIMIT = 20_000_000


def proven_region(instance: Instance, cost: CostModel, ub: float,
                  lb_chain: float, metric: ChainMetric | None = None
                  ) -> frozenset[Cell] | None:
    """All cells a plan of cost ≤ ``ub`` can ever put a tile on.

    ``lb_chain`` must be :func:`chain_matching` under the same metric.
    Returns ``None`` when the region is not provably finite (``α = 0``).
    """
    metric = metric or ChainMetric(cost)
    alpha = metric.alpha
    if alpha <= 0:
        return None
    S, T = sorted(instance.start), sorted(instance.target)
    cells = instance.start | instance.target
    box = bounding_box(cells)
    dmax = max(manhattan(a, b) for a in S for b in T)
    k = ub - lb_chain
    wpd = cost.pickup + cost.dropoff
    margin = math.floor((k + wpd + (cost.move_loaded - alpha) * dmax)
                        / (2 * alpha) + EPS)
    margin = max(margin, 0)
    x0, y0, x1, y1 = box
    work = (x1 - x0 + 1 + 2 * margin) * (y1 - y0 + 1 + 2 * margin)
    if work * len(S) * len(T) > REGION_WORK_LIMIT:
        # Too large to enumerate (and far too large for the time-expanded
        # models): no proven region, so no optimality claim rests on one.
        return None
    cst = {(a, b): metric(manhattan(a, b)) for a in S for b in T}
    out = set(cells)
    for v in _box_cells(box, margin):
        if v in out:
            continue
        ds = [metric(manhattan(a, v)) for a in S]
        dt = [metric(manhattan(v, b)) for b in T]
        best = min(ds[i] + dt[j] - cst[a, b] for i, a in enumerate(S)
                   for j, b in enumerate(T))
        if best <= k + EPS:
            out.add(v)
    return frozenset(out)


def proven_horizon(cost: CostModel, ub: float) -> int | None:
    """Most operations a plan of cost ≤ ``ub`` can have (``None`` if not
    bounded, i.e. some operation kind is free)."""
    w = op_rate(cost)
    if w <= 0:
        return None
    return math.floor(ub / w + EPS)


# ---------------------------------------------------------------- model
@dataclass(frozen=True)
class PotentialRow:
    """:meth:`TimeModel.potential_row`: ``Σ tile[i]·x[i,t] + Σ
    robot[i]·r[i,t] + c[t]·carry[robot cell] + const + Σ_k w_k·[cut k]
    ≤ unit·(z[H] − z[t])`` (``z`` in objective units); cut ``k`` =
    ``(w, side, m, m_in_target, blocked)`` holds when the robot is on a
    cell of ``side``, cell ``m`` is misplaced and no cell of ``blocked``
    holds a tile."""

    unit: int
    const: int
    tile: tuple[int, ...]
    robot: tuple[int, ...]
    carry: tuple[int, ...]
    cuts: tuple[tuple[int, tuple[int, ...], int, bool, tuple[int, ...]],
                ...]


@dataclass
class TimeModel:
    """One time-expanded model: the data both formulations are built from.

    Cells are indexed ``0..V−1``; ``arcs[a] = (i, j)`` are ordered pairs of
    adjacent region cells, used by moves (robot ``i → j``), pickups (robot
    on ``i`` lifts ``j``) and dropoffs (robot on ``i`` fills ``j``). Steps
    are ``t = 0..H−1``, states ``t = 0..H``. ``r_from[i]``: earliest state
    at which the robot can be on cell ``i``; ``x_from[i]``: earliest state
    at which cell ``i`` can differ from S (Z² distances from r0).
    """

    instance: Instance
    cells: tuple[Cell, ...]
    horizon: int
    weights: tuple[int, int, int, int]
    scale: int
    #: a :class:`lower_bounds.flow_lp.FlowPotential` of the start (or
    #: ``None``): written as a cost-to-go row at every state
    potential: Any = None
    index: dict[Cell, int] = field(init=False)
    arcs: tuple[tuple[int, int], ...] = field(init=False)
    out_arcs: tuple[tuple[int, ...], ...] = field(init=False)
    in_arcs: tuple[tuple[int, ...], ...] = field(init=False)
    start: frozenset[int] = field(init=False)
    target: frozenset[int] = field(init=False)
    r0: int = field(init=False)
    r_from: tuple[int, ...] = field(init=False)
    x_from: tuple[int, ...] = field(init=False)
    phi_t: tuple[int, ...] = field(init=False)
    phi_s: tuple[int, ...] = field(init=False)
    dual_t: tuple[tuple[int, ...], int] | None = field(init=False)
    dual_s: tuple[tuple[int, ...], int] | None = field(init=False)

    def __post_init__(self) -> None:
        self.cells = tuple(sorted(self.cells, key=lambda c: (c[1], c[0])))
        self.index = {c: i for i, c in enumerate(self.cells)}
        arcs = []
        for i, c in enumerate(self.cells):
            for nb in neighbours(c):
                j = self.index.get(nb)
                if j is not None:
                    arcs.append((i, j))
        self.arcs = tuple(arcs)
        outs: list[list[int]] = [[] for _ in self.cells]
        ins: list[list[int]] = [[] for _ in self.cells]
        for a, (i, j) in enumerate(arcs):
            outs[i].append(a)
            ins[j].append(a)
        self.out_arcs = tuple(map(tuple, outs))
        self.in_arcs = tuple(map(tuple, ins))
        inst = self.instance
        self.start = frozenset(self.index[c] for c in inst.start)
        self.target = frozenset(self.index[c] for c in inst.target)
        self.r0 = self.index[inst.robot]
        d = [manhattan(inst.robot, c) for c in self.cells]
        self.r_from = tuple(d)
        # A cell outside S can hold a tile only after a pickup and a drop
        # next to it: state >= d + 1. A cell of S can be emptied by a
        # pickup from a neighbour: state >= d (>= 2 for the robot's cell).
        self.x_from = tuple(
            (di + 1) if i not in self.start else (2 if di == 0 else di)
            for i, di in enumerate(d))
        # Potentials (ALGORITHMS.md §6), in scaled integer units: a tile on
        # v still costs >= phi_t[v] = min_q c'(v, q) to reach T, and cost
        # >= phi_s[v] = min_s c'(s, v) to get there from S.
        we, wl, wp, wd = self.weights
        sc = self.scale
        metric = ChainMetric(CostModel(we / sc, wl / sc, wp / sc, wd / sc))

        def phi(c: Cell, cells: frozenset[Cell]) -> int:
            v = min(metric(manhattan(c, q)) for q in cells)
            return math.floor(v * sc + EPS)

        self.phi_t = tuple(phi(c, inst.target) for c in self.cells)
        self.phi_s = tuple(phi(c, inst.start) for c in self.cells)
        self.dual_t, self.dual_s = _kr_potentials(self)

    def potential_cuts(self) -> list[tuple[str, tuple[int, ...], int, int]]:
        """Linear bounds on the cost still to pay / already paid at state t.

        Rows ``(side, coef, const, carry)``: side ``"rest"`` means
        ``Σ_v coef[v]·x[v,t] + const + carry·c[t] ≤ z[H] − z[t]``, side
        ``"done"`` means ``… ≤ z[t]``. Proof: the trips still to come move
        the tiles of ``C_t`` (the carried one from its drop cell) onto T,
        so they cost at least the c'-matching ``C_t → T`` (§6), and by LP
        duality at least ``Σ_{v∈C_t} α_v + Σ_T β`` for any feasible dual;
        with ``β ≤ 0`` every ``α_v = min_t c'(v,t) − β_t ≥ 0``, so the
        carried tile adds ``≥ w_d`` (its drop). Symmetrically for the trips
        done (``S → C_t ∪ {p}`` plus the pending pickup ``w_p``). The
        potentials ``phi`` are the dual with ``β = 0``; the ``dual_*`` rows
        are an optimal dual (Kantorovich–Rubinstein: a metric's transport
        optimum has a Lipschitz dual, shifted to ``β ≤ 0`` without loss),
        so at t = 0 they equal the matching bound.
        """
        wd, wp = self.weights[3], self.weights[2]
        rows = [("rest", self.phi_t, 0, wd), ("done", self.phi_s, 0, 0)]
        if self.dual_t is not None:
            rows.append(("rest", self.dual_t[0], self.dual_t[1], wd))
        if self.dual_s is not None:
            rows.append(("done", self.dual_s[0], self.dual_s[1], wp))
        return rows


    @property
    def n(self) -> int:
        return self.instance.n

    @property
    def unit_objective(self) -> bool:
        """All four integer weights equal (objective = w·#operations)."""
        return len(set(self.weights)) == 1

    # Domain fixings, shared by both backends -------------------------
    def x_fixed(self, i: int, t: int) -> int | None:
        """0/1 when ``x[i, t]`` is fixed by the boundary or reachability,
        else ``None``."""
        s = 1 if i in self.start else 0
        if t == 0 or t < self.x_from[i]:
            return s
        if t == self.horizon:
            return 1 if i in self.target else 0
        return None

    def r_allowed(self, i: int, t: int) -> bool:
        return t >= self.r_from[i]

    def c_fixed(self, t: int) -> int | None:
        return 0 if t in (0, self.horizon) else None

    def action_allowed(self, kind: str, a: int, t: int) -> bool:
        """Whether action variable ``kind[arc a, step t]`` exists."""
        i, j = self.arcs[a]
        if not self.r_allowed(i, t):
            return False
        H = self.horizon
        if kind == MV:
            # no trailing move; the target cell must be reachable by t+1
            return (t < H - 1 and self.r_allowed(j, t + 1)
                    and self.x_fixed(j, t) != 0)
        if kind == PK:
            return (t < H - 1 and self.x_fixed(j, t) != 0
                    and self.x_fixed(j, t + 1) != 1)
        if kind == DP:
            return (t >= 1 and self.x_fixed(j, t) != 1
                    and self.x_fixed(j, t + 1) != 0)
        raise ValueError(kind)

    def undo_pairs(self) -> list[tuple[str, int, str, int]]:
        """Forbidden consecutive (kind, arc, kind', arc') pairs: pickup p /
        dropoff p, dropoff q / pickup q (same arc), move u→w / move w→u."""
        rev = {arc: a for a, arc in enumerate(self.arcs)}
        out = []
        for a, (i, j) in enumerate(self.arcs):
            out.append((PK, a, DP, a))
            out.append((DP, a, PK, a))
            out.append((MV, a, MV, rev[j, i]))
        return out

    def stats(self) -> dict[str, int]:
        out = {"cells": len(self.cells), "arcs": len(self.arcs),
               "horizon": self.horizon}
        if self.potential is not None:
            out["potential_cuts"] = len(self.potential.cut_w)
        return out

    def potential_row(self, unit: int) -> PotentialRow | None:
        """The flow potential in integer coefficients (``unit`` per
        objective unit), or ``None`` without one.

        Proof: ``FlowPotential.value`` is a lower bound on the cost-to-go
        of every state (its docstring); with ``K = unit·scale`` each of
        its terms is rounded *down* to a multiple of ``1/K`` times a 0/1
        indicator, so ``K·value(s) ≥ row(s)`` on every state ``s``, and
        ``z`` counts cost in units of ``1/scale``. The
        carried-tile term ``carry[r̄]·c`` and each cut's premise (robot on
        its side ∧ ``m`` misplaced ∧ no tile on its split cells) are
        products; :func:`solvers.formulation.build` writes them as
        variables bounded below by their linearisation, which equals the
        product on 0/1 points, so ``row ≤ K·(z[H] − z[t])`` holds on every
        plan of the model."""
        pot = self.potential
        if pot is None:
            return None
        from lower_bounds.flow_lp import POTENTIAL_TOL

        K = unit * self.scale
        idx = [pot.index(c) for c in self.cells]
        tile = tuple(math.floor(K * float(pot.tile[k])) for k in idx)
        robot = tuple(math.floor(K * float(pot.robot[k])) for k in idx)
        carry = tuple(math.floor(K * float(pot.carry[k])) for k in idx)
        const = math.floor(K * (pot.const - POTENTIAL_TOL))
        cuts = []
        for k in range(len(pot.cut_w)):
            w = math.floor(K * float(pot.cut_w[k]))
            m = self.index.get(pot.cut_m[k])
            if w <= 0 or m is None:
                continue  # dropping a term of weight >= 0 stays valid
            side = tuple(i for i, j in enumerate(idx) if pot.cut_robot[k, j])
            split = set(int(q) for q in pot.cut_split[k])
            blocked = tuple(i for i, j in enumerate(idx) if j in split)
            cuts.append((w, side, m, pot.cut_m[k] in pot.target, blocked))
        return PotentialRow(unit, const, tile, robot, carry, tuple(cuts))

    # Hints and decoding ----------------------------------------------
    def trajectory(self, schedule: Schedule) -> Trajectory | None:
        """The schedule as per-step states and actions padded with nops,
        or ``None`` if it does not fit the model (cells, horizon, rules)."""
        ops = schedule.operations
        if len(ops) > self.horizon:
            return None
        idx = self.index
        tiles = set(self.start)
        r = self.r0
        carrying = False
        arc_of = {arc: a for a, arc in enumerate(self.arcs)}
        states = [(frozenset(tiles), r, carrying)]
        actions: list[tuple[str, int]] = []
        for t, op in enumerate(ops):
            j = idx.get(op.cell)
            if j is None or (r, j) not in arc_of:
                return None
            a = arc_of[r, j]
            if op.kind == MOVE:
                kind = MV
                r = j
            elif op.kind == PICKUP:
                kind = PK
                tiles.discard(j)
                carrying = True
            else:
                kind = DP
                tiles.add(j)
                carrying = False
            if not self.action_allowed(kind, a, t):
                return None
            actions.append((kind, a))
            states.append((frozenset(tiles), r, carrying))
        while len(actions) < self.horizon:
            actions.append((NOP, -1))
            states.append(states[-1])
        return Trajectory(states, actions)

    def cumulative_cost(self, traj: Trajectory,
                        trips_only: bool = False) -> list[int]:
        """``z[t]``: scaled cost of the trajectory's steps before t
        (``trips_only``: without empty moves, i.e. ``zl[t]``)."""
        we, wl, wp, wd = self.weights
        if trips_only:
            we = 0
        z = [0]
        for t, (kind, _a) in enumerate(traj.actions):
            w = {NOP: 0, PK: wp, DP: wd,
                 MV: wl if traj.states[t][2] else we}[kind]
            z.append(z[-1] + w)
        return z

    def flow_of(self, tiles: frozenset[int], root: int
                ) -> tuple[dict[int, int], int]:
        """A BFS-tree flow from ``root`` feeding one unit to every tile:
        ``({arc: amount}, supply)``."""
        parent: dict[int, int] = {root: -1}
        order = [root]
        queue = deque([root])
        while queue:
            i = queue.popleft()
            for a in self.out_arcs[i]:
                j = self.arcs[a][1]
                if j in tiles and j not in parent:
                    parent[j] = a
                    order.append(j)
                    queue.append(j)
        size = dict.fromkeys(order, 1)
        flow: dict[int, int] = {}
        for j in reversed(order):
            a = parent[j]
            if a >= 0:
                flow[a] = size[j]
                size[self.arcs[a][0]] += size[j]
        return flow, len(order)

    def decode(self, actions: list[tuple[str, int]]) -> Schedule:
        """Turn per-step actions into ``Schedule(instance.robot, ops)``."""
        ops = []
        for kind, a in actions:
            if kind == NOP:
                continue
            x, y = self.cells[self.arcs[a][1]]
            name = {MV: MOVE, PK: PICKUP, DP: DROPOFF}[kind]
            ops.append(Op(name, x, y))
        return Schedule(self.instance.robot, tuple(ops))


def _chain_metric_scaled(tm: TimeModel) -> ChainMetric:
    we, wl, wp, wd = tm.weights
    return ChainMetric(CostModel(float(we), float(wl), float(wp),
                                 float(wd)))


def _far_dual(tm: TimeModel, near: list[Cell], far: list[Cell],
              metric: ChainMetric) -> tuple[tuple[int, ...], int] | None:
    """An optimal dual of the c'-matching ``near → far`` with the far
    side's duals ``b ≤ 0`` (rounded to integers), extended to every region
    cell: ``(coef, Σ b)`` with ``coef[v] = min_f c'(v, f) − b_f ≥ 0``.

    Any ``b ≤ 0`` gives a feasible dual for *every* configuration (``coef``
    is computed from ``b`` exactly), so the row is valid whichever
    ``near`` it was optimised for; ``None`` when the LP fails."""
    try:
        import numpy as np
        from scipy.optimize import linprog
    except ImportError:  # pragma: no cover
        return None
    n = len(near)
    if n == 0 or n != len(far):
        return None
    cst = np.array([[metric(manhattan(a, b)) for b in far] for a in near])
    # variables: a (n, free), b (n, <= 0); maximise Σa + Σb.
    A = np.zeros((n * n, 2 * n))
    for i in range(n):
        for j in range(n):
            A[i * n + j, i] = 1
            A[i * n + j, n + j] = 1
    try:
        res = linprog(-np.ones(2 * n), A_ub=A, b_ub=cst.ravel(),
                      bounds=[(None, None)] * n + [(None, 0)] * n,
                      method="highs")
    except Exception:  # pragma: no cover
        return None
    if res.status != 0:
        return None
    bs = [min(0, round(v)) for v in res.x[n:]]
    coef = tuple(max(0, int(min(metric(manhattan(c, f)) - b
                                for f, b in zip(far, bs, strict=True))))
                 for c in tm.cells)
    return coef, int(sum(bs))


def _kr_potentials(tm: TimeModel):
    """Integer optimal duals of the c'-matching S → T with the far side
    ``≤ 0``, extended to every region cell: ``((coef per cell, Σ far
    side) for "rest", the same for "done")``, or ``None`` each when the LP
    fails (the cuts are then skipped; never an invalid row)."""
    metric = _chain_metric_scaled(tm)
    inst = tm.instance
    S, T = sorted(inst.start), sorted(inst.target)
    # "rest": far side = T (b <= 0); "done": far side = S.
    return _far_dual(tm, S, T, metric), _far_dual(tm, T, S, metric)


@dataclass
class Trajectory:
    """States ``(tiles, robot, carrying)`` for t = 0..H, actions t < H."""

    states: list[tuple[frozenset[int], int, bool]]
    actions: list[tuple[str, int]]


# ---------------------------------------------------------------- hints
def simplify(instance: Instance, schedule: Schedule) -> Schedule:
    """Delete immediate undo pairs (a pickup and a dropoff on the same
    cell, a step there and back), cascading, and trailing moves: never
    costlier; the result is verified, else the input is returned. One
    stack pass, O(operations)."""
    out: list[tuple[Op, Cell]] = []  # (operation, robot cell before it)
    robot = instance.robot
    for op in schedule.operations:
        if out:
            prev, before = out[-1]
            if ((prev.kind == PICKUP and op.kind == DROPOFF
                 and prev.cell == op.cell)
                    or (prev.kind == DROPOFF and op.kind == PICKUP
                        and prev.cell == op.cell)
                    or (prev.kind == MOVE and op.kind == MOVE
                        and op.cell == before)):
                out.pop()
                robot = before
                continue
        out.append((op, robot))
        if op.kind == MOVE:
            robot = op.cell
    ops = [op for op, _ in out]
    while ops and ops[-1].kind == MOVE:
        ops.pop()
    simple = Schedule(schedule.robot, tuple(ops))
    if verify(instance, simple).ok:
        return simple
    return schedule


HEURISTICS = ("glc", "mwpm", "rrt", "ch2c")
#: RRT* seeds only small instances: beyond, it is GLC plus sampling time.
RRT_SEED_MAX_N = 50
#: Models with more (cell, step) pairs are not built (n = 69 bundled:
#: ≈ 1.6 M; n = 1000: ≈ 300 M); the run returns the incumbent.
MODEL_MAX_CELL_STEPS = 2_000_000
#: Weighted A* also seeds the exact models up to this many tiles: its
#: incumbent shrinks the proven region and horizon (n = 6: ≈ 5× fewer
#: cells, horizon 59 instead of 81).
ASTAR_SEED_MAX_N = 16


#: Exact A* (weight 1) seeds the exact models up to this many tiles, on
#: at most :data:`EXACT_SEED_SHARE` of the time limit (and
#: :data:`EXACT_SEED_MAX_S`): at n ≤ 6 it finds OPT in < 0.3 s, so the
#: models only have to prove it (the proof never rests on A*'s status).
EXACT_SEED_MAX_N = 12
EXACT_SEED_SHARE = 0.2
EXACT_SEED_MAX_S = 10.0


def exact_seed(instance: Instance, cost: CostModel,
               time_limit: float | None, seed: int
               ) -> tuple[Schedule | None, bool, str]:
    """Exact A*'s schedule within a short budget: ``(schedule, A* called
    it optimal, note)``. Only an incumbent: callers never use the flag as
    a proof, only to skip the other heuristics."""
    if instance.n > EXACT_SEED_MAX_N:
        return None, False, "exact A* seed skipped (n too large)"
    budget = EXACT_SEED_MAX_S if time_limit is None else min(
        EXACT_SEED_MAX_S, max(EXACT_SEED_SHARE * time_limit, 0.0))
    if budget <= 0.05:
        return None, False, "no time for the exact A* seed"
    try:
        from solvers.astar import astar

        res = astar(instance, cost=cost, time_limit=budget, seed=seed)
    except Exception as exc:  # a broken seed is not fatal
        return None, False, f"exact A* seed failed: {type(exc).__name__}"
    sched = res.schedule
    if sched is None or not verify(instance, sched, cost).ok:
        return None, False, "exact A* seed found no valid schedule"
    return sched, res.status == Status.OPTIMAL, f"astar ({res.status.value})"


def heuristic_schedule(instance: Instance, cost: CostModel,
                       time_limit: float | None, seed: int
                       ) -> tuple[Schedule | None, str]:
    """The cheapest verified schedule of exact A* on a short budget
    (:func:`exact_seed`; alone when it finishes), else also of the
    heuristics in :data:`HEURISTICS` that can be imported, and of
    weighted A* (w = 1.5) up to :data:`ASTAR_SEED_MAX_N` tiles (each gets
    at most 5 s and an equal share of ``time_limit``); ``(None, why)`` if
    none works."""
    import importlib

    t0 = time.perf_counter()
    ex, done, note = exact_seed(instance, cost, time_limit, seed)
    if ex is not None and done:
        return ex, "astar-exact"
    best: Schedule | None = ex
    best_cost = math.inf if ex is None else verify(instance, ex, cost).cost
    src = "astar-exact" if ex is not None else "none"
    notes = [note]
    if time_limit is not None:
        time_limit = max(time_limit - (time.perf_counter() - t0), 0.0)
    each = 5.0 if time_limit is None else min(
        5.0, max(time_limit, 0.0) / (2 * len(HEURISTICS)))
    for name in (*HEURISTICS, "astar"):
        extra: dict[str, Any] = {}
        pkg = "heuristics"
        if name == "rrt" and instance.n > RRT_SEED_MAX_N:
            continue
        if name == "astar":  # weighted A*: near-optimal on small inputs
            if instance.n > ASTAR_SEED_MAX_N:
                continue
            pkg, extra = "solvers", {"weight": 1.5}
        try:
            fn = getattr(importlib.import_module(f"{pkg}.{name}"), name)
        except (ImportError, AttributeError):
            notes.append(f"{name} unavailable")
            continue
        try:
            res = fn(instance, cost=cost, time_limit=each, seed=seed,
                     **extra)
        except Exception as exc:
            notes.append(f"{name} failed: {type(exc).__name__}")
            continue
        sched = getattr(res, "schedule", None)
        if sched is None:
            continue
        v = verify(instance, sched, cost)
        if v.ok and v.cost is not None and v.cost < best_cost - EPS:
            best, best_cost, src = sched, v.cost, name
    if best is None:
        return None, "no heuristic schedule (" + "; ".join(notes) + ")"
    return best, src


# ---------------------------------------------------------------- driver
@dataclass
class Outcome:
    """What a backend returns for one model solve.

    ``status``: ``optimal`` (model optimum proven), ``feasible`` (limit hit
    with a solution), ``infeasible`` (model has no solution), ``unknown``
    (limit hit, no solution). Objective and bound are in scaled units.
    """

    status: str
    actions: list[tuple[str, int]] | None = None
    objective: float | None = None
    bound: float | None = None
    info: dict[str, Any] = field(default_factory=dict)


class BuildTimeout(Exception):
    """Raised by a backend's model builder when the deadline passes."""


def check_deadline(deadline: float | None) -> None:
    """Raise :class:`BuildTimeout` once ``perf_counter()`` passes
    ``deadline``."""
    if deadline is not None and time.perf_counter() > deadline:
        raise BuildTimeout


#: ``backend(model, hint, lb_scaled, time_left, cap)``: ``cap`` (scaled
#: integer or ``None``) adds the row ``objective ≤ cap``.
Backend = Callable[[TimeModel, "Trajectory | None", int, "float | None",
                    "int | None"], Outcome]


def _cost(instance: Instance, sched: Schedule, cost: CostModel
          ) -> float | None:
    v = verify(instance, sched, cost)
    return v.cost if v.ok else None


def run_exact(name: str, backend: Backend, instance: Instance, *,
              cost: CostModel, time_limit: float | None, seed: int,
              initial: Schedule | None, horizon: int | None,
              region: str, margin: int, max_rounds: int,
              params: dict[str, Any], meta: dict[str, Any],
              screen_share: float = 0.5, strict: bool = True,
              bounds: str = "best", potential: bool = True) -> Result:
    """The solve loop shared by ``cpsat`` and ``ilp``.

    1. Upper bound: ``initial`` (verified) or GLC; lower bound: max of
       :func:`chain_matching` and ``lower_bounds.best_lower_bound``.
    2. Build the model on the proven region with the proven horizon for
       the incumbent's cost and solve it with the incumbent as hint. With
       no incumbent: bbox + ``margin`` and horizons deepening from the
       unit lower bound until a model has a solution (an infeasible
       restricted model proves nothing; it only grows the next one).
       With ``region = "auto"`` and an incumbent whose proven region
       exceeds bbox + ``margin``, a first *screening* round solves on
       bbox + ``margin`` (``screen_share`` of the remaining time) to get a
       better incumbent, hence a smaller proven region (skipped when exact
       A* finished: its schedule is then already optimal).
    3. A model optimum ``v`` is the true optimum when the model contains
       the proven region and horizon for ``v`` (every plan of cost ≤ v is
       in the model) or when ``v`` meets the lower bound. Otherwise the
       model is rebuilt from ``v`` and solved again (≤ ``max_rounds``).
    4. ``strict`` (default; needs an incumbent of cost ``U``, a proven
       region and horizon, and no ``horizon`` override): the model asks
       for a *strict improvement*. It is built on the proven region and
       horizon of cost ``U − δ`` (``δ = 1/scale``, the objective's unit)
       with the row ``objective ≤ U·scale − 1`` and no hint. It contains
       every plan of cost < U, so (a) INFEASIBLE proves the incumbent
       optimal (proof by exhaustion of the model), (b) a proven model
       optimum ``v < U`` is the optimum, (c) at the time limit the
       solver's bound ``b`` gives ``OPT ≥ min(U, b)``. The proof is the
       backend's alone; where the incumbent came from does not matter.
    ``meta["proof"]`` says which argument proved ``optimal``.
    ``bounds``: ``"best"`` (chain matching and
    ``lower_bounds.best_lower_bound``), ``"chain"`` (the chain matching
    only) or ``"none"`` (no lower bound at all: no ``objective ≥ LB`` row
    and no proof by a bound, so only a model can prove; for tests).
    """
    t0 = time.perf_counter()

    def left() -> float | None:
        if time_limit is None:
            return None
        return time_limit - (time.perf_counter() - t0)

    params = {"region": region, "margin": margin, "horizon": horizon,
              "max_rounds": max_rounds, **params}
    if time_limit is not None:
        params["time_limit"] = time_limit
    params["seed"] = seed

    def result(status: Status, sched: Schedule | None,
               lb: float | None, reason: str | None = None) -> Result:
        if reason:
            meta["reason"] = reason
        meta["wall_s"] = round(time.perf_counter() - t0, 4)
        return Result(name, instance.name, status, sched, lower_bound=lb,
                      params=params, meta=meta)

    if instance.obstacles:
        return result(Status.FAILED, None, None,
                      f"{name} does not support obstacles")
    try:
        weights, scale = integer_weights(cost)
    except ValueError as exc:
        return result(Status.FAILED, None, None, str(exc))
    metric = ChainMetric(cost)
    lb_chain = chain_matching(instance, cost, metric)
    if bounds not in ("best", "chain", "none"):
        raise ValueError("bounds must be 'best', 'chain' or 'none'")
    params["bounds"] = bounds
    pot = None
    held: dict[str, float] = {}
    if bounds == "best" and potential:
        # the root flow LP once: a row per state and the flow_lp bound
        from solvers.astar import root_potential

        pot = root_potential(instance, cost, None if time_limit is None
                             else POTENTIAL_SHARE * time_limit)
        if pot is not None:
            from lower_bounds.flow_lp import lp_value_bound

            held["flow_lp"] = lp_value_bound(pot.root, cost)
    meta["potential"] = pot is not None
    if bounds == "best":
        from solvers.certify import library_bound

        lb_ext, lb_src = library_bound(instance, cost, held=held)
    else:
        lb_ext, lb_src = None, f"bounds={bounds}"
    meta["lb_chain_matching"] = lb_chain
    meta["lb_external"] = lb_ext
    meta["lb_external_source"] = lb_src

    # Upper bound ------------------------------------------------------
    best: Schedule | None = None
    best_cost = math.inf
    source = "none"
    if initial is not None:
        c0 = _cost(instance, initial, cost)
        if c0 is None:
            meta["initial"] = "invalid schedule ignored"
        else:
            best, best_cost, source = initial, c0, "initial"
    if best is None:
        sched, why = heuristic_schedule(instance, cost, left(), seed)
        meta["heuristic"] = why
        if sched is not None:
            best, best_cost, source = sched, _cost(instance, sched, cost), why
    if best is not None:
        best = simplify(instance, best)
        best_cost = _cost(instance, best, cost)  # type: ignore[assignment]
    meta["ub_source"] = source
    meta["ub_initial"] = None if best is None else best_cost
    if lb_ext is not None and lb_ext > best_cost + EPS:
        meta["lb_external_discarded"] = lb_ext
        lb_ext = None
    lb = max(lb_chain, lb_ext if lb_ext is not None else 0.0)
    if bounds == "none":
        lb = 0.0

    def lb_ok(v: float) -> bool:
        """Cost ``v`` meets the proven lower bound."""
        return v <= math.ceil(lb * scale - EPS) / scale + EPS

    if best is not None and lb_ok(best_cost):
        meta["proof"] = "cost meets the lower bound"
        return result(Status.OPTIMAL, best, best_cost)

    def exact_for(v: float, cells: frozenset[Cell], H: int) -> bool:
        """Every plan of cost ≤ v lives in (cells, H)."""
        hv = proven_horizon(cost, v)
        if hv is None or hv > H:
            return False
        reg = proven_region(instance, cost, v, lb_chain, metric)
        return reg is not None and reg <= cells

    rounds: list[dict[str, Any]] = []
    meta["rounds"] = rounds
    guess_h = horizon
    guess_margin = margin
    use_bbox = region == "bbox"
    if region == "auto" and best is not None and source != "astar-exact":
        # Screen on bbox + margin first when the incumbent's proven region
        # is larger: the screening optimum is a much better upper bound,
        # which shrinks the proven region of the next round.
        reg = proven_region(instance, cost, best_cost, lb_chain, metric)
        use_bbox = reg is not None and not reg <= bbox_region(instance,
                                                              margin)
    model_exact = False
    too_large: str | None = None
    last_bound: float | None = None
    status = "unknown"
    proof_rounds = deepening = 0
    while proof_rounds < max_rounds and deepening <= 40:
        rem = left()
        if rem is not None and rem <= 0:
            break
        if best is not None:
            proof_rounds += 1
        else:
            deepening += 1
        # Build the model: proven region/horizon of the incumbent's cost
        # when available, else bbox + margin and a given/guessed horizon.
        cells: frozenset[Cell] | None = None
        cap: int | None = None  # objective <= cap (strict improvement)
        if (strict and best is not None and not use_bbox
                and horizon is None):
            cap = round(best_cost * scale) - 1
            cells = proven_region(instance, cost, cap / scale, lb_chain,
                                  metric)
            ph = proven_horizon(cost, cap / scale)
            if cells is None or ph is None:
                cells, cap = None, None
        if cap is None and best is not None and not use_bbox:
            cells = proven_region(instance, cost, best_cost, lb_chain,
                                  metric)
        if cells is None:
            cells = bbox_region(instance, guess_margin)
        if cap is not None:
            H = max(ph, 1)  # type: ignore[arg-type]
        elif best is not None:
            cells = cells | _cells_of(instance, best)
            ph = proven_horizon(cost, best_cost)
            if horizon is not None:
                H = horizon
            elif ph is not None:
                H = max(ph, len(best))
            else:
                H = len(best) + 2 * instance.n
        else:
            if guess_h is None:
                # deepening from the unit lower bound on #operations
                lb_unit = chain_matching(instance, CostModel.unit())
                guess_h = max(1, math.ceil(lb_unit - EPS))
            H = guess_h
        screening, use_bbox = use_bbox and best is not None, False
        if len(cells) * H > MODEL_MAX_CELL_STEPS:
            # Far beyond what the time-indexed model can solve: building
            # it alone would take longer than the time limit.
            too_large = (f"model too large ({len(cells)} cells × {H} "
                         f"steps > {MODEL_MAX_CELL_STEPS}); incumbent "
                         "returned unproven")
            rounds.append({"cells": len(cells), "horizon": H,
                           "status": "skipped", "skipped": too_large})
            break
        model = TimeModel(instance, tuple(cells), H, weights, scale, pot)
        if cap is not None:
            model_exact = exact_for(cap / scale, cells, H)
            hint = None  # the incumbent costs more than the cap
        else:
            model_exact = best is not None and exact_for(best_cost, cells,
                                                         H)
            hint = model.trajectory(best) if best is not None else None
        lb_scaled = math.ceil(lb * scale - EPS)
        budget = left()
        if screening and budget is not None:
            budget *= screen_share
        out = backend(model, hint, lb_scaled, budget, cap)
        status = out.status
        info = {**model.stats(), "status": out.status,
                "objective": None if out.objective is None
                else out.objective / scale,
                "bound": None if out.bound is None else out.bound / scale,
                "exact_model": model_exact, "hinted": hint is not None,
                "cap": None if cap is None else cap / scale, **out.info}
        rounds.append(info)
        sound = False  # the model's solution is valid and as priced
        if out.actions is not None:
            sched = model.decode(out.actions)
            c = _cost(instance, sched, cost)
            if c is None:
                info["decode"] = "invalid schedule (model bug) ignored"
            else:
                sound = out.objective is not None and abs(
                    c - out.objective / scale) <= 1e-6
                if not sound:
                    info["objective_mismatch"] = c
                if c < best_cost - EPS:
                    best, best_cost, source = sched, c, name
        if (out.bound is not None and math.isfinite(out.bound)
                and model_exact and sound):
            last_bound = out.bound / scale
        meta["ub_source"] = source
        if out.status == "optimal" and not sound:
            return result(Status.FEASIBLE if best is not None
                          else Status.FAILED, best, lb,
                          "internal error: the model optimum does not "
                          "decode to a valid schedule of that cost")
        if cap is not None and model_exact:
            # Strict-improvement round (see 4. above): decide here.
            if out.status == "optimal":
                meta["proof"] = ("model optimum; the model holds every "
                                 "plan cheaper than the incumbent")
                return result(Status.OPTIMAL, best, best_cost)
            if out.status == "infeasible":
                meta["proof"] = (f"no plan of cost <= {cap / scale:g}: "
                                 "the strict-improvement model (proven "
                                 "region and horizon) is infeasible")
                return result(Status.OPTIMAL, best, best_cost)
            bound = lb
            if out.bound is not None and math.isfinite(out.bound):
                # OPT >= min(U, b): plans cheaper than U are in the model
                b = math.ceil(out.bound - 1e-6) / scale
                bound = max(lb, min(best_cost, b))
            if best is not None and bound >= best_cost - EPS:
                meta["proof"] = "solver bound meets the incumbent"
                return result(Status.OPTIMAL, best, best_cost)
            return result(Status.TIMEOUT, best, bound, "time limit reached")
        if out.status == "optimal" and best is not None:
            # The model optimum is best_cost (the hint, if any, is in it).
            if lb_ok(best_cost) or exact_for(best_cost, cells, H):
                meta["proof"] = ("cost meets the lower bound"
                                 if lb_ok(best_cost) else
                                 "model optimum; the model holds every "
                                 "plan of that cost")
                return result(Status.OPTIMAL, best, best_cost)
            if (horizon is not None or proven_horizon(cost, best_cost)
                    is None or proven_region(instance, cost, best_cost,
                                             lb_chain, metric) is None):
                return result(
                    Status.FEASIBLE, best, lb,
                    "optimal for the restricted model only: its region "
                    "or horizon is not proven for this cost")
            continue  # rebuild on the proven region of the new optimum
        if out.status == "infeasible":
            if best is not None:
                why = ("model infeasible although it contains the "
                       "incumbent (internal error)" if hint is not None
                       else "the restricted model has no solution")
                return result(Status.FEASIBLE, best, lb, why)
            if horizon is not None:
                return result(Status.FAILED, None, lb,
                              f"no schedule within horizon {horizon} "
                              f"on bbox+{guess_margin}")
            guess_h = H + max(2, math.ceil(0.15 * H))
            if deepening % 2 == 0:
                guess_margin += 1
            continue
        if screening:
            continue  # screening budget spent: go on to the proven model
        break  # limit reached
    meta["ub_source"] = source
    if best is not None and lb_ok(best_cost):
        meta["proof"] = "cost meets the lower bound"
        return result(Status.OPTIMAL, best, best_cost)
    bound = lb
    if last_bound is not None and model_exact:
        bound = max(lb, math.ceil(last_bound * scale - EPS) / scale)
    if too_large is not None:
        return result(Status.FEASIBLE if best is not None else Status.FAILED,
                      best, bound, too_large)
    if status in ("feasible", "unknown"):
        return result(Status.TIMEOUT, best, bound, "time limit reached")
    rem = left()
    if rem is not None and rem <= 0:
        return result(Status.TIMEOUT, best, bound, "time limit reached")
    return result(Status.FEASIBLE if best is not None else Status.FAILED,
                  best, bound, "no proof within max_rounds")


def _cells_of(instance: Instance, sched: Schedule) -> frozenset[Cell]:
    """Every cell a schedule puts a tile on (for hint containment)."""
    out = set(instance.start)
    for op in sched.operations:
        if op.kind == DROPOFF:
            out.add(op.cell)
    return frozenset(out)
