"""The independent verifier: counters, costs and every kind of rejection,
each compared with the networkx reference checker of tests/independent.py.
"""

from __future__ import annotations

import random

import pytest

from instances import CostModel, Instance, Schedule
from instances.cost import COUNTERS
from instances.verify import Verdict, VerificationError, check, verify

try:  # run as the ``tests`` package or with tests/ on sys.path
    from tests import independent as ind
    from tests.shapes import (
        comb,
        random_polyomino,
        ring,
        special_instances,
        u_shape,
    )
except ImportError:
    import independent as ind
    from shapes import comb, random_polyomino, ring, special_instances, u_shape

LINE4 = {(0, 0), (1, 0), (2, 0), (3, 0)}


def inst(start, target=None, robot=None, obstacles=()) -> Instance:
    start = set(start)
    return Instance(frozenset(start),
                    frozenset(start if target is None else target),
                    robot, "t", frozenset(obstacles))


def both(instance: Instance, ops, robot=None, cost=None,
         local_check=True) -> tuple[Verdict, ind.Outcome]:
    """The verifier's and the reference checker's verdicts."""
    robot = instance.robot if robot is None else robot
    v = verify(instance, Schedule(robot, tuple(ops)), cost,
               local_check=local_check)
    ref = ind.check(instance.start, instance.target, instance.robot, ops,
                    schedule_robot=robot, obstacles=instance.obstacles)
    return v, ref


def assert_rejected(instance, ops, code, index, robot=None):
    for local in (True, False):
        v, ref = both(instance, ops, robot, local_check=local)
        assert not ref.ok and ref.code == code and ref.index == index
        assert not v.ok, v
        assert v.index == index, v
        assert ind.CODES[code] in v.reason, v.reason
        assert "\n" not in v.reason
        assert v.counters == {} and v.cost is None


# ------------------------------------------------------------ valid
def test_valid_pickup_dropoff_counters():
    i = inst({(0, 0), (1, 0)}, {(0, 0), (0, 1)}, (0, 0))
    v, ref = both(i, [("pickup", 1, 0), ("dropoff", 0, 1)])
    assert v.ok and ref.ok
    assert v.counters == ref.counters == {
        "move_empty": 0, "move_loaded": 0, "pickup": 1, "dropoff": 1,
        "makespan": 2, "pairs": 1, "tile_displacement": 2}
    assert v.cost == 2


def test_valid_loaded_and_empty_moves():
    i = inst(LINE4, {(1, 0), (2, 0), (3, 0), (4, 0)}, (0, 0))
    ops = [("move", 1, 0), ("pickup", 0, 0), ("move", 2, 0),
           ("move", 3, 0), ("dropoff", 4, 0), ("move", 2, 0)]
    v, ref = both(i, ops)
    assert v.ok and ref.ok
    assert v.counters == ref.counters
    assert v.counters == {"move_empty": 2, "move_loaded": 2, "pickup": 1,
                          "dropoff": 1, "makespan": 6, "pairs": 1,
                          "tile_displacement": 4}


def test_empty_schedule_and_free_end_tile():
    i = inst(LINE4, robot=(0, 0))
    v, ref = both(i, [])
    assert v.ok and ref.ok and v.counters["makespan"] == 0 and v.cost == 0
    v, ref = both(i, [("move", 1, 0), ("move", 2, 0)])
    assert v.ok and v.counters == ref.counters
    assert v.counters["move_empty"] == 2


def test_ring_pickup_needs_the_fallback_search_and_passes():
    r = ring(4, 4)
    i = inst(r, (r - {(1, 0)}) | {(1, 1)}, (0, 0))
    ops = [("pickup", 1, 0), ("move", 0, 1), ("dropoff", 1, 1)]
    for local in (True, False):
        v, ref = both(i, ops, local_check=local)
        assert v.ok and ref.ok and v.counters == ref.counters
        assert v.counters["move_loaded"] == 1


def test_accepts_plain_objects_and_lists():
    i = inst({(0, 0), (1, 0)}, {(0, 0), (0, 1)}, (0, 0))
    assert verify(i, Raw([0, 0], [["pickup", 1, 0], ["dropoff", 0, 1]])).ok


@pytest.mark.parametrize("cost", [
    CostModel.unit(), CostModel.lam(0.0), CostModel.lam(0.3),
    CostModel.expensive_pickup(5), CostModel(0.5, 2.0, 3.0, 0.25),
    CostModel.parse("lambda=1"),
])
def test_weighted_cost_under_presets(cost):
    i = inst(LINE4, {(1, 0), (2, 0), (3, 0), (4, 0)}, (0, 0))
    ops = [("move", 1, 0), ("pickup", 0, 0), ("move", 2, 0),
           ("move", 3, 0), ("dropoff", 4, 0), ("move", 2, 0),
           ("move", 1, 0)]
    v, ref = both(i, ops, cost=cost)
    assert v.ok and v.counters == ref.counters
    want = sum(getattr(cost, k) * ref.counters[k] for k in COUNTERS)
    assert v.cost == pytest.approx(want)
    # me=3, ml=2, pickup=1, dropoff=1
    assert v.cost == pytest.approx(3 * cost.move_empty
                                   + 2 * cost.move_loaded
                                   + cost.pickup + cost.dropoff)


# ------------------------------------------------------------ rejections
def test_not_adjacent():
    assert_rejected(inst(LINE4, robot=(0, 0)), [("move", 2, 0)],
                    "adjacent", 0)
    assert_rejected(inst(LINE4, robot=(0, 0)),
                    [("move", 1, 0), ("move", 2, 1)], "adjacent", 1)
    assert_rejected(inst(LINE4, robot=(0, 0)),
                    [("move", 1, 0), ("move", 2, 0), ("pickup", 0, 0)],
                    "adjacent", 2)


def test_pickup_of_own_tile_is_not_adjacent():
    assert_rejected(inst(LINE4, robot=(0, 0)), [("pickup", 0, 0)],
                    "adjacent", 0)


def test_move_onto_empty_cell():
    assert_rejected(inst(LINE4, robot=(0, 0)),
                    [("move", 1, 0), ("move", 1, 1)], "move_empty_cell", 1)


def test_move_onto_cell_just_lifted():
    i = inst(LINE4, robot=(1, 0))
    assert_rejected(i, [("pickup", 0, 0), ("move", 0, 0)],
                    "move_empty_cell", 1)


def test_pickup_while_carrying():
    i = inst(LINE4, robot=(1, 0))
    assert_rejected(i, [("pickup", 0, 0), ("move", 2, 0),
                        ("pickup", 3, 0)], "pickup_carrying", 2)


def test_pickup_of_empty_cell():
    assert_rejected(inst(LINE4, robot=(0, 0)), [("pickup", 0, 1)],
                    "pickup_empty_cell", 0)


def test_pickup_of_cut_tile_local():
    # (1, 0) in a line: the local test alone already fails.
    assert_rejected(inst(LINE4, robot=(0, 0)), [("pickup", 1, 0)],
                    "cut", 0)


def test_pickup_of_cut_tile_found_by_search():
    # The U's bottom middle: two arcs locally, really a cut.
    u = u_shape(5, 4)
    assert_rejected(inst(u, robot=(1, 0)), [("move", 2, 0), ("move", 3, 0),
                                            ("pickup", 2, 0)], "cut", 2)
    # A comb's spine between teeth.
    c = comb(3, 2)
    assert_rejected(inst(c, robot=(0, 0)), [("move", 1, 0),
                                            ("pickup", 2, 0)], "cut", 1)


def test_dropoff_on_a_tile():
    i = inst(LINE4, robot=(1, 0))
    assert_rejected(i, [("pickup", 0, 0), ("dropoff", 2, 0)],
                    "dropoff_on_tile", 1)


def test_dropoff_while_not_carrying():
    assert_rejected(inst(LINE4, robot=(0, 0)), [("dropoff", 0, 1)],
                    "dropoff_not_carrying", 0)
    i = inst(LINE4, robot=(1, 0))
    assert_rejected(i, [("pickup", 0, 0), ("dropoff", 0, 0),
                        ("dropoff", 1, 1)], "dropoff_not_carrying", 2)


def test_dropoff_on_obstacle():
    i = inst({(0, 0), (1, 0)}, robot=(0, 0), obstacles={(0, 1)})
    assert_rejected(i, [("pickup", 1, 0), ("dropoff", 0, 1)],
                    "dropoff_on_obstacle", 1)


def test_ends_carrying():
    i = inst(LINE4, robot=(1, 0))
    assert_rejected(i, [("pickup", 0, 0)], "ends_carrying", 1)
    assert_rejected(i, [("pickup", 0, 0), ("move", 2, 0)],
                    "ends_carrying", 2)


def test_final_shape_differs():
    i = inst(LINE4, {(1, 0), (2, 0), (3, 0), (4, 0)}, (1, 0))
    assert_rejected(i, [], "shape", 0)
    assert_rejected(i, [("pickup", 0, 0), ("dropoff", 0, 0)], "shape", 2)
    assert_rejected(i, [("pickup", 0, 0), ("dropoff", 1, 1)], "shape", 2)


def test_robot_start_mismatch():
    i = inst(LINE4, robot=(0, 0))
    assert_rejected(i, [("move", 1, 0)], "robot", 0, robot=(1, 0))
    v = verify(i, Schedule((2, 0), ()))
    assert not v.ok and v.index == 0 and "robot" in v.reason


def test_unknown_kind():
    i = inst(LINE4, robot=(0, 0))
    assert_rejected(i, [("move", 1, 0), ("jump", 2, 0)], "kind", 1)
    v = verify(i, Schedule((0, 0), (("mo\nve", 1, 0),)))
    assert not v.ok and v.index == 0 and "\n" not in v.reason


def test_first_error_wins():
    # Several faults: the first operation in order is reported.
    i = inst(LINE4, robot=(1, 0))
    ops = [("pickup", 0, 0), ("move", 2, 0), ("move", 9, 9),
           ("pickup", 3, 0)]
    assert_rejected(i, ops, "adjacent", 2)


# ------------------------------------------------------------ untrusted
class Raw:
    """A schedule object that bypasses Schedule's conversions."""

    def __init__(self, robot, ops):
        self.robot = robot
        self.operations = ops


@pytest.mark.parametrize("op", [
    ("move", 1.0, 0), ("move", 1, 0.0), ("move", "1", 0),
    ("move", 1, "0"), ("move", [1], 0), ("move", None, 0),
    ("move", 1), ("move", 1, 0, 0), "move", 7,
])
def test_malformed_operations_are_rejected_not_coerced(op):
    i = inst(LINE4, robot=(0, 0))
    for local in (True, False):
        v = verify(i, Raw((0, 0), [("move", 1, 0), op]), local_check=local)
        assert not v.ok and v.index == 1, v
        assert "\n" not in v.reason
    ref = ind.check(i.start, i.target, i.robot, [("move", 1, 0), op])
    assert not ref.ok and ref.index == 1


def test_huge_coordinate_cannot_alias_a_tile():
    # (0, 2**32) would pack like (1, 0) if y were not range-checked.
    i = inst(LINE4, robot=(0, 0))
    v = verify(i, Raw((0, 0), [("move", 0, 1 << 32)]))
    assert not v.ok and v.index == 0 and "out of range" in v.reason
    v = verify(i, Raw((0, 0), [("move", 1, -(1 << 40))]))
    assert not v.ok and v.index == 0


def test_bad_schedule_robot():
    i = inst(LINE4, robot=(0, 0))
    for robot in (None, (0,), (0, 0, 0), (0.5, 0)):
        v = verify(i, Raw(robot, []))
        assert not v.ok and v.index == 0 and "\n" not in v.reason


# ------------------------------------------------------------ API
def test_check_raises_with_verdict():
    i = inst(LINE4, robot=(0, 0))
    with pytest.raises(VerificationError) as e:
        check(i, Schedule((0, 0), (("pickup", 1, 0),)))
    assert e.value.verdict.index == 0
    assert str(e.value).startswith("operation 0:")
    assert check(i, Schedule((0, 0), ())).ok


def test_verdict_to_dict():
    i = inst({(0, 0), (1, 0)}, {(0, 0), (0, 1)}, (0, 0))
    d = verify(i, Schedule((0, 0), (("pickup", 1, 0),
                                    ("dropoff", 0, 1)))).to_dict()
    assert d["valid"] is True and d["cost"]["makespan"] == 2
    assert d["weighted_cost"] == 2 and d["tile_displacement"] == 2
    d = verify(i, Schedule((0, 0), (("pickup", 0, 0),))).to_dict()
    assert d == {"valid": False, "index": 0, "reason": d["reason"]}


# ------------------------------------------------------------ agreement
def _agree(instance: Instance, ops) -> None:
    for local in (True, False):
        v, ref = both(instance, ops, local_check=local)
        assert v.ok == ref.ok, (v, ref)
        if ref.ok:
            assert v.counters == ref.counters
        else:
            assert v.index == ref.index
            assert ind.CODES[ref.code] in v.reason


def test_agrees_with_reference_on_random_walks():
    rng = random.Random(7)
    shapes = [i.start for i in special_instances()]
    shapes += [random_polyomino(rng.randint(2, 20), rng) for _ in range(20)]
    for cells in shapes:
        robot = rng.choice(sorted(cells))
        ops = ind.random_legal_schedule(set(cells), robot, 40, rng)
        end = ind.final_tiles(cells, ops)
        _agree(inst(cells, end, robot), ops)
        # Same walk, a different target: rejected at the end.
        other = inst(cells, random_polyomino(len(cells), rng, (50, 50)),
                     robot)
        _agree(other, ops)


def test_numpy_integer_coordinates_are_accepted():
    np = pytest.importorskip("numpy")
    i = inst(LINE4, {(1, 0), (2, 0), (3, 0), (4, 0)}, (0, 0))
    ops = [("move", np.int64(1), np.int64(0)), ("pickup", 0, 0),
           ("move", np.int32(2), 0), ("move", 3, np.int64(0)),
           ("dropoff", np.int64(4), np.int64(0))]
    v = verify(i, Raw((0, 0), ops))
    assert v.ok and v.counters["tile_displacement"] == 4
    v = verify(i, Raw((0, 0), [("move", np.float64(1), 0)]))
    assert not v.ok and v.index == 0
    # A fixed-width shift would wrap (7 << 32 == 0 in int32) and alias
    # (7, 1) onto the tile (0, 1).
    col = inst({(0, 0), (0, 1)}, robot=(0, 0))
    v = verify(col, Raw((0, 0), [("move", np.int32(7), np.int32(1))]))
    assert not v.ok and v.index == 0 and "not adjacent" in v.reason
