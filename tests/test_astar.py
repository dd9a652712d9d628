"""A* (solvers.astar) against the independent brute force (solvers.bfs).

Every A* schedule goes through ``solvers.registry.solve``, which replays it
in the verifier; BFS schedules are verified here directly.
"""

from __future__ import annotations

import math
import random

import pytest

from instances import CostModel, Instance, Status, verify
from instances.geometry import neighbours
from solvers.astar import _SH, TripMetric, _bits, _Search, astar
from solvers.bfs import bfs_optimum, bfs_search
from solvers.registry import solve
from tests.shapes import random_instance, special_instances

KINDS = ("separated", "bisectors", "overlap")


def _instances(count: int, nmax: int, seed: int) -> list[Instance]:
    rng = random.Random(seed)
    return [random_instance(rng.randint(2, nmax), rng, KINDS[i % 3])
            for i in range(count)]


def _check_optimal(inst: Instance, cost: CostModel, **params) -> float:
    opt = bfs_optimum(inst, cost=cost, max_states=3_000_000)
    assert opt is not None
    res = solve(inst, "astar", cost=cost, **params)
    assert res.status is Status.OPTIMAL, (inst.to_dict(), res.meta)
    assert res.cost == pytest.approx(opt), inst.to_dict()
    assert res.lower_bound == pytest.approx(opt)
    return opt


# test_astar_core checks both engines on 4 × 45 more of these.
@pytest.mark.parametrize("seed", range(2))
def test_unit_cost_equals_bfs(seed: int) -> None:
    for inst in _instances(45, 5, seed):
        _check_optimal(inst, CostModel.unit(), use_glc=seed % 2 == 0)


def test_unit_cost_n6_equals_bfs() -> None:
    rng = random.Random(6)
    for i in range(4):
        inst = random_instance(6, rng, KINDS[i % 3])
        _check_optimal(inst, CostModel.unit())


@pytest.mark.parametrize("cost", [CostModel.lam(0.5),
                                  CostModel.expensive_pickup(3),
                                  CostModel(1.0, 0.5, 0.25, 0.0)],
                         ids=["lambda0.5", "pickup3", "cheap-loaded"])
def test_weighted_cost_equals_dijkstra(cost: CostModel) -> None:
    # cheap-loaded (loaded < empty moves) exercises the q = p trips.
    for inst in _instances(20, 4 if cost.pickup == 0 else 5, 11):
        _check_optimal(inst, cost)


def test_special_instances() -> None:
    by_name = {i.name: i for i in special_instances()}
    cat = by_name["caterpillar"]
    assert _check_optimal(cat, CostModel.unit()) == 19
    cup = by_name["cup-cap"].with_robot((0, 1))
    assert _check_optimal(cup, CostModel.unit()) == 29
    for name in ("n2-sep", "n2-overlap"):
        _check_optimal(by_name[name], CostModel.unit())


def test_bfs_schedules_verify() -> None:
    for cost in (CostModel.unit(), CostModel.lam(0.5)):
        for inst in _instances(15, 4, 3):
            out = bfs_search(inst, cost)
            assert out is not None
            v = verify(inst, out[1], cost)
            assert v.ok and v.cost == pytest.approx(out[0])


def test_obstacles_equal_bfs() -> None:
    rng = random.Random(5)
    done = 0
    while done < 25:
        inst = random_instance(rng.randint(2, 4), rng)
        occ = inst.start | inst.target
        ring = sorted({nb for c in occ for nb in neighbours(c)} - occ)
        obst = frozenset(rng.sample(ring, min(len(ring), 4)))
        inst = Instance(inst.start, inst.target, inst.robot,
                        name="obst", obstacles=obst)
        opt = bfs_optimum(inst, max_states=300_000)
        if opt is None:
            continue  # BFS cannot decide; A* need not either
        res = solve(inst, "astar")
        assert res.status is Status.OPTIMAL and res.cost == opt
        done += 1


def test_weighted_search_is_bounded() -> None:
    for inst in _instances(30, 5, 21):
        opt = bfs_optimum(inst)
        res = solve(inst, "astar", weight=2.0, decay=1.0, use_glc=False)
        assert res.has_schedule
        assert res.cost <= 2.0 * opt + 1e-9
        assert res.lower_bound <= opt + 1e-9
        if res.status is Status.OPTIMAL:
            assert res.cost == opt


def test_warm_start_keeps_exactness() -> None:
    # With a time limit, a weighted warm-start run seeds the exact run.
    for k, inst in enumerate(_instances(24, 5, 51)):
        opt = _check_optimal(inst, CostModel.unit(), time_limit=60.0,
                             use_glc=k % 2 == 0)
        res = solve(inst, "astar", time_limit=60.0, warm=0.5,
                    warm_weight=3.0, use_glc=False)
        assert res.status is Status.OPTIMAL and res.cost == opt


def test_polish_improves_a_poor_incumbent() -> None:
    # The warm start's LNS windows (astar._polish) turn CH2C's schedule
    # into a strictly cheaper valid one and never into a worse one.
    import time

    from heuristics.ch2c import ch2c
    from solvers.astar import _polish

    rng = random.Random(12)
    gained = 0
    for i in range(6):
        inst = random_instance(6, rng, KINDS[i % 3])
        base = ch2c(inst, cost=CostModel.unit()).schedule
        assert base is not None
        c0 = verify(inst, base, CostModel.unit()).cost
        new, stats = _polish(inst, CostModel.unit(), base,
                             time.perf_counter() + 2.0, time.perf_counter)
        v = verify(inst, new, CostModel.unit())
        assert v.ok and v.cost <= c0
        assert stats["windows"] > 0
        gained += v.cost < c0
    assert gained >= 4


def test_warm_lns_keeps_exactness_and_tolerates_no_time() -> None:
    rng = random.Random(21)
    for i in range(8):
        inst = random_instance(rng.randint(3, 6), rng, KINDS[i % 3])
        opt = bfs_optimum(inst, max_states=3_000_000)
        for wl in (0.0, 1.0):
            res = solve(inst, "astar", time_limit=30.0, warm=0.3,
                        warm_lns=wl)
            assert res.status is Status.OPTIMAL and res.cost == opt
    # A zero time limit leaves no time to polish: still a valid answer.
    res = solve(inst, "astar", time_limit=0.0, warm_lns=1.0)
    assert res.status in (Status.TIMEOUT, Status.OPTIMAL)
    assert res.lower_bound is None or res.lower_bound <= opt + 1e-9


def test_limits_give_valid_bound_and_schedule() -> None:
    rng = random.Random(8)
    for i in range(6):
        inst = random_instance(5, rng, KINDS[i % 3])
        opt = bfs_optimum(inst, max_states=3_000_000)
        for use_glc in (False, True):
            res = solve(inst, "astar", max_states=20, use_glc=use_glc)
            assert res.status in (Status.TIMEOUT, Status.OPTIMAL)
            assert res.lower_bound is not None
            assert res.lower_bound <= opt + 1e-9
            if res.status is Status.TIMEOUT:
                assert res.meta["reason"] == "state limit"
            if res.has_schedule:  # verified by solve()
                assert res.cost >= opt
        res = solve(inst, "astar", time_limit=0.0, use_glc=False)
        assert res.status in (Status.TIMEOUT, Status.OPTIMAL)
        assert res.lower_bound <= opt + 1e-9


def test_initial_and_upper() -> None:
    for inst in _instances(12, 5, 31):
        opt_out = bfs_search(inst)
        assert opt_out is not None
        opt, sched = opt_out
        res = solve(inst, "astar", initial=sched, use_glc=False)
        assert res.status is Status.OPTIMAL and res.cost == opt
        res = solve(inst, "astar", upper=opt, use_glc=False)
        assert res.status is Status.OPTIMAL and res.cost == opt
        res = solve(inst, "astar", upper=opt - 1, use_glc=False)
        assert res.status is Status.FAILED and not res.has_schedule
        assert res.lower_bound == opt - 1


def test_heuristic_consistent_on_macro_edges() -> None:
    """h(s) <= c(s, s') + h(s') on every edge the expansion generates,
    h = 0 at goals, and the root bound is <= the optimum (the matching and
    count_far part; the moment bound is only admissible, tested below)."""
    costs = (CostModel.unit(), CostModel.lam(0.5),
             CostModel.expensive_pickup(3), CostModel(1.0, 0.5, 0.25, 0.0))
    rng = random.Random(4)
    for k, inst in enumerate(_instances(24, 6, 41)):
        cost = costs[k % len(costs)]
        s = _Search(inst, cost, 1.0, 1.0, 10**6, None, False,
                    use_moment=False)
        assert s.h(s.T, s.grid.idx(min(inst.target))) == 0
        key = (s.S << _SH) | s.r0
        s.info[key] = (0.0, -1, -1)
        g = 0.0
        for _ in range(6):
            heap: list = []
            s.expand(key, g, heap)
            if not heap:
                break
            mask, r = key >> _SH, key & ((1 << _SH) - 1)
            h0 = s.h(mask, r)
            for _f, ng, k2, _ex in heap:
                h2 = s.h(k2 >> _SH, k2 & ((1 << _SH) - 1))
                assert h0 <= (-ng - g) + h2 + 1e-9
            _f, ng, key, _ex = rng.choice(heap)
            g = -ng
        if k % 4 == 0:
            opt = bfs_optimum(inst, cost=cost)
            assert s.h(s.S, s.r0) <= opt + 1e-9


def test_moment_heuristic_admissible_on_search_states() -> None:
    """With the moment bound, h(C, r) <= the brute-force optimum from
    (C, r) on states the expansion generates (unit and weighted)."""
    costs = (CostModel.unit(), CostModel.expensive_pickup(3),
             CostModel(1.0, 0.5, 0.25, 0.0))
    rng = random.Random(5)
    checked = 0
    for k, inst in enumerate(_instances(18, 5, 43)):
        cost = costs[k % len(costs)]
        s = _Search(inst, cost, 1.0, 1.0, 10**6, None, False)
        key = (s.S << _SH) | s.r0
        s.info[key] = (0.0, -1, -1)
        heap: list = []
        s.expand(key, 0.0, heap)
        for _f, _ng, k2, _ex in rng.sample(heap, min(3, len(heap))):
            mask, r = k2 >> _SH, k2 & ((1 << _SH) - 1)
            cells = frozenset(s.grid.cells[i] for i in _bits(mask))
            sub = Instance(cells, inst.target, s.grid.cells[r])
            opt = bfs_optimum(sub, cost=cost)
            assert s.h(mask, r) <= opt + 1e-9
            checked += 1
    assert checked >= 30


def test_trip_metric_closed_form() -> None:
    """L equals the brute-force minimum over relay counts and is a metric
    on distances satisfying the Z² triangle/parity conditions."""
    for cost in (CostModel.unit(), CostModel.lam(0.3),
                 CostModel.expensive_pickup(2.5), CostModel(1, 2, 0.1, 0)):
        L = TripMetric(cost)
        pd, ml = cost.pickup + cost.dropoff, cost.move_loaded
        for d in range(1, 30):
            brute = min(k * pd + ml * max(d - 2 * k, d % 2)
                        for k in range(1, d + 2))
            assert L(d) == pytest.approx(brute)
        if cost.is_unit:
            assert [L(d) for d in range(5)] == [0, 3, 2, 3, 4]
        for a in range(15):
            for b in range(15):
                for d in range(abs(a - b), a + b + 1, 2):
                    assert L(d) <= L(a) + L(b) + 1e-9


def test_direct_call_and_registry_flags() -> None:
    inst = special_instances()[-1]
    res = astar(inst, cost=CostModel.unit())
    assert res.algorithm == "astar" and res.status is Status.OPTIMAL
    same = Instance(inst.start, inst.start, inst.robot)
    assert astar(same, cost=CostModel.unit()).status is Status.OPTIMAL
    with pytest.raises(ValueError):
        astar(inst, cost=CostModel.unit(), weight=0.5)
    one = Instance(frozenset({(0, 0)}), frozenset({(2, 0)}))
    res1 = astar(one, cost=CostModel.unit(), use_glc=False)
    assert res1.status is Status.INFEASIBLE and res1.schedule is None
    assert not math.isnan(res.lower_bound)
