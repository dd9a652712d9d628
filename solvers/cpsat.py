"""``cpsat``: the time-indexed exact model on OR-Tools CP-SAT.

ALGORITHMS.md §7.2. The model data (region, arcs, horizon, fixings,
dominance rules, weights) comes from :mod:`solvers.timeexp`; this module
only writes it as CP-SAT constraints. Variables, for states t = 0..H and
steps t < H:

- ``x[v,t]`` tile at v, ``r[v,t]`` robot at v, ``c[t]`` carrying;
- one action per step: ``mv[a,t]`` / ``pk[a,t]`` / ``dp[a,t]`` over grid
  arcs ``a = (u, w)`` (robot on u; moves onto / lifts / fills w), or
  ``nop[t]``;
- after a pickup at step t, a single-commodity flow at state t+1 rooted at
  the robot cell proves the remaining tiles connected.

Guarantee: ``optimal`` only when CP-SAT proves the model optimum
(``relative_gap_limit = 0``, absolute gap < 1 in integer units) *and* the
model provably contains every plan of that cost (proven region and
horizon, see :mod:`solvers.timeexp`), or the cost meets the lower bound.
Otherwise ``timeout`` with the best verified incumbent (or none) and
``lower_bound = max(LB, ceil(best_objective_bound))`` when the model is
exact for the incumbent's cost.
"""

from __future__ import annotations

import time
from typing import Any

from instances.cost import CostModel
from instances.instance import Instance
from instances.result import Result
from instances.schedule import Schedule
from solvers.timeexp import (
    DP,
    MV,
    NOP,
    PK,
    BuildTimeout,
    Outcome,
    TimeModel,
    Trajectory,
    check_deadline,
    run_exact,
)


class CpsatModel:
    """The CP-SAT formulation of one :class:`TimeModel` (kept as an
    object so tests can inspect it and ``export_model`` can write it)."""

    def __init__(self, tm: TimeModel, lb_scaled: int,
                 cuts: bool = True, deadline: float | None = None):
        from ortools.sat.python import cp_model

        self.tm = tm
        m = self.model = cp_model.CpModel()
        V, H, n = len(tm.cells), tm.horizon, tm.n
        arcs = tm.arcs
        self.x = {}
        self.r = {}
        self.c = {}
        for t in range(H + 1):
            check_deadline(deadline)
            for i in range(V):
                xv = m.new_bool_var(f"x{i}_{t}")
                fx = tm.x_fixed(i, t)
                if fx is not None:
                    m.add(xv == fx)
                self.x[i, t] = xv
                rv = m.new_bool_var(f"r{i}_{t}")
                if not tm.r_allowed(i, t):
                    m.add(rv == 0)
                self.r[i, t] = rv
            cv = m.new_bool_var(f"c{t}")
            if tm.c_fixed(t) is not None:
                m.add(cv == tm.c_fixed(t))
            self.c[t] = cv
        x, r, c = self.x, self.r, self.c
        m.add(r[tm.r0, 0] == 1)
        # Actions --------------------------------------------------------
        self.act: dict[tuple[str, int, int], Any] = {}
        self.nop = {}
        for t in range(H):
            check_deadline(deadline)
            for kind in (MV, PK, DP):
                for a in range(len(arcs)):
                    if tm.action_allowed(kind, a, t):
                        self.act[kind, a, t] = m.new_bool_var(
                            f"{kind}{a}_{t}")
            self.nop[t] = m.new_bool_var(f"nop{t}")
        act, nop = self.act, self.nop

        def acts(kind: str, t: int, arc_ids) -> list:
            return [act[kind, a, t] for a in arc_ids if (kind, a, t) in act]

        all_arcs = range(len(arcs))
        self.pkany = {}
        for t in range(H + 1):
            check_deadline(deadline)
            # invariants
            m.add_exactly_one(r[i, t] for i in range(V))
            for i in range(V):
                m.add_implication(r[i, t], x[i, t])
            m.add(sum(x[i, t] for i in range(V)) + c[t] == n)
        for t in range(H):
            check_deadline(deadline)
            mvs, pks, dps = (acts(k, t, all_arcs) for k in (MV, PK, DP))
            m.add_exactly_one([*mvs, *pks, *dps, nop[t]])
            # an action at u needs the robot on u
            for i in range(V):
                here = [*acts(MV, t, tm.out_arcs[i]),
                        *acts(PK, t, tm.out_arcs[i]),
                        *acts(DP, t, tm.out_arcs[i])]
                if here:
                    m.add(sum(here) <= r[i, t])
            # effects (redundant with the frames, for propagation)
            for (kind, a, tt), lit in act.items():
                if tt != t:
                    continue
                u, w = arcs[a]
                if kind == MV:
                    m.add_bool_and([r[u, t], r[w, t + 1], x[w, t]]
                                   ).only_enforce_if(lit)
                elif kind == PK:
                    m.add_bool_and([r[u, t], r[u, t + 1], x[w, t],
                                    ~x[w, t + 1], ~c[t], c[t + 1]]
                                   ).only_enforce_if(lit)
                else:
                    m.add_bool_and([r[u, t], r[u, t + 1], ~x[w, t],
                                    x[w, t + 1], c[t], ~c[t + 1]]
                                   ).only_enforce_if(lit)
            # frames: x changes only by pk/dp at v, r only by mv, c by pk/dp
            for i in range(V):
                m.add(x[i, t + 1] - x[i, t]
                      == sum(acts(DP, t, tm.in_arcs[i]))
                      - sum(acts(PK, t, tm.in_arcs[i])))
                m.add(r[i, t + 1] - r[i, t]
                      == sum(acts(MV, t, tm.in_arcs[i]))
                      - sum(acts(MV, t, tm.out_arcs[i])))
            m.add(c[t + 1] - c[t] == sum(pks) - sum(dps))
            # dominance: nop suffix, no move right before a nop
            if t + 1 < H:
                m.add_implication(nop[t], nop[t + 1])
                for lit in mvs:
                    m.add_implication(lit, ~nop[t + 1])
            if pks:
                pa = m.new_bool_var(f"pkany{t}")
                m.add(pa == sum(pks))
                self.pkany[t] = pa
        # no immediate undo pairs
        for k1, a1, k2, a2 in tm.undo_pairs():
            for t in range(H - 1):
                l1 = act.get((k1, a1, t))
                l2 = act.get((k2, a2, t + 1))
                if l1 is not None and l2 is not None:
                    m.add_bool_or([~l1, ~l2])
        # Connectivity after pickups: flow at state t+1 ------------------
        self.f: dict[tuple[int, int], Any] = {}
        self.s: dict[tuple[int, int], Any] = {}
        cap = n - 1
        for t, pa in self.pkany.items():
            check_deadline(deadline)
            tau = t + 1
            for a, (u, w) in enumerate(arcs):
                fv = m.new_int_var(0, cap, f"f{a}_{tau}")
                m.add(fv <= cap * x[u, tau])
                m.add(fv <= cap * x[w, tau])
                self.f[a, tau] = fv
            for i in range(V):
                sv = m.new_int_var(0, cap, f"s{i}_{tau}")
                m.add(sv <= cap * r[i, tau])
                self.s[i, tau] = sv
            m.add(sum(self.s[i, tau] for i in range(V)) == cap * pa)
            for i in range(V):
                m.add(sum(self.f[a, tau] for a in tm.out_arcs[i])
                      - sum(self.f[a, tau] for a in tm.in_arcs[i])
                      == self.s[i, tau] - x[i, tau]).only_enforce_if(pa)
        # Objective -------------------------------------------------------
        we, wl, wp, wd = tm.weights
        terms: list = []
        step_terms: list[list] = []
        self.lm = {}
        for t in range(H):
            check_deadline(deadline)
            mvs, pks, dps = (acts(k, t, all_arcs) for k in (MV, PK, DP))
            if tm.unit_objective:  # w * (1 - nop[t]), without constants
                terms.append(we * sum([*mvs, *pks, *dps]))
                step_terms.append(terms)
                terms = []
                continue
            if mvs and we != wl:
                lm = m.new_bool_var(f"lm{t}")
                mv_t = sum(mvs)
                m.add(lm <= c[t])
                m.add(lm <= mv_t)
                m.add(lm >= mv_t + c[t] - 1)
                self.lm[t] = lm
                terms.append(we * (mv_t - lm) + wl * lm)
            elif mvs:
                terms.append(we * sum(mvs))
            if pks:
                terms.append(wp * sum(pks))
            if dps:
                terms.append(wd * sum(dps))
            step_terms.append(terms)
            terms = []
        # Cumulative cost z[t] (cost of steps < t) and potential cuts.
        ub = sum(max(tm.weights) for _ in range(H))
        z = self.z = [m.new_constant(0)] + [
            m.new_int_var(0, ub, f"z{t}") for t in range(1, H + 1)]
        for t in range(H):
            check_deadline(deadline)
            m.add(z[t + 1] == z[t] + sum(step_terms[t]))
        if cuts:
            for side, coef, const, carry in tm.potential_cuts():
                for t in range(1, H):
                    lhs = (sum(coef[i] * x[i, t] for i in range(V) if coef[i])
                           + const + carry * c[t])
                    m.add(lhs <= (z[H] - z[t] if side == "rest" else z[t]))
        self.objective = z[H]
        m.add(self.objective >= lb_scaled)
        m.minimize(self.objective)

    # ------------------------------------------------------------ hints
    def add_hint(self, traj: Trajectory) -> None:
        """Hint every variable from a trajectory (CP-SAT prefers full
        hints)."""
        tm, m = self.tm, self.model
        V = len(tm.cells)
        for t, (tiles, rob, car) in enumerate(traj.states):
            for i in range(V):
                m.add_hint(self.x[i, t], i in tiles)
                m.add_hint(self.r[i, t], i == rob)
            m.add_hint(self.c[t], car)
        chosen = set()
        for t, (kind, a) in enumerate(traj.actions):
            m.add_hint(self.nop[t], kind == NOP)
            if kind != NOP:
                chosen.add((kind, a, t))
        for key, lit in self.act.items():
            m.add_hint(lit, key in chosen)
        for t, pa in self.pkany.items():
            kind, _ = traj.actions[t]
            m.add_hint(pa, kind == PK)
            tau = t + 1
            flow: dict[int, int] = {}
            supply = 0
            if kind == PK:
                tiles, rob, _car = traj.states[tau]
                flow, supply = tm.flow_of(tiles, rob)
            for a in range(len(tm.arcs)):
                m.add_hint(self.f[a, tau], flow.get(a, 0))
            rob = traj.states[tau][1]
            for i in range(V):
                m.add_hint(self.s[i, tau], supply if i == rob else 0)
        for t, lm in self.lm.items():
            kind, _ = traj.actions[t]
            m.add_hint(lm, kind == MV and traj.states[t][2])
        for t, zt in enumerate(tm.cumulative_cost(traj)):
            if t > 0:
                m.add_hint(self.z[t], zt)

    def actions_from(self, solver) -> list[tuple[str, int]]:
        out: list[tuple[str, int]] = [(NOP, -1)] * self.tm.horizon
        for (kind, a, t), lit in self.act.items():
            if solver.boolean_value(lit):
                out[t] = (kind, a)
        return out


def _backend(num_workers: int, seed: int, sat_params: dict[str, Any],
             log: bool, cuts: bool):
    def solve(tm: TimeModel, hint: Trajectory | None, lb_scaled: int,
              time_left: float | None) -> Outcome:
        from ortools.sat.python import cp_model

        t0 = time.perf_counter()
        deadline = None if time_left is None else t0 + time_left
        try:
            cm = CpsatModel(tm, lb_scaled, cuts, deadline)
        except BuildTimeout:
            return Outcome("unknown", info={
                "build_s": round(time.perf_counter() - t0, 3),
                "skipped": "time limit hit while building the model"})
        if hint is not None:
            cm.add_hint(hint)
        build = time.perf_counter() - t0
        solver = cp_model.CpSolver()
        p = solver.parameters
        p.num_workers = num_workers
        p.random_seed = seed
        p.relative_gap_limit = 0.0
        p.absolute_gap_limit = 0.99  # integer objective: gap < 1 proves
        p.log_search_progress = log
        if time_left is not None:
            if time_left - build <= 0:
                return Outcome("unknown", info={"build_s": round(build, 3),
                                                "skipped": "no time left"})
            p.max_time_in_seconds = time_left - build
        for k, v in sat_params.items():
            setattr(p, k, v)
        st = solver.solve(cm.model)
        info = {"build_s": round(build, 3),
                "solve_s": round(solver.wall_time, 3),
                "cpsat_status": solver.status_name(st),
                "variables": len(cm.model.proto.variables),
                "constraints": len(cm.model.proto.constraints)}
        if st in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            obj = solver.objective_value
            bound = solver.best_objective_bound
            proven = st == cp_model.OPTIMAL and obj - bound < 1 - 1e-9
            return Outcome("optimal" if proven else "feasible",
                           cm.actions_from(solver), obj, bound, info)
        if st == cp_model.INFEASIBLE:
            return Outcome("infeasible", info=info)
        return Outcome("unknown", bound=solver.best_objective_bound,
                       info=info)

    return solve


def cpsat(instance: Instance, *, cost: CostModel,
          time_limit: float | None = None, seed: int = 0,
          initial: Schedule | None = None, horizon: int | None = None,
          num_workers: int = 1, region: str = "auto", margin: int = 1,
          max_rounds: int = 4, log: bool = False, cuts: bool = True,
          sat_params: dict[str, Any] | None = None,
          **params: Any) -> Result:
    """Solve ``instance`` exactly with the CP-SAT time-indexed model.

    Parameters
    ----------
    instance : Instance
        No obstacles.
    cost : CostModel
        Weights must be simple fractions (scaled to integers).
    time_limit : float, optional
        Wall-clock seconds for the whole run (heuristic, all rounds).
    seed : int
        CP-SAT ``random_seed``.
    initial : Schedule, optional
        Upper-bound schedule and hint; default: GLC if importable.
    horizon : int, optional
        Override the horizon (optimality then needs it to be at least the
        proven horizon).
    num_workers : int
        CP-SAT workers (1 for reproducible runs).
    region : {"auto", "proven", "bbox"}
        First-round region: ``proven`` (the incumbent's proven region),
        ``bbox`` (bbox(S ∪ T) + ``margin``), or ``auto`` (bbox screening
        first when the proven region is larger, on half the remaining
        time). Later rounds use the proven region of the best cost;
        ``optimal`` is claimed only with the containment proof.
    max_rounds : int
        Model rebuilds allowed (a new optimum may need a larger region).
    cuts : bool
        Add the potential cuts of ALGORITHMS.md §6 on the cumulative cost
        (remaining cost ≥ Σ φ_T over the tiles, cost so far ≥ Σ φ_S).
    sat_params : dict, optional
        Extra ``SatParameters`` fields; unknown ``**params`` that name a
        ``SatParameters`` field are passed on too.

    Returns
    -------
    Result
        ``optimal`` / ``timeout`` / ``feasible`` / ``failed`` as described
        in the module docstring; ``meta["rounds"]`` has per-model stats.
    """
    import ortools
    from ortools.sat.python import cp_model

    extra = dict(sat_params or {})
    probe = cp_model.CpSolver().parameters
    for k, v in params.items():
        if not hasattr(probe, k):
            raise ValueError(f"cpsat: unknown parameter {k!r}")
        extra[k] = v
    if region not in ("auto", "proven", "bbox"):
        raise ValueError("region must be 'auto', 'proven' or 'bbox'")
    meta = {"ortools": ortools.__version__, "num_workers": num_workers}
    return run_exact(
        "cpsat", _backend(num_workers, seed, extra, log, cuts), instance,
        cost=cost, time_limit=time_limit, seed=seed, initial=initial,
        horizon=horizon, region=region, margin=margin,
        max_rounds=max_rounds,
        params={"num_workers": num_workers, "cuts": cuts, **extra}, meta=meta)
