"""instances.trip_profile against hand counts and the verifier's counters."""

from __future__ import annotations

import random

from instances import Schedule, trip_profile, verify
from solvers.registry import solve
from tests.shapes import random_instance


def test_hand_made_schedule():
    # walk 2, carry 3, walk 1, relay (carry 1) of the tile just dropped,
    # carry 0 (lift and drop beside), then 2 moves after the last drop.
    sched = Schedule.from_ops((0, 0), [
        ("move", 1, 0), ("move", 2, 0), ("pickup", 3, 0),
        ("move", 2, 1), ("move", 1, 1), ("move", 0, 1), ("dropoff", 0, 2),
        ("move", 0, 1), ("pickup", 0, 2), ("move", 1, 1),
        ("dropoff", 1, 2), ("pickup", 0, 1), ("dropoff", 0, 0),
        ("move", 1, 1), ("move", 2, 1)])
    p = trip_profile(sched)
    assert p.trips == 3 and p.carry == (3, 1, 0)
    assert p.short == 2 and p.repicked == 1
    assert p.walk_legs == (2, 1, 0, 2)
    assert p.move_empty == 5 and p.move_loaded == 4
    assert p.operations == 15
    assert abs(p.empty_share - 5 / 15) < 1e-12
    assert sched.profile() == p
    d = p.to_dict()
    assert d["trips"] == 3 and abs(d["mean_carry"] - 4 / 3) < 1e-12
    assert trip_profile(Schedule((0, 0))).to_dict()["empty_share"] == 0.0


def test_agrees_with_the_verifier_on_solver_schedules():
    rng = random.Random(7)
    for _k in range(12):
        inst = random_instance(rng.randint(4, 12), rng)
        for alg in ("ch2c", "glc"):
            res = solve(inst, alg)
            if res.schedule is None:
                continue
            c = verify(inst, res.schedule).counters
            p = trip_profile(res.schedule)
            assert p.trips == c["pickup"] == c["dropoff"]
            assert p.move_empty == c["move_empty"]
            assert p.move_loaded == c["move_loaded"]
            assert sum(p.walk_legs) == p.move_empty
            assert len(p.carry) == p.trips
