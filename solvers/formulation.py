"""The time-indexed formulation, written once for both exact models.

:func:`build` writes every constraint block of ALGORITHMS.md §7.2 for one
:class:`~solvers.timeexp.TimeModel` against a small :class:`Emitter`
interface; :mod:`solvers.cpsat` (CP-SAT) and :mod:`solvers.ilp` (PuLP +
HiGHS) only say how a variable, a sum, a linear row, a conditional row and
an implication are written in their modelling language. So the two models
are the same model by construction; they differ only where a language
needs it (CP-SAT enforces conditional rows and implications natively, the
MILP relaxes conditional flow conservation by big-M = n and keeps only the
implications its linear frames do not already imply).

Variables, for states t = 0..H and steps t < H: ``x[v,t]`` tile at v,
``r[v,t]`` robot at v, ``c[t]`` carrying; one action per step
(``mv``/``pk``/``dp`` over grid arcs, or ``nop[t]``); after a pickup, a
single-commodity flow ``f``/``s`` at the next state rooted at the robot
proves the remaining tiles connected; ``lm[t]`` loaded move (weighted
objectives); ``z[t]`` the cost of the steps before t.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from solvers.timeexp import (
    DP,
    MV,
    NOP,
    PK,
    PotentialRow,
    TimeModel,
    Trajectory,
    check_deadline,
)


class Emitter(Protocol):
    """How one modelling language writes the formulation's pieces."""

    def bool(self, name: str, fixed: int | None = None) -> Any: ...

    def num(self, name: str, lo: int, hi: int) -> Any:
        """A numeric variable in ``[lo, hi]`` (integral where the language
        needs it; the model's integrality never depends on it)."""

    def lsum(self, terms) -> Any: ...

    def add(self, row) -> None:
        """A linear row built with ``<=``/``==``/``>=``."""

    def add_if(self, expr, lit, big: int) -> None:
        """``expr == 0`` when ``lit`` is true (``|expr| ≤ big`` always)."""

    def exactly_one(self, lits: list) -> None: ...

    def at_most_one(self, lits: list) -> None: ...

    def imply(self, lit, conds: list[tuple[Any, bool, bool]]) -> None:
        """``lit`` ⇒ every ``var == value`` of ``(var, value, needed)``;
        ``needed`` false: the linear frames imply it anyway (for
        propagation only)."""


@dataclass
class Formulation:
    """The variables of one built model, by role."""

    tm: TimeModel
    x: dict = field(default_factory=dict)
    r: dict = field(default_factory=dict)
    c: dict = field(default_factory=dict)
    act: dict = field(default_factory=dict)
    nop: dict = field(default_factory=dict)
    pkany: dict = field(default_factory=dict)
    f: dict = field(default_factory=dict)
    s: dict = field(default_factory=dict)
    lm: dict = field(default_factory=dict)
    em: dict = field(default_factory=dict)
    z: list = field(default_factory=list)
    zl: list = field(default_factory=list)
    pq: dict = field(default_factory=dict)
    py: dict = field(default_factory=dict)
    prow: PotentialRow | None = None  # the potential rows' coefficients
    objective: Any = None

    def hint(self, traj: Trajectory):
        """``(variable, value)`` for every variable, from a trajectory."""
        tm = self.tm
        V = len(tm.cells)
        for t, (tiles, rob, car) in enumerate(traj.states):
            for i in range(V):
                yield self.x[i, t], int(i in tiles)
                yield self.r[i, t], int(i == rob)
            yield self.c[t], int(car)
        chosen = set()
        for t, (kind, a) in enumerate(traj.actions):
            yield self.nop[t], int(kind == NOP)
            if kind != NOP:
                chosen.add((kind, a, t))
        for key, lit in self.act.items():
            yield lit, int(key in chosen)
        for t, pa in self.pkany.items():
            kind, _ = traj.actions[t]
            yield pa, int(kind == PK)
            tau = t + 1
            flow: dict[int, int] = {}
            supply = 0
            tiles, rob, _car = traj.states[tau]
            if kind == PK:
                flow, supply = tm.flow_of(tiles, rob)
            for a in range(len(tm.arcs)):
                yield self.f[a, tau], flow.get(a, 0)
            for i in range(V):
                yield self.s[i, tau], supply if i == rob else 0
        for t, lm in self.lm.items():
            kind, _ = traj.actions[t]
            yield lm, int(kind == MV and traj.states[t][2])
        for t, zt in enumerate(tm.cumulative_cost(traj)):
            if t > 0:
                yield self.z[t], zt
        for t, e in self.em.items():
            kind, _ = traj.actions[t]
            yield e, int(kind == MV and not traj.states[t][2])
        for t, zt in enumerate(tm.cumulative_cost(traj, trips_only=True)):
            if t > 0 and self.zl:
                yield self.zl[t], zt
        prow = self.prow
        if prow is not None:
            for t, q in self.pq.items():
                _tiles, rob, car = traj.states[t]
                yield q, prow.carry[rob] if car else 0
            for (k, t), y in self.py.items():
                tiles, rob, _car = traj.states[t]
                _w, side, m, m_target, blocked = prow.cuts[k]
                yield y, int(rob in side and (m in tiles) != m_target
                             and not any(i in tiles for i in blocked))

    def actions(self, is_true) -> list[tuple[str, int]]:
        """Per-step actions of a solution (``is_true(var)`` reads it)."""
        out: list[tuple[str, int]] = [(NOP, -1)] * self.tm.horizon
        for (kind, a, t), lit in self.act.items():
            if is_true(lit):
                out[t] = (kind, a)
        return out


def build(tm: TimeModel, em: Emitter, lb_scaled: int, cuts: bool = True,
          deadline: float | None = None,
          obj_cap: int | None = None) -> Formulation:
    """Write the whole model; the caller minimises ``objective``.

    ``lb_scaled ≤ objective`` always; ``objective ≤ obj_cap`` when it is
    given (the strict-improvement model of
    :func:`solvers.timeexp.run_exact`)."""
    F = Formulation(tm)
    V, H, n = len(tm.cells), tm.horizon, tm.n
    arcs = tm.arcs
    lsum = em.lsum
    x, r, c, act, nop = F.x, F.r, F.c, F.act, F.nop
    for t in range(H + 1):
        check_deadline(deadline)
        for i in range(V):
            x[i, t] = em.bool(f"x{i}_{t}", tm.x_fixed(i, t))
            fr = None if tm.r_allowed(i, t) else 0
            if t == 0:
                fr = 1 if i == tm.r0 else 0
            r[i, t] = em.bool(f"r{i}_{t}", fr)
        c[t] = em.bool(f"c{t}", tm.c_fixed(t))
    # The row objective >= lb_scaled leaves only plans with at least
    # ceil(lb_scaled / max weight) operations, and nops form a suffix, so
    # no step before that is a nop (implied by the model's own rows;
    # written out because CP-SAT does not find it by propagation).
    busy = -(-max(lb_scaled, 0) // max(max(tm.weights), 1))
    for t in range(H):
        check_deadline(deadline)
        for kind in (MV, PK, DP):
            for a in range(len(arcs)):
                if tm.action_allowed(kind, a, t):
                    act[kind, a, t] = em.bool(f"{kind}{a}_{t}")
        nop[t] = em.bool(f"nop{t}", 0 if t < busy else None)

    def acts(kind: str, t: int, arc_ids) -> list:
        return [act[kind, a, t] for a in arc_ids if (kind, a, t) in act]

    all_arcs = range(len(arcs))
    # Invariants: one robot cell, on a tile; n tiles with the carried one.
    for t in range(H + 1):
        check_deadline(deadline)
        em.exactly_one([r[i, t] for i in range(V)])
        for i in range(V):
            em.imply(r[i, t], [(x[i, t], True, True)])
        em.add(lsum(x[i, t] for i in range(V)) + c[t] == n)
    for t in range(H):
        check_deadline(deadline)
        mvs, pks, dps = (acts(k, t, all_arcs) for k in (MV, PK, DP))
        em.exactly_one([*mvs, *pks, *dps, nop[t]])
        # an action at u needs the robot on u
        for i in range(V):
            here = [*acts(MV, t, tm.out_arcs[i]),
                    *acts(PK, t, tm.out_arcs[i]),
                    *acts(DP, t, tm.out_arcs[i])]
            if here:
                em.add(lsum(here) <= r[i, t])
        # effects (mostly implied by the frames below; for propagation)
        for (kind, a, tt), lit in act.items():
            if tt != t:
                continue
            u, w = arcs[a]
            if kind == MV:
                em.imply(lit, [(r[u, t], True, False),
                               (r[w, t + 1], True, False),
                               (x[w, t], True, True)])
            elif kind == PK:
                em.imply(lit, [(r[u, t], True, False),
                               (r[u, t + 1], True, False),
                               (x[w, t], True, False),
                               (x[w, t + 1], False, False),
                               (c[t], False, False), (c[t + 1], True, False)])
            else:
                em.imply(lit, [(r[u, t], True, False),
                               (r[u, t + 1], True, False),
                               (x[w, t], False, False),
                               (x[w, t + 1], True, False),
                               (c[t], True, False), (c[t + 1], False, False)])
        # frames: x changes only by pk/dp at v, r only by mv, c by pk/dp
        for i in range(V):
            em.add(x[i, t + 1] - x[i, t]
                   == lsum(acts(DP, t, tm.in_arcs[i]))
                   - lsum(acts(PK, t, tm.in_arcs[i])))
            em.add(r[i, t + 1] - r[i, t]
                   == lsum(acts(MV, t, tm.in_arcs[i]))
                   - lsum(acts(MV, t, tm.out_arcs[i])))
        em.add(c[t + 1] - c[t] == lsum(pks) - lsum(dps))
        # dominance: nop suffix, no move right before a nop
        if t + 1 < H:
            em.imply(nop[t], [(nop[t + 1], True, True)])
            if mvs:
                em.at_most_one([*mvs, nop[t + 1]])
        if pks:
            pa = em.bool(f"pkany{t}")
            em.add(pa == lsum(pks))
            F.pkany[t] = pa
    # no immediate undo pairs
    for k1, a1, k2, a2 in tm.undo_pairs():
        for t in range(H - 1):
            l1 = act.get((k1, a1, t))
            l2 = act.get((k2, a2, t + 1))
            if l1 is not None and l2 is not None:
                em.at_most_one([l1, l2])
    # Connectivity after pickups: flow at state t+1 rooted at the robot.
    cap = n - 1
    for t, pa in F.pkany.items():
        check_deadline(deadline)
        tau = t + 1
        for a, (u, w) in enumerate(arcs):
            fv = em.num(f"f{a}_{tau}", 0, cap)
            em.add(fv <= cap * x[u, tau])
            em.add(fv <= cap * x[w, tau])
            F.f[a, tau] = fv
        for i in range(V):
            sv = em.num(f"s{i}_{tau}", 0, cap)
            em.add(sv <= cap * r[i, tau])
            F.s[i, tau] = sv
        em.add(lsum(F.s[i, tau] for i in range(V)) == cap * pa)
        for i in range(V):
            em.add_if(lsum(F.f[a, tau] for a in tm.out_arcs[i])
                      - lsum(F.f[a, tau] for a in tm.in_arcs[i])
                      - F.s[i, tau] + x[i, tau], pa, n)
    # Objective: cost per step, cumulative cost z[t], potential cuts.
    # With cuts, also the cumulative *trip* cost zl[t] (pickups, drops and
    # loaded moves: z minus the empty moves), which the cuts bound.
    we, wl, wp, wd = tm.weights
    step_terms: list[list] = []
    empty_terms: list = []  # per step: cost of its empty move (or 0)
    for t in range(H):
        check_deadline(deadline)
        mvs, pks, dps = (acts(k, t, all_arcs) for k in (MV, PK, DP))
        terms: list = []
        empty: Any = 0
        if mvs and cuts and we and (tm.unit_objective or we == wl):
            # em[t] = mv[t] ∧ ¬c[t] (an empty move)
            e = em.bool(f"em{t}")
            mv_t = lsum(mvs)
            em.add(e <= mv_t)
            em.add(e <= 1 - c[t])
            em.add(e >= mv_t - c[t])
            F.em[t] = e
            empty = we * e
        if tm.unit_objective:  # w * (1 - nop[t]), without constants
            terms.append(we * lsum([*mvs, *pks, *dps]))
            step_terms.append(terms)
            empty_terms.append(empty)
            continue
        if mvs and we != wl:
            lm = em.bool(f"lm{t}")
            mv_t = lsum(mvs)
            em.add(lm <= c[t])
            em.add(lm <= mv_t)
            em.add(lm >= mv_t + c[t] - 1)
            F.lm[t] = lm
            terms.append(we * (mv_t - lm) + wl * lm)
            empty = we * (mv_t - lm)
        elif mvs:
            terms.append(we * lsum(mvs))
        if pks:
            terms.append(wp * lsum(pks))
        if dps:
            terms.append(wd * lsum(dps))
        step_terms.append(terms)
        empty_terms.append(empty)
    ub = max(tm.weights) * H if obj_cap is None else max(obj_cap, 0)
    z = F.z
    z.append(0)
    # Bounds on the cost of the first t steps: each costs <= wmax, the
    # first `busy` are operations (>= wmin each), and the rest of a plan
    # still has >= busy - t operations, all within ub.
    wmin, wmax = min(tm.weights), max(tm.weights)
    for t in range(1, H + 1):
        lo_t = wmin * min(t, busy)
        hi_t = min(wmax * t, ub - wmin * max(busy - t, 0))
        z.append(em.num(f"z{t}", lo_t, max(lo_t, hi_t)))
    for t in range(H):
        check_deadline(deadline)
        em.add(z[t + 1] == z[t] + lsum(step_terms[t]))
    if cuts:
        # zl[t]: trip cost of the steps before t. The potential cuts bound
        # trip costs only (their chains of trips, tm.potential_cuts, never
        # count an empty move), so they hold on zl, and every empty move
        # then uses up slack: Σ empty ≤ cap − matching (t = 0 row).
        zl = F.zl
        zl.append(0)
        for t in range(1, H + 1):
            zl.append(em.num(f"zl{t}", 0, ub))
        for t in range(H):
            check_deadline(deadline)
            em.add(zl[t + 1] == zl[t] + lsum(step_terms[t])
                   - empty_terms[t])
        em.add(zl[H] <= z[H])
        for side, coef, const, carry in tm.potential_cuts():
            for t in range(0, H) if side == "rest" else range(1, H + 1):
                lhs = (lsum(coef[i] * x[i, t] for i in range(V) if coef[i])
                       + const + carry * c[t])
                em.add(lhs <= (zl[H] - zl[t] if side == "rest" else zl[t]))
    F.prow = tm.potential_row(POTENTIAL_UNIT) if cuts else None
    if F.prow is not None:
        _potential_rows(tm, em, F, deadline)
    F.objective = z[H]
    em.add(F.objective >= lb_scaled)
    if obj_cap is not None:
        em.add(F.objective <= obj_cap)
    return F


#: Integer units per objective unit of the flow-potential rows (their
#: rounding loses < (n + 2 + cuts) / POTENTIAL_UNIT of the bound).
POTENTIAL_UNIT = 1000


def _potential_rows(tm: TimeModel, em: Emitter, F: Formulation,
                    deadline: float | None) -> None:
    """The flow potential as a cost-to-go row at every state t < H
    (proof: :meth:`solvers.timeexp.TimeModel.potential_row`).

    Products become variables bounded below by their linearisation:
    ``q[t] ≥ Σ carry[i]·r[i,t] − M·(1 − c[t])``, ``q[t] ≥ lo·c[t]``
    (``lo = min(0, min carry)``, ``M = max(0, max carry)``: on 0/1 points
    the least such ``q`` is ``c[t]·carry[robot]``), and ``y[k,t] ≥ [robot
    on side] + [m misplaced] − 1 − Σ_blocked x``, ``y ≥ 0`` (the least
    such ``y`` is cut k's premise)."""
    V, H = len(tm.cells), tm.horizon
    x, r, c, z, prow = F.x, F.r, F.c, F.z, F.prow
    lsum = em.lsum
    K = prow.unit
    lo = min(0, min(prow.carry))
    M = max(0, max(prow.carry))
    for t in range(H):
        check_deadline(deadline)
        terms = [prow.tile[i] * x[i, t] for i in range(V) if prow.tile[i]]
        terms += [prow.robot[i] * r[i, t] for i in range(V)
                  if prow.robot[i]]
        if (lo or M) and tm.c_fixed(t) != 0:
            q = F.pq[t] = em.num(f"pq{t}", lo, M)
            em.add(q >= lsum(prow.carry[i] * r[i, t] for i in range(V)
                             if prow.carry[i]) - M * (1 - c[t]))
            em.add(q >= lo * c[t])
            terms.append(q)
        for k, (w, side, m, m_target, blocked) in enumerate(prow.cuts):
            y = F.py[k, t] = em.bool(f"py{k}_{t}")
            mis = (1 - x[m, t]) if m_target else x[m, t]
            em.add(y >= lsum(r[i, t] for i in side) + mis - 1
                   - lsum(x[i, t] for i in blocked))
            terms.append(w * y)
        em.add(lsum(terms) + prow.const <= K * (z[H] - z[t]))
