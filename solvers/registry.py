"""One registry of algorithm names and one call shape for all of them.

Every algorithm is a function ``f(instance, *, cost, time_limit, seed,
**params) -> Result``. :func:`solve` looks it up, handles the model's
trivial cases, times the run and — trusting nothing — replays the returned
schedule through the independent verifier. A schedule that fails the
verifier is never passed on: the result becomes ``failed`` with the
verifier's reason.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from instances.cost import CostModel
from instances.instance import Instance
from instances.result import Result, Status
from instances.schedule import Schedule
from instances.verify import verify


@dataclass(frozen=True)
class AlgorithmSpec:
    """Registry entry: ``target`` is ``"module:function"``, imported lazily
    so that importing the registry never pulls in solver backends."""

    name: str
    target: str
    kind: str  # "approximation", "heuristic", "exact", "anytime", "baseline"
    guarantee: str
    obstacles: bool = False

    def load(self) -> Callable[..., Result]:
        mod, fn = self.target.split(":")
        return getattr(importlib.import_module(mod), fn)


ALGORITHMS: dict[str, AlgorithmSpec] = {}


def register(spec: AlgorithmSpec) -> None:
    ALGORITHMS[spec.name] = spec


for _spec in (
    AlgorithmSpec("ch2c", "heuristics.ch2c:ch2c", "approximation",
                  "constant factor for disjoint boxes, 2-scaled inputs "
                  "(Becker et al.); carry-optimal displacement there; "
                  "with obstacles only where its histograms avoid them",
                  obstacles=True),
    AlgorithmSpec("glc", "heuristics.glc:glc", "heuristic",
                  "complete for n >= 2 without obstacles", obstacles=True),
    AlgorithmSpec("mwpm", "heuristics.mwpm:mwpm", "heuristic",
                  "incomplete: may report failed", obstacles=True),
    AlgorithmSpec("rrt", "heuristics.rrt:rrt", "heuristic",
                  "anytime; finishes with GLC", obstacles=True),
    AlgorithmSpec("convoy", "solvers.convoy:convoy", "heuristic",
                  "incomplete: may report failed; tiles crawl three at a "
                  "time (cost -> 4/3 of the carried distance on far "
                  "transport)", obstacles=True),
    AlgorithmSpec("astar", "solvers.astar:astar", "exact",
                  "optimal when status is optimal", obstacles=True),
    AlgorithmSpec("lns", "solvers.lns:lns", "anytime",
                  "weighted A*, then exact A* windows; never worse than "
                  "its incumbent; optimal only when cost = proven bound",
                  obstacles=True),
    AlgorithmSpec("portfolio", "solvers.portfolio:portfolio", "anytime",
                  "CH2C, MWPMexpand, GLC, then verified local search; "
                  "never worse than the cheapest of the three when they "
                  "finish within the limit", obstacles=True),
    AlgorithmSpec("cpsat", "solvers.cpsat:cpsat", "exact",
                  "optimal when status is optimal"),
    AlgorithmSpec("ilp", "solvers.ilp:ilp", "exact",
                  "optimal when status is optimal"),
):
    register(_spec)


def available() -> list[str]:
    """Names whose implementation module can be imported."""
    out = []
    for name, spec in ALGORITHMS.items():
        try:
            spec.load()
        except (ImportError, AttributeError):
            continue
        out.append(name)
    return out


def finish(result: Result, instance: Instance,
           cost: CostModel) -> Result:
    """Verify ``result.schedule`` and fill counters and cost from the
    verifier (never from the planner). Invalid → ``failed``."""
    if result.schedule is None:
        result.counters = None
        result.cost = None
        return result
    verdict = verify(instance, result.schedule, cost)
    if not verdict.ok:
        result.meta["reason"] = (
            f"internal error: planner produced an invalid schedule "
            f"(operation {verdict.index}: {verdict.reason})")
        result.meta["invalid_schedule_ops"] = len(result.schedule)
        result.status = Status.FAILED
        result.schedule = None
        result.counters = None
        result.cost = None
        return result
    result.counters = verdict.counters
    result.cost = verdict.cost
    if (result.lower_bound is not None and result.cost is not None
            and result.lower_bound > result.cost + 1e-9):
        # A bound above a verified cost is a bug in the bound: drop it.
        result.meta["discarded_lower_bound"] = result.lower_bound
        result.lower_bound = None
    return result


def solve(instance: Instance, algorithm: str = "glc", *,
          cost: CostModel | None = None, time_limit: float | None = None,
          seed: int = 0, **params: Any) -> Result:
    """Run a registered algorithm and return its verified :class:`Result`.

    Parameters
    ----------
    instance : Instance
    algorithm : str
        A name of :data:`ALGORITHMS`.
    cost : CostModel
        Cost model (unit by default); the algorithm may or may not aim at
        it, the reported cost is always computed under it.
    time_limit : float, optional
        Seconds; honoured by anytime and exact algorithms.
    seed : int
        For randomised algorithms.
    **params
        Passed through to the algorithm.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}; choose from "
                         f"{', '.join(ALGORITHMS)}")
    spec = ALGORITHMS[algorithm]
    cost = cost or CostModel.unit()
    t0 = time.perf_counter()
    name = instance.name
    if instance.start == instance.target:
        res = Result(algorithm, name, Status.OPTIMAL,
                     Schedule(instance.robot, ()), lower_bound=0.0,
                     params=dict(params), meta={"reason": "start = target"})
    elif not instance.feasible_trivially:
        res = Result(algorithm, name, Status.INFEASIBLE, params=dict(params),
                     meta={"reason": "n = 1 and start != target: the robot "
                                     "cannot lift the tile it stands on"})
    elif instance.obstacles and not spec.obstacles:
        res = Result(algorithm, name, Status.FAILED, params=dict(params),
                     meta={"reason": f"{algorithm} does not support "
                                     "obstacles"})
    else:
        fn = spec.load()
        res = fn(instance, cost=cost, time_limit=time_limit, seed=seed,
                 **params)
    res.runtime_s = time.perf_counter() - t0
    res.params.setdefault("seed", seed)
    if time_limit is not None:
        res.params.setdefault("time_limit", time_limit)
    return finish(res, instance, cost)
