"""``ilp``: the time-indexed exact model as a MILP (PuLP + HiGHS).

ALGORITHMS.md §7.3: the same :class:`~solvers.timeexp.TimeModel` and the
same blocks (:mod:`solvers.formulation`) as ``cpsat``, with implications
written as linear inequalities and the conditional flow conservation
relaxed by big-M = n when no pickup happens.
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
from solvers.formulation import build
from solvers.timeexp import (
    BuildTimeout,
    Outcome,
    TimeModel,
    Trajectory,
    run_exact,
)


class _Emitter:
    """:class:`solvers.formulation.Emitter` for PuLP: implications as
    ``lit ≤ v`` / ``lit ≤ 1 − v`` (only those the frames do not imply),
    conditional rows by big-M, flows and costs continuous."""

    def __init__(self, prob):
        import pulp

        self.P = prob
        self.pulp = pulp
        add_var = getattr(prob, "add_variable", None)
        if add_var is not None:  # PuLP >= 3.3 (LpVariable deprecated)
            self._new = lambda name, lo, hi, cat: add_var(name, lo, hi,
                                                          cat=cat)
        else:
            self._new = lambda name, lo, hi, cat: pulp.LpVariable(
                name, lo, hi, cat=cat)

    def bool(self, name: str, fixed: int | None = None):
        # (LpBinary would reset the bounds to [0, 1]: use LpInteger)
        lo, hi = (0, 1) if fixed is None else (fixed, fixed)
        return self._new(name, lo, hi, self.pulp.LpInteger)

    def num(self, name: str, lo: int, hi: int):
        return self._new(name, lo, hi, self.pulp.LpContinuous)

    def lsum(self, terms):
        return self.pulp.lpSum(terms)

    def add(self, row) -> None:
        if isinstance(row, bool):  # a row without variables
            if not row:
                raise ValueError("infeasible constant row")
            return
        self.P += row

    def add_if(self, expr, lit, big: int) -> None:
        self.P += expr <= big * (1 - lit)
        self.P += expr >= -big * (1 - lit)

    def exactly_one(self, lits: list) -> None:
        self.P += self.pulp.lpSum(lits) == 1

    def at_most_one(self, lits: list) -> None:
        self.P += self.pulp.lpSum(lits) <= 1

    def imply(self, lit, conds) -> None:
        for v, val, needed in conds:
            if needed:
                self.P += (lit <= v) if val else (lit <= 1 - v)


class IlpModel:
    """The PuLP formulation of one :class:`TimeModel`
    (:func:`solvers.formulation.build`, the same blocks as
    :class:`solvers.cpsat.CpsatModel`)."""

    def __init__(self, tm: TimeModel, lb_scaled: int,
                 cuts: bool = True, deadline: float | None = None):
        import pulp

        self.tm = tm
        self.prob = pulp.LpProblem("tilemover", pulp.LpMinimize)
        self.form = build(tm, _Emitter(self.prob), lb_scaled, cuts,
                          deadline)
        self.prob.setObjective(pulp.lpSum([self.form.objective]))

    def start_values(self, traj: Trajectory) -> dict[str, float]:
        """Variable name → value for the HiGHS start solution."""
        return {var.name: float(value)
                for var, value in self.form.hint(traj)}

    def actions(self) -> list[tuple[str, int]]:
        return self.form.actions(
            lambda v: v.varValue is not None and v.varValue > 0.5)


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
