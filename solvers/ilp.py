"""``ilp``: the time-indexed exact model as a MILP (PuLP + HiGHS).

ALGORITHMS.md §7.3: the same :class:`~solvers.timeexp.TimeModel` and the
same blocks (:mod:`solvers.formulation`) as ``cpsat``, with implications
written as linear inequalities and the conditional flow conservation
relaxed by big-M = n when no pickup happens.
The rows go to ``highspy`` directly as arrays (``modeller="pulp"``: the
same rows through ``pulp.HiGHS``, ≈ 4× slower to build), solved with
``mip_rel_gap = 0``; a hint is passed to HiGHS as a start solution.
The whole call returns within its time limit plus ≈ 1 s: every phase is
timed (``meta["rounds"]``: build, load, highs, extract), the build checks
the deadline, HiGHS gets the remaining time as ``time_limit`` and runs in
a forked child process (where ``fork`` exists; elsewhere only HiGHS'
own limit applies) that is killed :data:`CANCEL_GRACE_S` after the
deadline (HiGHS checks neither its limit nor ``cancelSolve`` inside
presolve); presolve probing, which alone would take ≈ 180 s on n = 6, is
off by default.

Guarantee: ``optimal`` only when HiGHS' own model status is
``kOptimal`` (not PuLP's status, which maps time limits to "Optimal"),
the MIP dual bound read from highspy exceeds objective − 1, and the model
provably contains every plan of that cost (see :mod:`solvers.timeexp`);
or HiGHS reports the strict-improvement model infeasible; or the cost
meets the lower bound. Meant for cross-checks up to n ≈ 5.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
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
    :class:`solvers.cpsat.CpsatModel`); ``modeller="pulp"`` only (slow:
    ≈ 4 s to build and 2 s to copy into HiGHS at 40 k columns)."""

    def __init__(self, tm: TimeModel, lb_scaled: int,
                 cuts: bool = True, deadline: float | None = None,
                 cap: int | None = None):
        import pulp

        self.tm = tm
        self.prob = pulp.LpProblem("tilemover", pulp.LpMinimize)
        self.form = build(tm, _Emitter(self.prob), lb_scaled, cuts,
                          deadline, cap)
        self.prob.setObjective(pulp.lpSum([self.form.objective]))

    def start_values(self, traj: Trajectory) -> dict[str, float]:
        """Variable name → value for the HiGHS start solution."""
        return {var.name: float(value)
                for var, value in self.form.hint(traj)}

    def actions(self) -> list[tuple[str, int]]:
        return self.form.actions(
            lambda v: v.varValue is not None and v.varValue > 0.5)


class _Lin:
    """A linear expression ``Σ coef·col + const`` (columns by index)."""

    __slots__ = ("d", "k")

    def __init__(self, d: dict[int, float], k: float = 0.0):
        self.d = d
        self.k = k

    @staticmethod
    def of(v) -> _Lin:
        return v if isinstance(v, _Lin) else _Lin({}, float(v))

    def __add__(self, o):
        o = _Lin.of(o)
        d = dict(self.d)
        for c, a in o.d.items():
            d[c] = d.get(c, 0.0) + a
        return _Lin(d, self.k + o.k)

    __radd__ = __add__

    def __neg__(self):
        return _Lin({c: -a for c, a in self.d.items()}, -self.k)

    def __sub__(self, o):
        return self + (-_Lin.of(o))

    def __rsub__(self, o):
        return _Lin.of(o) + (-self)

    def __mul__(self, m):
        return _Lin({c: a * m for c, a in self.d.items()}, self.k * m)

    __rmul__ = __mul__

    def __le__(self, o):
        return ("<=", self - o)

    def __ge__(self, o):
        return ("<=", _Lin.of(o) - self)

    def __eq__(self, o):  # type: ignore[override]
        return ("==", self - o)

    __hash__ = None  # type: ignore[assignment]


class _Var(_Lin):
    __slots__ = ("col",)

    def __init__(self, col: int):
        super().__init__({col: 1.0})
        self.col = col


class _HighsEmitter:
    """:class:`solvers.formulation.Emitter` writing straight into arrays
    for ``highspy`` (rows as CSR): the same rows as the PuLP emitter, ≈ 4×
    faster to build and copied into HiGHS in one call."""

    def __init__(self):
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.integer: list[int] = []
        self.names: list[str] = []
        self.r_lo: list[float] = []
        self.r_hi: list[float] = []
        self.r_start: list[int] = [0]
        self.r_idx: list[int] = []
        self.r_val: list[float] = []

    def _col(self, name: str, lo: float, hi: float, integer: bool) -> _Var:
        j = len(self.lo)
        self.lo.append(lo)
        self.hi.append(hi)
        self.names.append(name)
        if integer:
            self.integer.append(j)
        return _Var(j)

    def bool(self, name: str, fixed: int | None = None):
        lo, hi = (0, 1) if fixed is None else (fixed, fixed)
        return self._col(name, lo, hi, True)

    def num(self, name: str, lo: int, hi: int):
        return self._col(name, lo, hi, False)

    def lsum(self, terms):
        d: dict[int, float] = {}
        k = 0.0
        for t in terms:
            if isinstance(t, _Lin):
                for c, a in t.d.items():
                    d[c] = d.get(c, 0.0) + a
                k += t.k
            else:
                k += t
        return _Lin(d, k)

    def _row(self, d: dict[int, float], lo: float, hi: float) -> None:
        for c, a in d.items():
            if a:
                self.r_idx.append(c)
                self.r_val.append(a)
        self.r_lo.append(lo)
        self.r_hi.append(hi)
        self.r_start.append(len(self.r_idx))

    def add(self, row) -> None:
        if isinstance(row, bool):  # a row without variables
            if not row:
                raise ValueError("infeasible constant row")
            return
        sense, e = row
        if not any(e.d.values()):
            if (e.k > 1e-9) or (sense == "==" and e.k < -1e-9):
                raise ValueError("infeasible constant row")
            return
        inf = float("inf")
        self._row(e.d, -e.k if sense == "==" else -inf, -e.k)

    def add_if(self, expr, lit, big: int) -> None:
        self.add(expr <= big * (1 - lit))
        self.add(expr >= -big * (1 - lit))

    def exactly_one(self, lits: list) -> None:
        self._row({v.col: 1.0 for v in lits}, 1.0, 1.0)

    def at_most_one(self, lits: list) -> None:
        self._row({v.col: 1.0 for v in lits}, -float("inf"), 1.0)

    def imply(self, lit, conds) -> None:
        for v, val, needed in conds:
            if needed:
                self.add((lit <= v) if val else (lit <= 1 - v))


class HighsModel:
    """The formulation of one :class:`TimeModel` built by
    :class:`_HighsEmitter` and passed to a ``highspy.Highs`` instance."""

    def __init__(self, tm: TimeModel, lb_scaled: int,
                 cuts: bool = True, deadline: float | None = None,
                 cap: int | None = None):
        self.tm = tm
        self.em = _HighsEmitter()
        self.form = build(tm, self.em, lb_scaled, cuts, deadline, cap)
        self.values: list[float] | None = None

    @property
    def num_cols(self) -> int:
        return len(self.em.lo)

    @property
    def num_rows(self) -> int:
        return len(self.em.r_lo)

    def load(self, h) -> None:
        """Copy columns, rows, integrality and objective into ``h``."""
        import highspy
        import numpy as np

        em = self.em
        nc = len(em.lo)
        h.addVars(nc, np.array(em.lo, dtype=np.float64),
                  np.array(em.hi, dtype=np.float64))
        if em.integer:
            h.changeColsIntegrality(
                len(em.integer), np.array(em.integer, dtype=np.int32),
                np.full(len(em.integer), highspy.HighsVarType.kInteger.value,
                        dtype=np.uint8))
        obj = _Lin.of(self.form.objective)
        cols = np.array(list(obj.d), dtype=np.int32)
        h.changeColsCost(len(cols), cols,
                         np.array(list(obj.d.values()), dtype=np.float64))
        if obj.k:
            h.changeObjectiveOffset(obj.k)
        h.addRows(len(em.r_lo), np.array(em.r_lo, dtype=np.float64),
                  np.array(em.r_hi, dtype=np.float64), len(em.r_idx),
                  np.array(em.r_start[:-1], dtype=np.int32),
                  np.array(em.r_idx, dtype=np.int32),
                  np.array(em.r_val, dtype=np.float64))

    def start(self, h, traj: Trajectory) -> None:
        """Pass a trajectory as HiGHS' start solution."""
        import numpy as np

        idx, vals = [], []
        for var, value in self.form.hint(traj):
            if isinstance(var, _Var):
                idx.append(var.col)
                vals.append(float(value))
        h.setSolution(len(idx), np.array(idx, dtype=np.int32),
                      np.array(vals, dtype=np.float64))

    def actions(self) -> list[tuple[str, int]]:
        vals = self.values or []
        return self.form.actions(lambda v: vals[v.col] > 0.5)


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


#: HiGHS ``presolve_rule_off`` bit of presolve probing.
PROBING_OFF = 1 << 15
#: Seconds past its deadline that the watchdog waits before it cancels
#: HiGHS (HiGHS' own ``time_limit`` fires first when it is honoured).
CANCEL_GRACE_S = 0.3


def _can_fork() -> bool:
    import multiprocessing as mp

    return "fork" in mp.get_all_start_methods()


_CAN_FORK = _can_fork()


def _backend(threads: int | None, msg: bool,
             highs_options: dict[str, Any], cuts: bool, modeller: str):
    def solve(tm: TimeModel, hint: Trajectory | None, lb_scaled: int,
              time_left: float | None, cap: int | None = None) -> Outcome:
        if modeller == "pulp":
            return _solve_pulp(tm, hint, lb_scaled, time_left, cap)

        t0 = time.perf_counter()
        deadline = None if time_left is None else t0 + time_left
        try:
            hm = HighsModel(tm, lb_scaled, cuts, deadline, cap)
        except BuildTimeout:
            return Outcome("unknown", info={
                "build_s": round(time.perf_counter() - t0, 3),
                "skipped": "time limit hit while building the model"})
        build_s = time.perf_counter() - t0
        if deadline is not None and time.perf_counter() >= deadline:
            return Outcome("unknown", info={"build_s": round(build_s, 3),
                                            "skipped": "no time left"})
        opts = {"output_flag": bool(msg), "mip_rel_gap": 0.0,
                "mip_abs_gap": 0.99, **highs_options}
        if threads is not None:
            opts["threads"] = threads
        t1 = time.perf_counter()
        if deadline is None:
            d = _highs_run(hm, hint, opts, None, msg)
        elif not _CAN_FORK:
            # No fork (Windows): HiGHS' own limit only, which presolve
            # may overrun.
            d = _highs_run(hm, hint, opts,
                           max(deadline - time.perf_counter(), 0.0), msg)
        else:
            d = _highs_run_in_child(hm, hint, opts, deadline, msg)
        highs_s = time.perf_counter() - t1
        if d.get("values") is not None:
            hm.values = d["values"]
        out = _to_outcome(d, hm.actions)
        out.info.update({"build_s": round(build_s, 3),
                         "load_s": round(d.get("load_s", 0.0), 3),
                         "highs_s": round(highs_s, 3),
                         "extract_s": round(time.perf_counter() - t1
                                            - highs_s, 3),
                         "variables": hm.num_cols,
                         "constraints": hm.num_rows})
        return out

    def _solve_pulp(tm: TimeModel, hint: Trajectory | None, lb_scaled: int,
                    time_left: float | None, cap: int | None) -> Outcome:
        t0 = time.perf_counter()
        deadline = None if time_left is None else t0 + time_left
        try:
            im = IlpModel(tm, lb_scaled, cuts, deadline, cap)
        except BuildTimeout:
            return Outcome("unknown", info={
                "build_s": round(time.perf_counter() - t0, 3),
                "skipped": "time limit hit while building the model"})
        build_s = time.perf_counter() - t0
        kwargs: dict[str, Any] = {"msg": msg, "mip": True, "gapRel": 0.0,
                                  "gapAbs": 0.99}
        if time_left is not None:
            if time_left - build_s <= 0:
                return Outcome("unknown", info={"build_s": round(build_s, 3),
                                                "skipped": "no time left"})
            kwargs["timeLimit"] = time_left - build_s
        if threads is not None:
            kwargs["threads"] = threads
        solver = _solver_class()(**kwargs, **highs_options)
        solver.start = im.start_values(hint) if hint is not None else None
        if time_left is not None:
            solver.deadline = t0 + time_left + CANCEL_GRACE_S
        t1 = time.perf_counter()
        with _stdout_aside(msg):
            im.prob.solve(solver)
        out = _to_outcome(_highs_result(im.prob.solverModel, False),
                          im.actions)
        out.info.update({"build_s": round(build_s, 3),
                         "solve_s": round(time.perf_counter() - t1, 3),
                         "variables": im.prob.numVariables(),
                         "constraints": im.prob.numConstraints()})
        return out

    return solve


def _highs_result(h, want_values: bool) -> dict[str, Any]:
    """HiGHS' own model status, objective, MIP dual bound and (if
    ``want_values`` and there is a solution) the column values."""
    import highspy

    status = h.getModelStatus()
    info_h = h.getInfo()
    ms = highspy.HighsModelStatus
    has_sol = info_h.primal_solution_status == 2  # kSolutionStatusFeasible
    # every column is bounded, so "unbounded or infeasible" is infeasible
    kind = ("optimal" if status == ms.kOptimal else "infeasible"
            if status in (ms.kInfeasible, ms.kUnboundedOrInfeasible)
            else "other")
    return {"kind": kind, "status": h.modelStatusToString(status),
            "obj": info_h.objective_function_value,
            "bound": info_h.mip_dual_bound, "has_sol": has_sol,
            "mip_gap": info_h.mip_gap,
            "values": list(h.getSolution().col_value)
            if has_sol and want_values else None}


def _to_outcome(d: dict[str, Any], actions) -> Outcome:
    """An :class:`Outcome` from :func:`_highs_result`'s dictionary."""
    info = {"highs_status": d["status"], "mip_gap": d.get("mip_gap")}
    if "killed" in d:
        info["killed"] = d["killed"]
    has_sol = d.get("has_sol", False)
    obj, bound = d.get("obj"), d.get("bound")
    acts = actions() if has_sol else None
    if d["kind"] == "optimal" and has_sol:
        proven = obj - bound < 1 - 1e-6
        return Outcome("optimal" if proven else "feasible", acts, obj,
                       bound, info)
    if d["kind"] == "infeasible":
        return Outcome("infeasible", info=info)
    if has_sol:
        return Outcome("feasible", acts, obj, bound, info)
    finite = bound is not None and math.isfinite(bound)
    return Outcome("unknown", bound=bound if finite else None, info=info)


def _highs_run(hm: HighsModel, hint: Trajectory | None,
               opts: dict[str, Any], time_limit: float | None,
               msg: bool) -> dict[str, Any]:
    """Load ``hm`` into a fresh ``highspy.Highs``, run it, read it."""
    import highspy

    t0 = time.perf_counter()
    with _stdout_aside(msg):
        h = highspy.Highs()
        for k, v in opts.items():
            h.setOptionValue(k, v)
        hm.load(h)
        if hint is not None:
            hm.start(h, hint)
        load_s = time.perf_counter() - t0
        if time_limit is not None:
            h.setOptionValue("time_limit", max(time_limit - load_s, 0.01))
        h.run()
        d = _highs_result(h, True)
    d["load_s"] = load_s
    return d


def _child_main(conn, hm, hint, opts, time_limit, msg) -> None:
    try:
        d = _highs_run(hm, hint, opts, time_limit, msg)
    except Exception as exc:  # reported, never raised in the child
        d = {"kind": "other", "status": f"error: {exc!r}"}
    conn.send(d)
    conn.close()


def _highs_run_in_child(hm: HighsModel, hint: Trajectory | None,
                        opts: dict[str, Any], deadline: float,
                        msg: bool) -> dict[str, Any]:
    """:func:`_highs_run` in a forked child process that is killed (by
    its pid, SIGKILL) :data:`CANCEL_GRACE_S` after ``deadline`` if HiGHS
    has not returned: HiGHS' ``time_limit`` and ``cancelSolve`` are not
    checked inside presolve (measured: 5 s limits ran 6.7–10.9 s; a 60 s
    limit 131 s), so a process is the only reliable stop."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    left = deadline - time.perf_counter()
    proc = ctx.Process(target=_child_main,
                       args=(child, hm, hint, opts, left, msg), daemon=True)
    proc.start()
    child.close()
    d: dict[str, Any] | None = None
    wait = deadline + CANCEL_GRACE_S - time.perf_counter()
    try:
        if parent.poll(max(wait, 0.0)):
            d = parent.recv()
    except (EOFError, OSError):
        d = None
    if d is None:
        if proc.is_alive():
            proc.kill()
        d = {"kind": "other", "status": "killed at the deadline",
             "killed": True}
    proc.join(5)
    parent.close()
    return d


def ilp(instance: Instance, *, cost: CostModel,
        time_limit: float | None = None, seed: int = 0,
        initial: Schedule | None = None, horizon: int | None = None,
        threads: int | None = None, region: str = "auto",
        margin: int = 1, max_rounds: int = 4, msg: bool = False,
        cuts: bool = True, strict: bool = True, bounds: str = "best",
        lp_potential: bool = True,
        highs_options: dict[str, Any] | None = None,
        modeller: str = "highspy", **params: Any) -> Result:
    """Solve ``instance`` exactly with the MILP time-indexed model.

    Parameters are those of :func:`solvers.cpsat.cpsat`, except
    ``threads`` (HiGHS threads) and ``highs_options`` (extra HiGHS
    options by name, e.g. ``{"random_seed": 1}``); ``seed`` is passed as
    HiGHS ``random_seed``; ``modeller`` is ``"highspy"`` (arrays passed
    to ``highspy`` directly, default) or ``"pulp"`` (the same rows through
    PuLP's ``HiGHS``; ≈ 4× slower to build, kept for cross-checks).

    Returns
    -------
    Result
        As for ``cpsat``; ``meta["rounds"]`` holds HiGHS' status, MIP gap
        and sizes per model.
    """
    import highspy

    if params:
        raise ValueError(f"ilp: unknown parameter(s) {sorted(params)}")
    if region not in ("auto", "proven", "bbox"):
        raise ValueError("region must be 'auto', 'proven' or 'bbox'")
    if modeller not in ("highspy", "pulp"):
        raise ValueError("modeller must be 'highspy' or 'pulp'")
    # HiGHS' presolve probing is off by default: on n = 6 models (53 k
    # columns) it would run ≈ 180 s, and past a 60 s limit it overran by
    # 70 s; off, presolve takes ≈ 15 s and the limit holds (measured).
    opts = {"random_seed": seed, "presolve_rule_off": PROBING_OFF,
            **(highs_options or {})}
    meta: dict[str, Any] = {
        "highspy": getattr(highspy, "__version__", "unknown")}
    if modeller == "pulp":
        import pulp

        meta["pulp"] = pulp.__version__
    return run_exact(
        "ilp", _backend(threads, msg, opts, cuts, modeller), instance,
        cost=cost, time_limit=time_limit, seed=seed, initial=initial,
        horizon=horizon, region=region, margin=margin, max_rounds=max_rounds,
        strict=strict, bounds=bounds, potential=lp_potential and cuts,
        params={"threads": threads, "cuts": cuts, "strict": strict,
                "modeller": modeller, "lp_potential": lp_potential,
                **opts}, meta=meta)
