"""RRT* (heuristics.rrt): verified schedules, never worse than GLC,
seed determinism, obstacles, time limit."""

from __future__ import annotations

import random

from shapes import random_instance, special_instances
from test_glc import free_reachable, random_obstacles

from heuristics.rrt import matching_distance, ops_cost
from instances.cost import CostModel
from instances.result import Status
from instances.schedule import Op
from solvers.registry import solve


def test_rrt_random_instances_not_worse_than_glc():
    rng = random.Random("rrt")
    improved = 0
    for kind in ("separated", "bisectors", "overlap"):
        for _ in range(10):
            inst = random_instance(rng.randint(2, 14), rng, kind)
            res = solve(inst, "rrt", iterations=15)
            glc = solve(inst, "glc")
            assert res.status in (Status.FEASIBLE, Status.OPTIMAL), res.meta
            assert res.cost <= glc.cost
            improved += res.cost < glc.cost
    assert improved > 0


def test_rrt_special_instances():
    for inst in special_instances():
        res = solve(inst, "rrt", iterations=8)
        assert res.status in (Status.FEASIBLE, Status.OPTIMAL), inst.name


def test_rrt_seed_determinism():
    rng = random.Random(4)
    inst = random_instance(12, rng, "separated")
    a = solve(inst, "rrt", seed=5, iterations=20)
    b = solve(inst, "rrt", seed=5, iterations=20)
    assert a.schedule == b.schedule
    assert a.meta["nodes"] == b.meta["nodes"]


def test_rrt_other_cost_model():
    rng = random.Random(8)
    inst = random_instance(10, rng, "overlap")
    cm = CostModel.expensive_pickup(5)
    res = solve(inst, "rrt", cost=cm, iterations=15)
    glc = solve(inst, "glc", cost=cm)
    assert res.status is Status.FEASIBLE
    assert res.cost <= glc.cost


def test_rrt_obstacles():
    rng = random.Random("rrt-obs")
    for _ in range(12):
        inst = random_instance(rng.randint(2, 10), rng)
        inst = random_obstacles(inst, rng, rng.randint(1, 12))
        res = solve(inst, "rrt", iterations=8)
        if free_reachable(inst):
            assert res.status in (Status.FEASIBLE, Status.OPTIMAL)
            assert not {(o.x, o.y) for o in res.schedule.operations
                        if o.kind == "dropoff"} & inst.obstacles
        else:
            assert res.status is Status.INFEASIBLE


def test_rrt_time_limit_still_finishes():
    rng = random.Random(2)
    inst = random_instance(20, rng, "separated")
    res = solve(inst, "rrt", iterations=10_000, time_limit=0.3)
    assert res.status is Status.FEASIBLE
    assert res.meta["time_limit_hit"]


def test_helpers():
    a = frozenset({(0, 0), (1, 0)})
    b = frozenset({(0, 0), (0, 3)})
    assert matching_distance(a, b) == 4
    assert matching_distance(a, a) == 0
    ops = (Op("move", 1, 0), Op("pickup", 2, 0), Op("move", 0, 0),
           Op("dropoff", 0, 1))
    cm = CostModel(move_empty=1, move_loaded=10, pickup=100, dropoff=1000)
    assert ops_cost(ops, cm) == 1111
