"""``ilp``: the time-indexed exact model as a MILP (PuLP + HiGHS).

ALGORITHMS.md §7.3: the same :class:`~solvers.timeexp.TimeModel` as
``cpsat``, with every implication written as a linear inequality and the
conditional flow conservation relaxed by big-M = n when no pickup happens.
Solved by ``pulp.HiGHS`` (highspy) with ``gapRel = 0``; the incumbent is
passed to HiGHS as a start solution.

Guarantee: ``optimal`` only when HiGHS' own model status is
``kOptimal`` (not PuLP's status, which maps time limits to "Optimal"),
the MIP dual bound read from highspy exceeds objective − 1, and the model
provably contains every plan of that cost (see :mod:`solvers.timeexp`) —
or the cost meets the lower bound. Meant for cross-checks up to n ≈ 5.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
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


class IlpModel:
    """The PuLP formulation of one :class:`TimeModel`; constraint blocks
    mirror :class:`solvers.cpsat.CpsatModel` one for one."""

    def __init__(self, tm: TimeModel, lb_scaled: int,
                 cuts: bool = True, deadline: float | None = None):
        import pulp

        self.tm = tm
        P = self.prob = pulp.LpProblem("tilemover", pulp.LpMinimize)
        V, H, n = len(tm.cells), tm.horizon, tm.n
        arcs = tm.arcs
        lsum = pulp.lpSum
        add_var = getattr(P, "add_variable", None)

        def newvar(name: str, lo: float, hi: float | None,
                   cat: str = pulp.LpContinuous):
            if add_var is not None:  # PuLP >= 3.3 (LpVariable deprecated)
                return add_var(name, lo, hi, cat=cat)
            return pulp.LpVariable(name, lo, hi, cat=cat)

        def binvar(name: str, fixed: int | None = None):
            # (LpBinary would reset the bounds to [0, 1]: use LpInteger)
            lo, hi = (0, 1) if fixed is None else (fixed, fixed)
            return newvar(name, lo, hi, pulp.LpInteger)

        self.x, self.r, self.c = {}, {}, {}
        for t in range(H + 1):
            check_deadline(deadline)
            for i in range(V):
                self.x[i, t] = binvar(f"x{i}_{t}", tm.x_fixed(i, t))
                fr = None if tm.r_allowed(i, t) else 0
                if t == 0:
                    fr = 1 if i == tm.r0 else 0
                self.r[i, t] = binvar(f"r{i}_{t}", fr)
            self.c[t] = binvar(f"c{t}", tm.c_fixed(t))
        x, r, c = self.x, self.r, self.c
        self.act: dict[tuple[str, int, int], Any] = {}
        self.nop = {}
        for t in range(H):
            check_deadline(deadline)
            for kind in (MV, PK, DP):
                for a in range(len(arcs)):
                    if tm.action_allowed(kind, a, t):
                        self.act[kind, a, t] = binvar(f"{kind}{a}_{t}")
            self.nop[t] = binvar(f"nop{t}")
        act, nop = self.act, self.nop

        def acts(kind: str, t: int, arc_ids) -> list:
            return [act[kind, a, t] for a in arc_ids if (kind, a, t) in act]

        all_arcs = range(len(arcs))
        for t in range(H + 1):
            check_deadline(deadline)
            P += lsum(r[i, t] for i in range(V)) == 1
            for i in range(V):
                P += r[i, t] <= x[i, t]
            P += lsum(x[i, t] for i in range(V)) + c[t] == n
        self.pkany: dict[int, Any] = {}
        for t in range(H):
            check_deadline(deadline)
            mvs, pks, dps = (acts(k, t, all_arcs) for k in (MV, PK, DP))
            P += lsum([*mvs, *pks, *dps, nop[t]]) == 1
            for i in range(V):
                here = [*acts(MV, t, tm.out_arcs[i]),
                        *acts(PK, t, tm.out_arcs[i]),
                        *acts(DP, t, tm.out_arcs[i])]
                if here:
                    P += lsum(here) <= r[i, t]
            # effects not implied by the frames below
            for a in all_arcs:
                w = arcs[a][1]
                if (MV, a, t) in act:
                    P += act[MV, a, t] <= x[w, t]
            for i in range(V):
                P += (x[i, t + 1] - x[i, t]
                      == lsum(acts(DP, t, tm.in_arcs[i]))
                      - lsum(acts(PK, t, tm.in_arcs[i])))
                P += (r[i, t + 1] - r[i, t]
                      == lsum(acts(MV, t, tm.in_arcs[i]))
                      - lsum(acts(MV, t, tm.out_arcs[i])))
            P += c[t + 1] - c[t] == lsum(pks) - lsum(dps)
            if t + 1 < H:
                P += nop[t] <= nop[t + 1]
                if mvs:
                    P += lsum(mvs) + nop[t + 1] <= 1
            if pks:
                self.pkany[t] = lsum(pks)
        for k1, a1, k2, a2 in tm.undo_pairs():
            for t in range(H - 1):
                l1 = act.get((k1, a1, t))
                l2 = act.get((k2, a2, t + 1))
                if l1 is not None and l2 is not None:
                    P += l1 + l2 <= 1
        # Connectivity after pickups (big-M = n relaxes conservation) -----
        self.f: dict[tuple[int, int], Any] = {}
        self.s: dict[tuple[int, int], Any] = {}
        cap = n - 1
        for t, pa in self.pkany.items():
            check_deadline(deadline)
            tau = t + 1
            for a, (u, w) in enumerate(arcs):
                fv = newvar(f"f{a}_{tau}", 0, cap)
                P += fv <= cap * x[u, tau]
                P += fv <= cap * x[w, tau]
                self.f[a, tau] = fv
            for i in range(V):
                sv = newvar(f"s{i}_{tau}", 0, cap)
                P += sv <= cap * r[i, tau]
                self.s[i, tau] = sv
            P += lsum(self.s[i, tau] for i in range(V)) == cap * pa
            for i in range(V):
                bal = (lsum(self.f[a, tau] for a in tm.out_arcs[i])
                       - lsum(self.f[a, tau] for a in tm.in_arcs[i])
                       - self.s[i, tau] + x[i, tau])
                P += bal <= n * (1 - pa)
                P += bal >= -n * (1 - pa)
        # Objective -------------------------------------------------------
        we, wl, wp, wd = tm.weights
        terms: list = []
        step_terms: list[list] = []
        self.lm = {}
        for t in range(H):
            check_deadline(deadline)
            mvs, pks, dps = (acts(k, t, all_arcs) for k in (MV, PK, DP))
            if tm.unit_objective:  # w * (1 - nop[t]), without constants
                terms.append(we * lsum([*mvs, *pks, *dps]))
                step_terms.append(terms)
                terms = []
                continue
            if mvs and we != wl:
                lm = binvar(f"lm{t}")
                mv_t = lsum(mvs)
                P += lm <= c[t]
                P += lm <= mv_t
                P += lm >= mv_t + c[t] - 1
                self.lm[t] = lm
                terms.append(we * (mv_t - lm) + wl * lm)
            elif mvs:
                terms.append(we * lsum(mvs))
            if pks:
                terms.append(wp * lsum(pks))
            if dps:
                terms.append(wd * lsum(dps))
            step_terms.append(terms)
            terms = []
        # Cumulative cost z[t] (cost of steps < t) and potential cuts.
        z = self.z = [0] + [newvar(f"z{t}", 0, None)
                            for t in range(1, H + 1)]
        for t in range(H):
            check_deadline(deadline)
            P += z[t + 1] == z[t] + lsum(step_terms[t])
        if cuts:
            for side, coef, const, carry in tm.potential_cuts():
                for t in range(1, H):
                    lhs = (lsum(coef[i] * x[i, t] for i in range(V) if coef[i])
                           + const + carry * c[t])
                    P += lhs <= (z[H] - z[t] if side == "rest" else z[t])
        obj = z[H]
        P += obj >= lb_scaled
        P.setObjective(lsum([obj]))

    def start_values(self, traj: Trajectory) -> dict[str, float]:
        """Variable name → value for the HiGHS start solution."""
        tm = self.tm
        V = len(tm.cells)
        val: dict[str, float] = {}
        for t, (tiles, rob, car) in enumerate(traj.states):
            for i in range(V):
                val[self.x[i, t].name] = float(i in tiles)
                val[self.r[i, t].name] = float(i == rob)
            val[self.c[t].name] = float(car)
        chosen = set()
        for t, (kind, a) in enumerate(traj.actions):
            val[self.nop[t].name] = float(kind == NOP)
            if kind != NOP:
                chosen.add((kind, a, t))
        for key, v in self.act.items():
            val[v.name] = float(key in chosen)
        for t in self.pkany:
            kind, _ = traj.actions[t]
            tau = t + 1
            flow: dict[int, int] = {}
            supply = 0
            tiles, rob, _car = traj.states[tau]
            if kind == PK:
                flow, supply = tm.flow_of(tiles, rob)
            for a in range(len(tm.arcs)):
                val[self.f[a, tau].name] = float(flow.get(a, 0))
            for i in range(V):
                val[self.s[i, tau].name] = float(supply if i == rob else 0)
        for t, lm in self.lm.items():
            kind, _ = traj.actions[t]
            val[lm.name] = float(kind == MV and traj.states[t][2])
        for t, zt in enumerate(tm.cumulative_cost(traj)):
            if t > 0:
                val[self.z[t].name] = float(zt)
        return val

    def actions(self) -> list[tuple[str, int]]:
        out: list[tuple[str, int]] = [(NOP, -1)] * self.tm.horizon
        for (kind, a, t), v in self.act.items():
            if v.varValue is not None and v.varValue > 0.5:
                out[t] = (kind, a)
        return out


@contextlib.contextmanager
def _stdout_aside(keep: bool):
    """Send what HiGHS writes to file descriptor 1 (its banner is printed
    even with ``msg=False``) to stderr (``keep``) or /dev/null, so that the
    command line's stdout stays clean JSON."""
    sys.stdout.flush()
    saved = os.dup(1)
    target = os.dup(2) if keep else os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(target, 1)
        yield
    finally:
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None).fflush(None)  # C-level buffers go aside too
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(target)


def _run_watched(h, deadline: float | None) -> None:
    """``h.run()``, but cancelled (``cancelSolve`` through HiGHS' interrupt
    callbacks) once ``deadline`` passes: HiGHS' own ``time_limit`` is not
    always honoured in the MIP solver (measured here: a 58 s limit ran
    197 s; upstream ERGO-Code/HiGHS#885, #2226)."""
    if deadline is None:
        h.run()
        return
    h.HandleUserInterrupt = True
    h.startSolve()
    cancelled = False
    while True:
        done, _status = h.wait(0.05)
        if done:
            return
        if not cancelled and time.perf_counter() > deadline:
            h.cancelSolve()
            cancelled = True


def _solver_class():
    """``pulp.HiGHS`` with a start solution set before the run."""
    import pulp

    class HiGHSStart(pulp.HiGHS):
        start: dict[str, float] | None = None
        deadline: float | None = None  # perf_counter watchdog

        def callSolver(self, lp):
            if self.start:
                import numpy as np

                idx, vals = [], []
                for var in lp.variables():
                    if var.name in self.start:
                        idx.append(var.index)
                        vals.append(self.start[var.name])
                lp.solverModel.setSolution(
                    len(idx), np.array(idx, dtype=np.int32),
                    np.array(vals, dtype=np.float64))
            _run_watched(lp.solverModel, self.deadline)

    return HiGHSStart


def _backend(threads: int | None, msg: bool,
             highs_options: dict[str, Any], cuts: bool):
    def solve(tm: TimeModel, hint: Trajectory | None, lb_scaled: int,
              time_left: float | None) -> Outcome:
        import highspy

        t0 = time.perf_counter()
        deadline = None if time_left is None else t0 + time_left
        try:
            im = IlpModel(tm, lb_scaled, cuts, deadline)
        except BuildTimeout:
            return Outcome("unknown", info={
                "build_s": round(time.perf_counter() - t0, 3),
                "skipped": "time limit hit while building the model"})
        build = time.perf_counter() - t0
        kwargs: dict[str, Any] = {"msg": msg, "mip": True, "gapRel": 0.0,
                                  "gapAbs": 0.99}
        if time_left is not None:
            if time_left - build <= 0:
                return Outcome("unknown", info={"build_s": round(build, 3),
                                                "skipped": "no time left"})
            kwargs["timeLimit"] = time_left - build
        if threads is not None:
            kwargs["threads"] = threads
        solver = _solver_class()(**kwargs, **highs_options)
        solver.start = im.start_values(hint) if hint is not None else None
        if time_left is not None:
            solver.deadline = t0 + time_left + 0.5
        t1 = time.perf_counter()
        with _stdout_aside(msg):
            im.prob.solve(solver)
        h = im.prob.solverModel
        status = h.getModelStatus()
        info_h = h.getInfo()
        obj = info_h.objective_function_value
        bound = info_h.mip_dual_bound
        has_sol = info_h.primal_solution_status == 2  # kSolutionStatusFeasible
        ms = highspy.HighsModelStatus
        info = {"build_s": round(build, 3),
                "solve_s": round(time.perf_counter() - t1, 3),
                "highs_status": h.modelStatusToString(status),
                "mip_gap": info_h.mip_gap,
                "variables": im.prob.numVariables(),
                "constraints": im.prob.numConstraints()}
        if status == ms.kOptimal and has_sol:
            proven = obj - bound < 1 - 1e-6
            return Outcome("optimal" if proven else "feasible",
                           im.actions(), obj, bound, info)
        if status == ms.kInfeasible:
            return Outcome("infeasible", info=info)
        if has_sol:
            return Outcome("feasible", im.actions(), obj, bound, info)
        return Outcome("unknown", info=info)

    return solve


def ilp(instance: Instance, *, cost: CostModel,
        time_limit: float | None = None, seed: int = 0,
        initial: Schedule | None = None, horizon: int | None = None,
        threads: int | None = None, region: str = "auto",
        margin: int = 1, max_rounds: int = 4, msg: bool = False,
        cuts: bool = True,
        highs_options: dict[str, Any] | None = None,
        **params: Any) -> Result:
    """Solve ``instance`` exactly with the MILP time-indexed model.

    Parameters are those of :func:`solvers.cpsat.cpsat`, except
    ``threads`` (HiGHS threads) and ``highs_options`` (extra HiGHS
    options by name, e.g. ``{"random_seed": 1}``); ``seed`` is passed as
    HiGHS ``random_seed``.

    Returns
    -------
    Result
        As for ``cpsat``; ``meta["rounds"]`` holds HiGHS' status, MIP gap
        and sizes per model.
    """
    import highspy
    import pulp

    if params:
        raise ValueError(f"ilp: unknown parameter(s) {sorted(params)}")
    if region not in ("auto", "proven", "bbox"):
        raise ValueError("region must be 'auto', 'proven' or 'bbox'")
    opts = {"random_seed": seed, **(highs_options or {})}
    meta = {"pulp": pulp.__version__,
            "highspy": getattr(highspy, "__version__", "unknown")}
    return run_exact(
        "ilp", _backend(threads, msg, opts, cuts), instance, cost=cost,
        time_limit=time_limit, seed=seed, initial=initial, horizon=horizon,
        region=region, margin=margin, max_rounds=max_rounds,
        params={"threads": threads, "cuts": cuts, **opts}, meta=meta)
