"""``cpsat``: the time-indexed exact model on OR-Tools CP-SAT.

ALGORITHMS.md §7.2. The model data (region, arcs, horizon, fixings,
dominance rules, weights, cuts) comes from :mod:`solvers.timeexp`, the
constraint blocks from :mod:`solvers.formulation` (shared with ``ilp``);
this module only says how CP-SAT writes them. Variables, for states
t = 0..H and steps t < H:

- ``x[v,t]`` tile at v, ``r[v,t]`` robot at v, ``c[t]`` carrying;
- one action per step: ``mv[a,t]`` / ``pk[a,t]`` / ``dp[a,t]`` over grid
  arcs ``a = (u, w)`` (robot on u; moves onto / lifts / fills w), or
  ``nop[t]``;
- after a pickup at step t, a single-commodity flow at state t+1 rooted at
  the robot cell proves the remaining tiles connected.

Guarantee: ``optimal`` only when CP-SAT proves the model optimum
(``relative_gap_limit = 0``, absolute gap < 1 in integer units) *and* the
model provably contains every plan of that cost (proven region and
horizon, see :mod:`solvers.timeexp`), when CP-SAT proves INFEASIBLE the
strict-improvement model (every plan cheaper than the verified incumbent
lives in it), or when the cost meets the lower bound; ``meta["proof"]``
names the argument. The incumbent comes from exact A* on a short budget
(n ≤ 12), else heuristics; it is only an upper bound, never a proof.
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
from solvers.formulation import build
from solvers.timeexp import (
    BuildTimeout,
    Outcome,
    TimeModel,
    Trajectory,
    run_exact,
)


class _Emitter:
    """:class:`solvers.formulation.Emitter` for CP-SAT."""

    def __init__(self, model):
        self.m = model

    def bool(self, name: str, fixed: int | None = None):
        v = self.m.new_bool_var(name)
        if fixed is not None:
            self.m.add(v == fixed)
        return v

    def num(self, name: str, lo: int, hi: int):
        return self.m.new_int_var(lo, hi, name)

    def lsum(self, terms):
        return sum(terms)

    def add(self, row) -> None:
        if isinstance(row, bool):  # a row without variables
            if not row:
                raise ValueError("infeasible constant row")
            return
        self.m.add(row)

    def add_if(self, expr, lit, big: int) -> None:
        self.m.add(expr == 0).only_enforce_if(lit)

    def exactly_one(self, lits: list) -> None:
        self.m.add_exactly_one(lits)

    def at_most_one(self, lits: list) -> None:
        self.m.add_at_most_one(lits)

    def imply(self, lit, conds) -> None:
        if len(conds) == 1:
            v, val, _needed = conds[0]
            self.m.add_implication(lit, v if val else ~v)
            return
        self.m.add_bool_and([v if val else ~v for v, val, _n in conds]
                            ).only_enforce_if(lit)


class CpsatModel:
    """The CP-SAT formulation of one :class:`TimeModel`
    (:func:`solvers.formulation.build`; kept as an object so tests can
    inspect it and ``export_model`` can write it)."""

    def __init__(self, tm: TimeModel, lb_scaled: int,
                 cuts: bool = True, deadline: float | None = None,
                 cap: int | None = None):
        from ortools.sat.python import cp_model

        self.tm = tm
        self.model = cp_model.CpModel()
        self.form = build(tm, _Emitter(self.model), lb_scaled, cuts,
                          deadline, cap)
        self.model.minimize(self.form.objective)

    def add_hint(self, traj: Trajectory) -> None:
        """Hint every variable from a trajectory (CP-SAT prefers full
        hints)."""
        for var, value in self.form.hint(traj):
            self.model.add_hint(var, value)

    def actions_from(self, solver) -> list[tuple[str, int]]:
        return self.form.actions(solver.boolean_value)


def _backend(num_workers: int, seed: int, sat_params: dict[str, Any],
             log: bool, cuts: bool):
    def solve(tm: TimeModel, hint: Trajectory | None, lb_scaled: int,
              time_left: float | None, cap: int | None = None) -> Outcome:
        from ortools.sat.python import cp_model

        t0 = time.perf_counter()
        deadline = None if time_left is None else t0 + time_left
        try:
            cm = CpsatModel(tm, lb_scaled, cuts, deadline, cap)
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
          strict: bool = True, bounds: str = "best",
          lp_potential: bool = True,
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
        Add the potential cuts of ALGORITHMS.md §6 on the cumulative *trip*
        cost (pickups, drops, loaded moves: remaining ≥ Σ φ_T over the
        tiles, so far ≥ Σ φ_S, and the optimal matching duals), so every
        empty move uses up slack.
    strict : bool
        Strict-improvement model below an incumbent (see
        :func:`solvers.timeexp.run_exact`, 4.): INFEASIBLE proves the
        incumbent optimal.
    bounds : {"best", "chain", "none"}
        Which lower bound feeds the ``objective ≥ LB`` row and the proof
        by a bound (``"none"``: only the model proves; for tests).
    lp_potential : bool
        With ``bounds="best"`` and ``cuts``: solve the start's flow LP once
        (at most a fifth of the limit) and write its dual potential
        (:func:`lower_bounds.flow_lp.flow_lp_potential`, a lower bound on
        the cost-to-go of every state) as a row at every state: cost of
        the steps from t on ≥ potential of state t. The same LP gives
        the ``flow_lp`` root bound.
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
        max_rounds=max_rounds, strict=strict, bounds=bounds,
        potential=lp_potential and cuts,
        params={"num_workers": num_workers, "cuts": cuts, "strict": strict,
                "lp_potential": lp_potential, **extra}, meta=meta)
