"""LNS with exact A* windows (solvers/lns.py): every schedule verified,
never worse than its incumbent, strictly better on GLC schedules of
overlapping instances, ``optimal`` only at the proven bound."""

from __future__ import annotations

import random
import time

from instances import CostModel, Status, verify
from solvers.bfs import bfs_optimum
from solvers.lns import boundaries, improve
from solvers.registry import solve
from tests.shapes import random_instance

KINDS = ("separated", "bisectors", "overlap")


def test_lns_results_verified_and_optimal_only_at_bound() -> None:
    rng = random.Random(61)
    for k in range(12):
        inst = random_instance(rng.randint(3, 5), rng, KINDS[k % 3])
        cost = CostModel.unit() if k % 2 else CostModel.expensive_pickup(2)
        res = solve(inst, "lns", cost=cost, time_limit=3.0)
        assert res.status in (Status.OPTIMAL, Status.TIMEOUT)
        assert res.schedule is not None  # solve() verified it
        opt = bfs_optimum(inst, cost=cost)
        assert res.cost >= opt - 1e-9
        assert res.lower_bound <= opt + 1e-9
        if res.status == Status.OPTIMAL:
            assert abs(res.cost - opt) < 1e-9


def test_improve_never_worse_and_strictly_better_on_glc() -> None:
    """On GLC schedules of overlapping instances, 40 exact windows cut the
    cost (deterministic: window solves are proofs, not time-outs)."""
    rng = random.Random(62)
    cost = CostModel.unit()
    better = 0
    for _ in range(6):
        inst = random_instance(rng.randint(9, 12), rng, "overlap")
        glc = solve(inst, "glc", cost=cost)
        sched, stats = improve(inst, glc.schedule, cost,
                               deadline=time.perf_counter() + 120,
                               seed=1, sizes=(2, 3), window_time=30.0,
                               max_windows=40)
        v = verify(inst, sched, cost)
        assert v.ok
        assert v.cost <= glc.cost + 1e-9
        assert stats["final_cost"] == v.cost
        better += v.cost < glc.cost - 1e-9
    assert better >= 3


def test_boundaries_are_the_trip_states() -> None:
    rng = random.Random(63)
    inst = random_instance(6, rng, "separated")
    res = solve(inst, "glc")
    ops = list(res.schedule.operations)
    bounds = boundaries(inst, ops)
    assert len(bounds) == len(res.schedule.trips()) + 1
    assert bounds[0][1] == inst.start and bounds[-1][1] == inst.target
    for idx, _tiles, _r in bounds[1:]:
        assert ops[idx - 1].kind == "dropoff"


def test_improve_grows_the_window_when_every_size_is_retired() -> None:
    """From an optimal schedule nothing improves: size 2 retires after
    3·trips fruitless windows, then size 3 joins (``grow``) and retires
    too; the schedule stays optimal and verified."""
    rng = random.Random(64)
    cost = CostModel.unit()
    inst = random_instance(5, rng, "separated")
    opt = solve(inst, "astar", cost=cost)
    assert opt.status == Status.OPTIMAL
    trips = len(boundaries(inst, list(opt.schedule.operations))) - 1
    assert trips >= 3
    sched, stats = improve(inst, opt.schedule, cost,
                           deadline=time.perf_counter() + 300, seed=2,
                           sizes=(2,), grow=(3,), window_time=30.0)
    assert stats.get("grown") == 3
    assert stats["windows"] >= 3 * trips
    v = verify(inst, sched, cost)
    assert v.ok and abs(v.cost - opt.cost) < 1e-9
