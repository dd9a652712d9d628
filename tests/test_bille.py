"""The Bill-E gait model: primitives, rules, gait verifier, converter,
exact gait A* (against a plain search written here) and the gait planner.
"""

from __future__ import annotations

import heapq
import itertools
import random

import pytest

from heuristics.bille_plan import bille_plan
from heuristics.builder import Builder
from instances import Instance, InstanceError, Schedule, Status
from instances.bille import (
    LOCOMOTION,
    PRIMITIVES,
    BilleRules,
    Pose,
    carry_bound,
    chain_bound,
    convert,
    convert_trips,
    default_pose,
    from_dict,
    handling_check,
    infeasibility_certificate,
    locomote,
    poses_facing,
    to_dict,
    trip_lower_bound,
    verify_gait,
)
from instances.config import is_connected
from instances.geometry import manhattan
from lower_bounds.gait import gait_lower_bound
from solvers.bfs import bfs_search
from solvers.bille_astar import bille_astar
from tests.shapes import random_instance

B, F = (0, 0), (1, 0)  # the standard test pose, heading +x
#: The strict reading: front-only handling, no assists.
STRICT = BilleRules(reach="front", assist=False)

# Hand table (independent of the code): where each primitive puts the
# feet from back (0,0), front (1,0), and the cell that needs a tile.
TABLE = {
    "forward": (((1, 0), (2, 0)), (2, 0)),
    "backward": (((-1, 0), (0, 0)), (-1, 0)),
    "front_cw": (((0, 0), (0, -1)), (0, -1)),
    "front_ccw": (((0, 0), (0, 1)), (0, 1)),
    "forward_cw": (((1, 0), (1, -1)), (1, -1)),
    "forward_ccw": (((1, 0), (1, 1)), (1, 1)),
    "turn_cw": (((0, 0), (-1, 0)), (-1, 0)),
    "turn_ccw": (((0, 0), (-1, 0)), (-1, 0)),
}


def inst(start, target=None, pose=(B, F), obstacles=(), robot=None):
    start = frozenset(start)
    target = start if target is None else frozenset(target)
    bille = None if pose is None else {"back": pose[0], "front": pose[1]}
    robot = robot if robot is not None else (
        pose[0] if pose is not None else None)
    return Instance(start, target, robot, obstacles=frozenset(obstacles),
                    bille=bille)


def run(instance, prims, rules=None):
    p = default_pose(instance)
    return verify_gait(instance, p.back, p.front, prims, rules)


# ------------------------------------------------------------ primitives
@pytest.mark.parametrize("prim", LOCOMOTION)
def test_locomotion_table(prim):
    (nb, nf), need = TABLE[prim]
    assert locomote(Pose(B, F), prim) == (Pose(nb, nf), need)
    ok = run(inst({B, F, need}), [prim])
    assert ok.ok and ok.counters[prim] == 1 and ok.gait_makespan == 1
    other = next(c for c in ((0, 1), (1, 1), (0, -1), (2, 0))
                 if c != need)
    bad = run(inst({B, F, other}), [prim])
    assert not bad.ok and bad.index == 0
    assert prim in bad.reason and str(list(need)) in bad.reason


def test_rotation_directions():
    # Heading +y: clockwise points to +x, counter-clockwise to −x.
    p = Pose((0, 0), (0, 1))
    assert locomote(p, "front_cw")[0] == Pose((0, 0), (1, 0))
    assert locomote(p, "front_ccw")[0] == Pose((0, 0), (-1, 0))
    assert locomote(p, "forward_cw")[0] == Pose((0, 1), (1, 1))
    assert locomote(p, "turn_ccw")[0] == Pose((0, 0), (0, -1))


def test_midpoint_moves_by_one():
    # The fact behind trip_lower_bound: every locomotion primitive moves
    # b + f by exactly 2 in L1.
    for h in ((1, 0), (0, 1), (-1, 0), (0, -1)):
        p = Pose((0, 0), h)
        for prim in LOCOMOTION:
            q = locomote(p, prim)[0]
            m0 = (p.back[0] + p.front[0], p.back[1] + p.front[1])
            m1 = (q.back[0] + q.front[0], q.back[1] + q.front[1])
            assert manhattan(m0, m1) == 2
            assert manhattan(q.back, q.front) == 1


def test_pickup_dropoff_and_weights():
    line = {(0, 0), (1, 0), (2, 0)}
    v = run(inst(line), ["pickup", "dropoff"])
    assert v.ok and v.counters["pickup"] == v.counters["dropoff"] == 1
    assert v.counters["pairs"] == 1 and v.gait_makespan == 2
    w = run(inst(line), ["pickup", "dropoff"],
            BilleRules(weights={"pickup": 5, "dropoff": 0.5}))
    assert w.gait_makespan == 5.5
    with pytest.raises(ValueError):
        BilleRules(weights={"jump": 1})
    with pytest.raises(ValueError):
        BilleRules(weights={"forward": -1})


def test_default_pose_order_and_override():
    # +x first, then +y, −x, −y.
    s = {(0, 0), (0, 1), (-1, 0), (0, -1)}
    i = Instance(frozenset(s), frozenset(s), (0, 0))
    assert default_pose(i) == Pose((0, 0), (0, 1))
    i2 = Instance(frozenset(s), frozenset(s), (0, 0),
                  bille={"back": (0, 0), "front": (-1, 0)})
    assert default_pose(i2) == Pose((0, 0), (-1, 0))
    with pytest.raises(InstanceError):
        default_pose(Instance(frozenset({(0, 0)}), frozenset({(0, 0)})))


# ------------------------------------------------------------ rules
def test_front_clear_and_hard_pickup():
    strip = {(x, y) for x in range(4) for y in range(2)}
    pose = Pose(B, F)  # gripper cell (2,0), tile in front at (3,0)
    assert handling_check(strip, pose, BilleRules(), pickup=True) == (
        "front_clear", True)
    loose = BilleRules(front_clear=False)
    assert handling_check(strip, pose, loose, pickup=True) == (None, True)
    strict = BilleRules(front_clear=False, max_neighbours=True)
    assert handling_check(strip, pose, strict, pickup=True)[0] == (
        "max_neighbours")
    line = {(0, 0), (1, 0), (2, 0)}
    assert handling_check(line, pose, strict, pickup=True) == (None, False)
    # verifier: blocked at index 0 by default, allowed without the rule
    v = run(inst(strip), ["pickup", "dropoff"])
    assert not v.ok and v.index == 0 and "front_clear" in v.reason
    v = run(inst(strip), ["pickup", "dropoff"], loose)
    assert v.ok and v.hard_locations == 2  # counted, not forbidden
    v = run(inst(strip), ["pickup", "dropoff"], strict)
    assert not v.ok and v.index == 0 and "max_neighbours" in v.reason


def test_hard_counted_vs_forbidden_in_block():
    block = {(x, y) for x in range(3) for y in range(3)}
    pose = ((0, 1), (1, 1))  # faces (2,1): neighbours (2,0), (2,2)
    v = run(inst(block, pose=pose), ["pickup", "dropoff"])
    assert v.ok and v.hard_locations == 2 and v.hard_cells[0] == (0, (2, 1))
    v = run(inst(block, pose=pose), ["pickup", "dropoff"],
            BilleRules(max_neighbours=True))
    assert not v.ok and v.index == 0


def test_l_corner_leaf_cannot_be_picked():
    s = {(0, 0), (1, 0), (2, 0), (2, 1)}  # (2,1) is an L-corner leaf
    t = {(-1, 0), (0, 0), (1, 0), (2, 0)}
    assert poses_facing(s - {(2, 1)}, (2, 1)) == []
    i = Instance(frozenset(s), frozenset(t), (0, 0))
    b = Builder(s, (0, 0))
    b.transfer((2, 1), (-1, 0))
    r = convert(i, b.schedule(), STRICT)
    assert not r.ok and r.trip == 0 and r.rule == "no_pose"
    assert r.trip_cells == ((2, 1), (-1, 0)) and "[2, 1]" in r.reason
    # the straight end (0,0) can be picked front-on: heading −x
    assert poses_facing(s - {(0, 0)}, (0, 0)) == [Pose((2, 0), (1, 0))]
    # and the exact solver proves the instance gait-infeasible
    assert bille_astar(i, rules=STRICT).status == Status.INFEASIBLE
    # reach = sides (the default) lifts it from beside the front foot
    r = convert(i, b.schedule())
    assert r.ok and r.primitives == ["forward", ("pickup", (2, 1)),
                                     "turn_cw", "dropoff"]
    assert r.counters["assists"] == 0
    # front-only with assists: the same trip, one assisted pickup
    fa = BilleRules(reach="front")
    r = convert(i, b.schedule(), fa)
    assert r.ok and r.counters["assists"] == 1
    assert ("assisted_pickup", (2, 1)) in r.primitives
    assert r.gait_makespan == 3 + fa.assist_cost


def _notch():
    row = {(x, 1) for x in range(-1, 4)}
    s = row | {(-1, 0), (0, 0), (2, 0), (3, 0), (4, 1)}
    t = (s - {(4, 1)}) | {(1, 0)}
    b = Builder(s, (3, 1))
    b.transfer((4, 1), (1, 0))
    return Instance(frozenset(s), frozenset(t), (3, 1)), b.schedule()


def test_notch_between_collinear_tiles():
    i, sched = _notch()
    assert default_pose(i) == Pose((3, 1), (4, 1))
    r = convert(i, sched, STRICT)
    assert not r.ok and r.trip == 0 and r.rule == "front_clear"
    assert "dropoff" in r.reason and "[1, 0]" in r.reason
    loose = BilleRules(front_clear=False, reach="front", assist=False)
    r = convert(i, sched, loose)
    assert r.ok and r.hard_locations == 1
    v = verify_gait(i, r.start.back, r.start.front, r.primitives, loose)
    assert v.ok and v.gait_makespan == r.gait_makespan
    r = convert(i, sched, BilleRules(front_clear=False, max_neighbours=True,
                                     reach="front", assist=False))
    assert not r.ok and r.rule == "max_neighbours"
    # from the side of the front foot the notch fills (hard: 2 neighbours)
    r = convert(i, sched)
    assert r.ok and ("dropoff", (1, 0)) in r.primitives
    assert r.hard_locations == 1 and r.counters["assists"] == 0
    # max_neighbours forbids that; only an assisted dropoff is left
    mx = BilleRules(max_neighbours=True)
    r = convert(i, sched, mx)
    assert r.ok and r.counters["assists"] == 1 and r.hard_locations == 0
    assert r.primitives[-1] == ("assisted_dropoff", (1, 0))
    r = convert(i, sched, BilleRules(max_neighbours=True, assist=False))
    assert not r.ok and r.rule in ("front_clear", "max_neighbours")


# ------------------------------------------------------------ verifier
L_SHAPE = {(0, 0), (1, 0), (2, 0), (0, 1), (0, 2)}


@pytest.mark.parametrize("prims, index, phrase", [
    (["pickup", "pickup"], 1, "while carrying"),
    (["pickup", "front_ccw", "pickup"], 2, "while carrying"),
    (["pickup", "front_ccw", "dropoff"], 2, "dropoff on a tile"),
    (["dropoff"], 0, "while not carrying"),
    (["pickup", "dropoff", "dropoff"], 2, "while not carrying"),
    (["pickup", "forward"], 1, "forward needs a tile at [2, 0]"),
    (["front_ccw", "pickup", "hop"], 2, "unknown primitive"),
    (["pickup"], 1, "ends while carrying"),
    (["forward_cw"], 0, "needs a tile"),
])
def test_verifier_rejects_at_index(prims, index, phrase):
    v = run(inst(L_SHAPE), prims)
    assert not v.ok and v.index == index and phrase in v.reason


def test_verifier_more_rejections():
    # pickup of an empty cell
    v = run(inst({(0, 0), (1, 0), (1, 1)}), ["pickup"])
    assert not v.ok and v.index == 0 and "empty" in v.reason
    # cut tile (front_clear off so that the connectivity test is reached)
    line = {(0, 0), (1, 0), (2, 0), (3, 0)}
    v = run(inst(line), ["pickup"], BilleRules(front_clear=False))
    assert not v.ok and v.index == 0 and "cut tile" in v.reason
    # obstacle
    s = {(0, 0), (1, 0), (2, 0), (0, 1)}
    v = run(inst(s, obstacles={(0, 2)}), ["pickup", "front_ccw", "dropoff"])
    assert not v.ok and v.index == 2 and "obstacle" in v.reason
    # final shape
    v = run(inst(L_SHAPE, L_SHAPE - {(2, 0)} | {(1, 1)}), ["forward"])
    assert not v.ok and v.index == 1 and "final shape" in v.reason
    # start pose must be the instance's
    i = inst(L_SHAPE)
    v = verify_gait(i, (1, 0), (0, 0), [])
    assert not v.ok and "start pose" in v.reason
    v = verify_gait(i, (1, 0), (0, 0), [], strict_start=False)
    assert v.ok
    # a legal one: pick (2,0), turn to face (0,2) and put it there? No:
    # (0,2) is a tile; put it back instead, then walk.
    v = run(inst(L_SHAPE), ["pickup", "dropoff", "front_ccw"])
    assert v.ok and v.counters["locomotion"] == 1


def test_json_block_roundtrip():
    d = to_dict(Pose((0, 0), (1, 0)), ["forward", "pickup"])
    assert d == {"back": [0, 0], "front": [1, 0],
                 "primitives": ["forward", "pickup"]}
    assert from_dict(d) == (Pose((0, 0), (1, 0)), ["forward", "pickup"])
    for bad in ({"back": [0, 0], "front": [1, 0]},
                {"back": [0, 0], "front": [1, 0], "primitives": ["fly"]},
                {"back": [0, 0.5], "front": [1, 0], "primitives": []}):
        with pytest.raises(InstanceError):
            from_dict(bad)


# ------------------------------------------------------------ bounds
def test_gait_metric_bounds():
    for d in range(60):
        assert chain_bound(d) <= trip_lower_bound(d)
        assert chain_bound(d) == min(
            [max(3 * k, d - k) for k in range(1, d + 2)]) if d else True
        assert chain_bound(d) >= (2 + -(-(d - 2) // 2) if d >= 2 else
                                  3 * (d == 1))  # at least §8's bound
        for e in range(60):
            assert chain_bound(d) + chain_bound(e) >= chain_bound(d + e)
        assert chain_bound(d + 1) >= chain_bound(d)
    # trip_lower_bound itself is not a metric (relays are cheaper)
    assert trip_lower_bound(10) * 2 < trip_lower_bound(20)
    # carried tile: facing the target directly costs exactly 1 (dropoff)
    assert carry_bound((1, 0), (2, 0)) == 1  # b=(0,0), f=(1,0), q=(2,0)


# ------------------------------------------------------------ plain search
_MOVES = {  # independent table: name -> (new back, new front) as lambdas
    "forward": lambda b, f, h, cw, ccw: (f, _add(f, h)),
    "backward": lambda b, f, h, cw, ccw: (_sub(b, h), b),
    "front_cw": lambda b, f, h, cw, ccw: (b, _add(b, cw)),
    "front_ccw": lambda b, f, h, cw, ccw: (b, _add(b, ccw)),
    "forward_cw": lambda b, f, h, cw, ccw: (f, _add(f, cw)),
    "forward_ccw": lambda b, f, h, cw, ccw: (f, _add(f, ccw)),
    "turn_cw": lambda b, f, h, cw, ccw: (b, _sub(b, h)),
    "turn_ccw": lambda b, f, h, cw, ccw: (b, _sub(b, h)),
}


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def _handle_ok(tiles, b, f, q, h, front_clear, max_nb, pickup):
    if _add(q, h) in tiles and front_clear:
        return False
    occ = sum(1 for d in ((1, 0), (0, 1), (-1, 0), (0, -1))
              if _add(q, d) != f and _add(q, d) in tiles)
    if max_nb and occ >= 2:
        return False
    return not pickup or is_connected(tiles - {q})


def _around(f, h):
    """Front, right, left of the front foot (independent of the code)."""
    return [_add(f, h), _add(f, (h[1], -h[0])), _add(f, (-h[1], h[0]))]


def _handle_weight(tiles, b, f, q, h, rules, pickup, cut=True):
    """Cheapest legal weight of handling q (None if illegal); q's
    occupancy is the caller's check (and connectivity unless ``cut``).
    Independent of instances.bille."""
    ws = []
    if pickup and cut and not is_connected(tiles - {q}):
        return None
    if (q == _add(f, h) or rules.reach == "sides") and _handle_ok(
            tiles, b, f, q, h, rules.front_clear, rules.max_neighbours,
            False):
        ws.append(rules.weight("pickup" if pickup else "dropoff"))
    if rules.assist:
        ws.append(rules.assist_cost)
    return min(ws) if ws else None


def plain_search(instance, rules=None, max_states=200_000):
    """Uniform-cost search over (tiles, b, f, carrying); no heuristic."""
    rules = rules or BilleRules()
    p0 = default_pose(instance)
    start = (frozenset(instance.start), p0.back, p0.front, False)
    goal = frozenset(instance.target)
    best = {start: 0.0}
    heap = [(0.0, 0, start)]
    tick = itertools.count(1)
    done = set()
    while heap:
        g, _, s = heapq.heappop(heap)
        if s in done:
            continue
        done.add(s)
        tiles, b, f, carrying = s
        if not carrying and tiles == goal:
            return g
        if len(done) > max_states:
            return "limit"
        h = _sub(f, b)
        cw, ccw = (h[1], -h[0]), (-h[1], h[0])
        nxt = []
        for name, mv in _MOVES.items():
            nb, nf = mv(b, f, h, cw, ccw)
            landing = nf if nb in (b, f) else nb
            if landing in tiles:
                nxt.append((rules.weight(name), (tiles, nb, nf, carrying)))
        for q in _around(f, h):
            w = _handle_weight(tiles, b, f, q, h, rules, not carrying)
            if w is None:
                continue
            if not carrying and q in tiles:
                nxt.append((w, (tiles - {q}, b, f, True)))
            if carrying and q not in tiles:
                nxt.append((w, (tiles | {q}, b, f, False)))
        for w, t in nxt:
            if g + w < best.get(t, float("inf")):
                best[t] = g + w
                heapq.heappush(heap, (g + w, next(tick), t))
    return None  # exhausted: infeasible


LINE6 = Instance(frozenset((x, 0) for x in range(6)),
                 frozenset((x, 0) for x in range(-1, 5)))


def _blk(w, h, dx=0, dy=0):
    return {(x + dx, y + dy) for x in range(w) for y in range(h)}


def _pair(s, t):
    return Instance(frozenset(s), frozenset(t))


#: Tiny gait-feasible cases (2-thick shapes; thin ones rarely are).
FEASIBLE = [
    LINE6,
    _pair(_blk(3, 2), _blk(3, 2, 1, 0)),
    _pair(_blk(3, 2), _blk(3, 2, 0, 1)),
    _pair(_blk(3, 2), _blk(3, 2) - {(0, 1)} | {(3, 0)}),
    _pair(_blk(4, 2), _blk(4, 2) - {(3, 1)} | {(4, 0)}),
    _pair({(x, 0) for x in range(5)}, {(x, 0) for x in range(-2, 3)}),
]


def _tiny_cases():
    cases = [*FEASIBLE,
             _pair({(0, 0), (1, 0)}, {(0, 1), (1, 1)}),
             _pair(_blk(3, 1) | {(1, 1), (1, 2)},
                   _blk(3, 1) | {(1, 1), (1, -1)})]
    rng = random.Random(7)
    for _ in range(8):
        cases.append(random_instance(rng.choice((3, 4, 5)), rng))
    return cases


#: Rule sets the exact searches are checked under: the default (reach
#: sides, assists), front reach with assists, sides without assists, the
#: strict reading.
RULE_SETS = [BilleRules(), BilleRules(reach="front"),
             BilleRules(assist=False), STRICT]


@pytest.mark.parametrize("rules", RULE_SETS,
                         ids=["default", "front", "no-assist", "strict"])
def test_astar_equals_plain_search(rules):
    feasible = 0
    for i in _tiny_cases():
        want = plain_search(i, rules, max_states=20_000)
        if want == "limit":
            continue
        got = bille_astar(i, rules=rules, max_states=30_000)
        if want is None:
            assert got.status == Status.INFEASIBLE, i.name
        else:
            feasible += 1
            assert got.status == Status.OPTIMAL and got.cost == want
            assert gait_lower_bound(i, rules) <= want
            v = verify_gait(i, got.start.back, got.start.front,
                            got.primitives, rules)
            assert v.ok and v.gait_makespan == want
            if not rules.assist:
                assert v.counters["assists"] == 0
    assert feasible >= len(FEASIBLE)


def test_astar_weighted_and_rules_equal_plain_search():
    w = BilleRules(weights={"turn_cw": 3, "turn_ccw": 0.5, "pickup": 2,
                            "backward": 2})
    for rules in (w, BilleRules(front_clear=False),
                  BilleRules(front_clear=False, max_neighbours=True),
                  BilleRules(assist_cost=0.5, weights={"pickup": 2}),
                  BilleRules(assist_cost=2, reach="front",
                             max_neighbours=True)):
        for i in FEASIBLE[:4]:
            want = plain_search(i, rules, max_states=30_000)
            assert want != "limit"
            got = bille_astar(i, rules=rules, max_states=30_000)
            if want is None:
                assert got.status == Status.INFEASIBLE
            else:
                assert got.status == Status.OPTIMAL
                assert got.cost == pytest.approx(want)


def test_gait_can_beat_abstract_optimum():
    """Counterexample to "gait makespan ≥ abstract makespan": shifting a
    line by one. The abstract robot must walk to the far end and back (10
    operations); Bill-E walks 3 forward, picks, walks 2 backward and turns
    (the turn moves the gripper 2 cells), then drops: 8 primitives."""
    abstract = bfs_search(LINE6)
    gait = bille_astar(LINE6)
    assert abstract is not None and gait.status == Status.OPTIMAL
    assert gait.cost < abstract[0]
    conv = convert(LINE6, abstract[1])
    assert conv.ok and conv.gait_makespan < abstract[0]


# ------------------------------------------------------------ converter
def fixed_order_search(instance, trips, rules=None):
    """Plain search over (trip index, carrying, b, f) for given trips."""
    rules = rules or BilleRules()
    configs = [frozenset(instance.start)]
    for p, q in trips:
        configs.append((configs[-1] - {p}) | {q})
    p0 = default_pose(instance)
    start = (0, False, p0.back, p0.front)
    best = {start: 0.0}
    heap = [(0.0, 0, start)]
    tick = itertools.count(1)
    done = set()
    while heap:
        g, _, s = heapq.heappop(heap)
        if s in done:
            continue
        done.add(s)
        k, carrying, b, f = s
        if k == len(trips):
            return g
        tiles = configs[k] - {trips[k][0]} if carrying else configs[k]
        h = _sub(f, b)
        cw, ccw = (h[1], -h[0]), (-h[1], h[0])
        nxt = []
        for name, mv in _MOVES.items():
            nb, nf = mv(b, f, h, cw, ccw)
            landing = nf if nb in (b, f) else nb
            if landing in tiles:
                nxt.append((rules.weight(name), (k, carrying, nb, nf)))
        for q in _around(f, h):
            if q != trips[k][1 if carrying else 0]:
                continue
            w = _handle_weight(tiles, b, f, q, h, rules, not carrying,
                               cut=False)
            if w is not None:
                nxt.append((w, (k + carrying, not carrying, b, f)))
        for w, t in nxt:
            if g + w < best.get(t, float("inf")):
                best[t] = g + w
                heapq.heappush(heap, (g + w, next(tick), t))
    return None


def _abstract_schedules():
    rng = random.Random(11)
    out = [(i, bfs_search(i)[1]) for i in FEASIBLE] + [_notch()]
    for _ in range(30):
        i = random_instance(rng.choice((5, 6, 7, 8)), rng, "overlap")
        b = Builder(i.start, i.robot)
        # a naive but valid abstract plan: move misplaced tiles one by one
        # into empty target cells, farthest-from-target leaves first
        ok = True
        for _step in range(3 * i.n):
            tiles = b.tiles
            if tiles == i.target:
                break
            moved = False
            for u in sorted(tiles - i.target):
                if not is_connected(tiles - {u}):
                    continue
                for v in sorted(i.target - tiles):
                    if any(nb in tiles - {u} for nb in
                           ((v[0] + 1, v[1]), (v[0] - 1, v[1]),
                            (v[0], v[1] + 1), (v[0], v[1] - 1))):
                        b.transfer(u, v)
                        moved = True
                        break
                if moved:
                    break
            if not moved:
                ok = False
                break
        if ok and b.tiles == i.target:
            out.append((i, b.schedule()))
    return out


def test_convert_is_exact_and_verifies():
    converted = 0
    for i, sched in _abstract_schedules():
        trips = sched.trips()
        for rules in (*RULE_SETS, BilleRules(front_clear=False,
                                             assist=False),
                      BilleRules(assist_cost=1.5)):
            r = convert(i, sched, rules)
            want = fixed_order_search(i, trips, rules)
            if want is None:
                assert not r.ok and r.trip is not None and r.reason
                assert not rules.assist  # assists: a pose for every trip
                continue
            converted += 1
            assert r.ok, r.reason
            assert r.gait_makespan == want
            v = verify_gait(i, r.start.back, r.start.front, r.primitives,
                            rules)
            assert v.ok and v.gait_makespan == r.gait_makespan
            assert v.counters["pairs"] == len(trips)
            # what is provable (see trip_lower_bound): per trip ≥ pickup +
            # dropoff + max(1, d − 3) locomotion primitives (d = 2: 0
            # with side handling)
            assert v.gait_makespan >= sum(
                trip_lower_bound(manhattan(p, q), rules.side_handling)
                for p, q in trips)
            assert v.gait_makespan >= gait_lower_bound(i, rules)
            assert v.counters["assists"] == sum(
                not isinstance(t, str) and t[0].startswith("assisted")
                for t in r.primitives)
            if not rules.assist:
                assert v.counters["assists"] == 0
    assert converted >= 12


def test_convert_rejects_invalid_abstract_schedule():
    i = LINE6
    bad = Schedule(i.robot, (("pickup", 5, 0),))
    r = convert(i, bad)
    assert not r.ok and r.rule == "abstract_invalid"
    r = convert_trips(i, [((2, 0), (-1, 0))])
    assert not r.ok and r.rule == "abstract_invalid" and r.trip == 0


def test_convert_global_not_greedy():
    """The DP over end poses is never worse than per-trip greedy."""
    compared = 0
    for i, sched in _abstract_schedules()[:12]:
        r = convert(i, sched)
        greedy = _greedy_total(i, sched.trips())
        if r.ok:
            compared += 1
            assert r.gait_makespan <= greedy
    assert compared >= 2


def _greedy_total(i, trips):
    from instances.bille import plan_trip
    tiles = set(i.start)
    sources = {default_pose(i): 0.0}
    total = 0.0
    for p, q in trips:
        plan = plan_trip(tiles, sources, p, q, BilleRules())
        if not plan.ends:
            return float("inf")
        end = min(plan.ends, key=lambda e: (plan.ends[e][0], e))
        total = plan.ends[end][0]
        sources = {end: total}
        tiles.discard(p)
        tiles.add(q)
    return total


# ------------------------------------------------------------ planner
def test_planner_outputs_verify():
    rng = random.Random(3)
    cases = [LINE6] + [random_instance(rng.choice((6, 8, 10, 14)), rng)
                       for _ in range(25)]
    solved = 0
    for i in cases:
        r = bille_plan(i, time_limit=10)
        if r.status != Status.FEASIBLE:
            assert r.status in (Status.FAILED, Status.INFEASIBLE)
            assert r.meta["reason"] and r.primitives is None
            if r.status == Status.INFEASIBLE:
                assert infeasibility_certificate(i) is not None
            continue
        solved += 1
        v = verify_gait(i, r.start.back, r.start.front, r.primitives)
        assert v.ok and v.gait_makespan == r.cost
        assert r.lower_bound <= r.cost
        assert v.counters["pairs"] == len(r.trips)
    assert solved >= 12  # 17 of 26 at the time of writing
    r = bille_plan(LINE6)
    assert r.cost == bille_astar(LINE6).cost  # 8: optimal on the line


def test_every_primitive_is_named():
    assert set(PRIMITIVES) == set(TABLE) | {"pickup", "dropoff"}


@pytest.mark.parametrize("mode", ["greedy", "search"])
def test_planner_vs_exact_on_tiny(mode):
    rules = BilleRules(weights={"turn_cw": 2, "pickup": 0.5})
    for i in FEASIBLE:
        opt = bille_astar(i, rules=rules, max_states=30_000)
        r = bille_plan(i, rules=rules, mode=mode, time_limit=10)
        assert r.status == Status.FEASIBLE, r.meta
        v = verify_gait(i, r.start.back, r.start.front, r.primitives, rules)
        assert v.ok and v.gait_makespan == pytest.approx(r.cost)
        assert opt.status == Status.OPTIMAL
        assert r.lower_bound <= opt.cost + 1e-9 <= r.cost + 1e-9


def test_planner_reports_failure_cleanly():
    # n = 2: Bill-E cannot lift anything (it needs both tiles to stand on)
    i = _pair({(0, 0), (1, 0)}, {(0, 1), (1, 1)})
    r = bille_plan(i)
    assert r.status == Status.INFEASIBLE and r.primitives is None
    assert "first pickup" in r.meta["reason"]
    # L-corner case: passes the certificate, but the planner is stuck
    s = {(0, 0), (1, 0), (2, 0), (2, 1)}
    i = _pair(s, {(-1, 0), (0, 0), (1, 0), (2, 0)})
    assert infeasibility_certificate(i, STRICT) is None
    r = bille_plan(i, rules=STRICT, time_limit=5)
    assert r.status == Status.FAILED and r.primitives is None
    assert "gait_stuck" in r.meta["reason"]
    # side reach lifts the leaf; front reach with assists needs one
    r = bille_plan(i, time_limit=5)
    assert r.status == Status.FEASIBLE and r.counters["assists"] == 0
    r = bille_plan(i, rules=BilleRules(reach="front"), time_limit=5)
    assert r.status == Status.FEASIBLE and r.counters["assists"] >= 1


def test_certificate_is_sound():
    rng = random.Random(5)
    fired = 0
    cases = [*_tiny_cases()] + [random_instance(rng.choice((3, 4, 5, 6)),
                                                rng) for _ in range(25)]
    for i in cases:
        for rules in (BilleRules(), BilleRules(max_neighbours=True)):
            cert = infeasibility_certificate(i, rules)
            if cert is None:
                continue
            fired += 1
            assert plain_search(i, rules, max_states=5_000) in (
                None, "limit")
            assert bille_astar(i, rules=rules).status == Status.INFEASIBLE
    for i in FEASIBLE:
        assert infeasibility_certificate(i) is None
    assert fired >= 5


# ------------------------------------------------------------ planner (2)
#: Gait-feasible n = 7 cases (the exact A* below proves it and gives the
#: optimum) that the session-1 planner (phases 1-4 with nearest pairs and a
#: one-wide bridge) left ``gait_stuck``; found on random_instance shapes.
NEW_SOLVED = [
    Instance(frozenset({(-1, -2), (-1, -1), (0, -2), (0, -1), (0, 0),
                        (1, -1), (1, 0)}),
             frozenset({(-2, -7), (-2, -6), (-2, -5), (-2, -4), (-1, -5),
                        (-1, -4), (0, -5)}), (-1, -1)),
    Instance(frozenset({(-1, 0), (-1, 1), (-1, 2), (0, 0), (0, 1), (0, 2),
                        (1, 2)}),
             frozenset({(-2, -2), (-2, -1), (-1, -2), (-1, -1), (0, -3),
                        (0, -2), (1, -2)}), (-1, 0)),
]


def test_planner_solves_cases_the_old_one_could_not():
    for i in NEW_SOLVED:
        assert infeasibility_certificate(i) is None
        opt = bille_astar(i, max_states=60_000)
        assert opt.status == Status.OPTIMAL  # gait-feasible
        r = bille_plan(i, time_limit=10, restarts=0)  # deterministic run
        assert r.status == Status.FEASIBLE, r.meta
        v = verify_gait(i, r.start.back, r.start.front, r.primitives)
        assert v.ok and v.gait_makespan == r.cost
        assert r.lower_bound <= opt.cost <= r.cost
        assert r.meta["phases"]["ribbon"] >= 1  # the two-wide bridge


def test_planner_success_rate_on_small_random():
    rng = random.Random(11)
    solved = tried = 0
    for _ in range(14):
        i = random_instance(rng.choice((6, 8, 10)), rng)
        r = bille_plan(i, time_limit=2)
        if r.status == Status.INFEASIBLE:
            assert infeasibility_certificate(i) is not None
            continue
        tried += 1
        if r.status == Status.FEASIBLE:
            solved += 1
            v = verify_gait(i, r.start.back, r.start.front, r.primitives)
            assert v.ok and v.gait_makespan == r.cost
            assert v.counters["pairs"] == len(r.trips)
        else:
            assert r.primitives is None and r.meta["reason"]
    # 8 of 11 at the time of writing (session 1's planner: 20 of 59 on a
    # larger sample of this kind, this one 34)
    assert solved >= tried // 2 and solved >= 6


def test_planner_deterministic_per_seed_and_restarts_help():
    rng = random.Random(3)
    cases = [random_instance(rng.choice((8, 10, 12)), rng)
             for _ in range(8)]
    single = multi = 0
    for i in cases:
        a = bille_plan(i, time_limit=5, seed=4)
        b = bille_plan(i, time_limit=5, seed=4)
        assert (a.status, a.cost, a.primitives) == (b.status, b.cost,
                                                    b.primitives)
        assert a.meta.get("attempts") == b.meta.get("attempts")
        one = bille_plan(i, time_limit=5, restarts=0)
        single += one.status == Status.FEASIBLE
        multi += a.status == Status.FEASIBLE
        if one.status == Status.FEASIBLE:  # attempt 0 is the same run
            assert a.cost == one.cost
    assert multi >= single


def test_planner_time_limit_and_stuck_report():
    from pathlib import Path

    from instances.io import read_instances
    path = Path(__file__).resolve().parents[1] / "instances" / "data"
    big = next(i for i in read_instances(str(path / "boxy.jsonl"))
               if 50 <= i.n <= 60)
    r = bille_plan(big, time_limit=0.5)
    assert r.runtime_s < 0.5 + 1.5  # one greedy step / escape at most
    assert r.status in (Status.FEASIBLE, Status.FAILED)
    if r.status == Status.FAILED:
        assert r.primitives is None
        assert r.meta["reason"] == "time_limit" or "stuck" in r.meta
    # a stuck failure says what blocks: the L-corner leaf has no pose
    s = {(0, 0), (1, 0), (2, 0), (2, 1)}
    i = _pair(s, {(-1, 0), (0, 0), (1, 0), (2, 0)})
    r = bille_plan(i, rules=STRICT, time_limit=5)
    assert r.status == Status.FAILED
    assert r.meta["attempts"] >= 2
    mis = r.meta["stuck"]["misplaced"]
    assert sum(mis.values()) == 1 and "ok" not in mis


def test_blockers_and_dead_leaves():
    from heuristics.bille_plan import _dead_leaves, blockers
    line = {(x, 0) for x in range(4)}
    ell = line | {(3, 1)}
    target = frozenset(line | {(4, 0)})
    b = blockers(ell, target, STRICT)
    assert b["misplaced"] == {"no_pose": 1}  # (3, 1): L-corner leaf
    assert b["empty_target"] == {"ok": 1}  # (4, 0): run behind it
    b = blockers(ell, target, BilleRules(assist=False))  # from the side
    assert b["misplaced"] == {"ok": 1}
    assert _dead_leaves(ell, target, ((3, 1),)) == 1
    straight = line | {(3, 1), (3, 2)}
    assert _dead_leaves(straight, frozenset(line), ((3, 2),)) == 0
    # front_clear: the tile right of (4, 0) blocks the approach along x
    t2 = frozenset(line | {(4, 0), (5, 0)})
    b = blockers(line | {(5, 0), (5, 1), (4, 1)}, t2, STRICT)
    assert b["empty_target"].get("front_clear", 0) == 1


def test_pose_costs_equal_pose_distances():
    from heuristics.bille_plan import pose_costs
    from instances.bille import pose_distances
    rng = random.Random(2)
    for _ in range(20):
        i = random_instance(rng.choice((5, 9, 15)), rng)
        p0 = default_pose(i)
        for rules in (BilleRules(), BilleRules(weights={"forward": 0.5,
                                                         "turn_cw": 3})):
            d, par = pose_distances(i.start, {p0: 0.0}, rules)
            assert pose_costs(i.start, {p0: 0.0}, rules) == d
            for pose, edge in par.items():  # every edge is a locomote step
                if edge is None:
                    assert pose == p0
                    continue
                prev, prim = edge
                new, land = locomote(Pose(*prev), prim)
                assert new == pose and land in i.start
                assert d[pose] == pytest.approx(d[prev] + rules.weight(prim))


# ------------------------------------------------------------ assist, reach
def test_named_cells_reach_and_assists_in_the_verifier():
    # pose (0,0) -> (1,0): front cell (2,0), side cells (1,1), (1,-1)
    i = inst(L_SHAPE, L_SHAPE - {(2, 0)} | {(1, 1)})
    side = [("pickup", (2, 0)), ("dropoff", (1, 1))]
    v = run(i, side)  # default reach = sides
    assert v.ok and v.assists == 0 and v.gait_makespan == 2
    assert run(inst(L_SHAPE), ["pickup", ("dropoff", (2, 0))]).ok  # = bare
    v = run(i, side, BilleRules(reach="front"))
    assert not v.ok and v.index == 1 and "out of reach" in v.reason
    helped = [("assisted_pickup", (2, 0)), ("assisted_dropoff", (1, -1))]
    i = inst(L_SHAPE, L_SHAPE - {(2, 0)} | {(1, -1)})
    v = run(i, helped)
    assert v.ok and v.assists == 2 and v.counters["assists"] == 2
    assert v.gait_makespan == 20 and v.counters["primitives"] == 2
    assert v.assisted == [(0, "assisted_pickup", (2, 0)),
                          (1, "assisted_dropoff", (1, -1))]
    assert run(i, helped, BilleRules(assist_cost=3)).gait_makespan == 6
    v = run(i, helped, BilleRules(assist=False))
    assert not v.ok and v.index == 0 and "--no-assist" in v.reason
    for prims, index, phrase in [
            ([("assisted_pickup", (0, 0))], 0, "out of reach"),  # back foot
            ([("assisted_pickup", (3, 0))], 0, "out of reach"),
            (["assisted_pickup"], 0, "must name its cell"),
            ([("forward", (2, 0))], 0, "only pickups and dropoffs"),
            ([("pickup", (2.5, 0))], 0, "integer"),
            (["pickup", ("assisted_pickup", (1, 1))], 1, "while carrying"),
            ([("assisted_pickup", (1, 1))], 0, "empty cell"),
            ([("assisted_dropoff", (1, 1))], 0, "while not carrying")]:
        v = run(i, prims)
        assert not v.ok and v.index == index and phrase in v.reason, (
            prims, v.reason)


def test_assisted_ignores_front_clear_and_max_neighbours_only():
    strip = {(x, y) for x in range(4) for y in range(2)}
    i = inst(strip)  # (2,0) has a tile in front at (3,0): front_clear
    bare = run(i, ["pickup", "dropoff"])
    assert not bare.ok and "front_clear" in bare.reason
    helped = [("assisted_pickup", (2, 0)), ("assisted_dropoff", (2, 0))]
    strict = BilleRules(max_neighbours=True)
    for rules in (BilleRules(), strict, BilleRules(reach="front")):
        v = run(i, helped, rules)
        assert v.ok and v.assists == 2 and v.hard_locations == 0
    # connectivity still holds for assisted pickups
    line = inst({(0, 0), (1, 0), (2, 0), (3, 0)})
    v = run(line, [("assisted_pickup", (2, 0))])
    assert not v.ok and v.index == 0 and "cut tile" in v.reason


def test_json_named_primitives_roundtrip():
    prims = ["forward", ("pickup", (2, 1)), ("assisted_dropoff", (0, -1)),
             "pickup", "dropoff"]
    d = to_dict(Pose((0, 0), (1, 0)), prims)
    assert d["primitives"][1] == ["pickup", [2, 1]]
    assert d["primitives"][2] == ["assisted_dropoff", [0, -1]]
    import json
    assert from_dict(json.loads(json.dumps(d))) == (Pose((0, 0), (1, 0)),
                                                    prims)
    for bad in (["assisted_pickup"], [["forward", [1, 0]]],
                [["pickup", [1]]], [["pickup", [1, 0], 3]], [7]):
        with pytest.raises(InstanceError):
            from_dict({"back": [0, 0], "front": [1, 0], "primitives": bad})


def test_conversion_with_assists_never_lacks_a_pose():
    """Front reach and no helper tiles: most trips have no front pose, yet
    with assists every abstract schedule converts (and without, the
    failures say which trip and rule)."""
    fa = BilleRules(reach="front")
    n_assisted = failed_strict = 0
    for i, sched in _abstract_schedules():
        r = convert(i, sched, fa)
        assert r.ok, r.reason
        v = verify_gait(i, r.start.back, r.start.front, r.primitives, fa)
        assert v.ok and v.assists == r.counters["assists"]
        n_assisted += v.assists
        # assists only where they pay: never more than one per handling
        assert v.assists <= 2 * len(sched.trips())
        s = convert(i, sched, STRICT)
        if not s.ok:
            failed_strict += 1
            assert s.trip is not None and s.rule and s.reason
        else:
            assert s.gait_makespan >= r.gait_makespan
    assert n_assisted > 0 and failed_strict > 0


def test_gait_bound_below_exact_optimum_on_random_small():
    """Hundreds of random tiny instances: the gait bound never exceeds the
    exact gait A* optimum, with and without assists."""
    rng = random.Random(21)
    checked = 0
    weighted = BilleRules(assist_cost=2, weights={"forward": 0.5})
    for k in range(80):  # every state of optimal paths: the test below
        i = random_instance(rng.choice((3, 4, 4, 5)), rng,
                            "overlap" if k % 3 else "any")
        for rules in (BilleRules(), STRICT, weighted)[:2 + (k % 5 == 0)]:
            g = bille_astar(i, rules=rules, max_states=3000)
            if g.status == Status.OPTIMAL:
                checked += 1
                assert gait_lower_bound(i, rules) <= g.cost + 1e-9
    assert checked >= 60


def test_gait_bound_reduces_to_chain_bound():
    from lower_bounds.gait import GaitBound
    gb = GaitBound(frozenset(), STRICT)
    side = GaitBound(frozenset(), BilleRules())
    for d in range(40):
        assert gb.chain(d) == chain_bound(d)
        assert side.chain(d) == chain_bound(d, True)
        assert chain_bound(d, True) <= chain_bound(d)
        for m2 in ((1, 0), (3, 2), (-5, 4)):
            t = (d, 1)
            assert gb.carry(m2, t) == carry_bound(m2, t)
            assert side.carry(m2, t) == carry_bound(m2, t, True)
    # d = 2 next to the front foot: pickup and dropoff, no step
    assert trip_lower_bound(2, True) == 2 and trip_lower_bound(2) == 3
    # relays cost ≥ ¾ per cell (2k + max(⌈(d−2k)/2⌉, d−3k) ≥ 3d/4), more
    # than the old side chain 2k + max(0, d − 3k) (a stepless trip of 3)
    old = [min([side.trip(d)] + [2 * k + max(0, d - 3 * k)
                                 for k in range(2, d + 1)])
           for d in range(40)]
    assert all(side.chain(d) >= 0.75 * d for d in range(4, 40))
    assert all(side.chain(d) >= old[d] for d in range(1, 40))
    assert sum(side.chain(d) > old[d] for d in range(40)) >= 20


@pytest.mark.parametrize("alg", ["ch2c", "glc", "mwpm"])
def test_solve_bille_replays_under_its_rules(alg):
    """Every gait schedule of ``solve_bille`` (converted, or the glc
    planner/fallback) replays under the rules it was made with; the
    reported assists equal the verifier's; without assists none appears;
    with assists every abstract schedule converts."""
    from solvers.bille_solve import solve_bille
    from solvers.registry import solve
    rng = random.Random(8)
    cases = [random_instance(rng.choice((8, 11, 14)), rng) for _ in range(4)]
    done = 0
    for i in cases:
        abstract_ok = solve(i, alg, time_limit=5).schedule is not None
        for rules in RULE_SETS[:3]:
            res = solve_bille(i, alg, rules=rules, time_limit=3)
            if res.schedule is None:
                assert res.meta["reason"]
                assert not (rules.assist and abstract_ok and alg != "glc")
                continue
            blk = from_dict(res.meta["bille"])
            v = verify_gait(i, blk[0].back, blk[0].front, blk[1], rules)
            assert v.ok, v.reason
            assert res.meta["gait"]["assists"] == v.assists
            assert res.cost == v.gait_makespan
            assert res.lower_bound <= res.cost
            done += 1
            if not rules.assist:
                assert v.assists == 0 and not any(
                    not isinstance(t, str) and t[0].startswith("assisted")
                    for t in blk[1])
    assert done >= 4


def test_study_rows_table_resume_and_figure(tmp_path):
    """The reproduction's Bill-E study: one row per (setting, algorithm),
    solved rows carry the replayed counts (none assisted without
    assists), the table counts them, a second run reuses the file, and
    the figure and summary section are written."""
    from experiments import study_bille as sb
    rng = random.Random(3)
    sets = {"a": [random_instance(7, rng), random_instance(9, rng)],
            "b": [random_instance(8, rng, "overlap")]}
    section = sb.reproduce_bille(sets, tmp_path, per_set=2,
                                 planner_budget=1.5)
    rows = sb.read_rows(tmp_path / "bille.jsonl")
    assert len(rows) == 3 * len(sb.SETTINGS) * len(sb.ALGORITHMS)
    for r in rows:
        if r["ok"]:
            assert r["gait"] >= r["bound"] > 0
            assert r["gait"] == pytest.approx(r["primitives"]
                                              + 9 * r["assists"])
            if r["setting"] == "no-assist":
                assert r["assists"] == 0
        else:
            assert r["why"]
    assert sum(r["ok"] for r in rows if r["setting"] == "default") >= 9
    tab = {(t["setting"], t["alg"]): t for t in sb.table(rows)}
    assert tab["default", "planner"]["solved"] == sum(
        r["ok"] for r in rows if r["setting"] == "default"
        and r["alg"] == "planner")
    assert (tmp_path / "bille_assists.png").stat().st_size > 1000
    assert "gait planner" in section and "| no-assist | CH2C |" in section
    size = (tmp_path / "bille.jsonl").stat().st_size
    again = sb.study(sets, tmp_path / "bille.jsonl")
    assert (tmp_path / "bille.jsonl").stat().st_size == size
    assert sorted(map(sb._key, again)) == sorted(map(sb._key, rows))


def test_gait_bound_admissible_at_every_state_of_optimal_paths():
    """The strengthened gait bound (side-handled relays move ≤ 2 cells
    without a step) never exceeds the exact optimum: at the root against
    the independent plain search, and at every state along exact A*'s
    optimal path (whose cost equals the plain search's) against the cost
    still to go, with and without assists and under front reach."""
    from lower_bounds.gait import GaitBound
    rng = random.Random(33)
    roots = states = 0
    rule_sets = (BilleRules(), BilleRules(assist=False),
                 BilleRules(reach="front"), STRICT)
    for k in range(40):
        i = random_instance(rng.choice((3, 4, 4, 5)), rng,
                            "overlap" if k % 2 else "any")
        for rules in rule_sets[:2 + (k % 3 == 0) * 2]:
            want = plain_search(i, rules, max_states=2500)
            if want in (None, "limit"):
                continue
            gb = GaitBound(frozenset(i.target), rules)
            root = gb(frozenset(i.start), default_pose(i), False)
            assert root <= want + 1e-9
            roots += 1
            g = bille_astar(i, rules=rules, max_states=20_000)
            assert g.status == Status.OPTIMAL and g.cost == want
            tiles, pose, carrying, spent = set(i.start), g.start, False, 0.0
            for prim in g.primitives:
                assert gb(frozenset(tiles), pose, carrying) <= (
                    want - spent + 1e-9)
                states += 1
                name = prim if isinstance(prim, str) else prim[0]
                if name in LOCOMOTION:
                    pose = locomote(pose, name)[0]
                else:
                    q = pose.target if isinstance(prim, str) else prim[1]
                    (tiles.discard if not carrying else tiles.add)(q)
                    carrying = not carrying
                spent += rules.weight(name)
            assert tiles == set(i.target) and spent == want
    assert roots >= 40 and states >= 500


def test_convert_stops_at_its_deadline():
    """A conversion past its deadline fails as ``time_limit`` (the glc
    fallback of ``solve --robot bille`` relies on it to hold its budget);
    with time left it is unchanged."""
    import time
    b = Builder(LINE6.start, LINE6.robot)
    b.transfer((5, 0), (-1, 0))
    sched = b.schedule()
    late = convert(LINE6, sched, BilleRules(), deadline=time.perf_counter())
    assert not late.ok and late.rule == "time_limit" and late.trip == 0
    ok = convert(LINE6, sched, BilleRules(),
                 deadline=time.perf_counter() + 60)
    assert ok.ok and ok.gait_makespan == convert(LINE6, sched).gait_makespan


def test_gait_aware_ch2c_verifies_and_never_loses_to_converted_ch2c():
    """The gait-aware CH2C prototype: every result replays under its rules
    (without assists none appears), it is never worse than converted CH2C
    (the default variant is one of its candidates), and its hand-over to
    the gait planner solves cases whose conversion fails without assists;
    ``solve_bille(..., gait_aware=True)`` returns it."""
    from heuristics.bille_ch2c import VARIANTS, bille_ch2c
    from solvers.bille_solve import solve_bille
    from solvers.registry import solve
    rng = random.Random(12)
    rescued = checked = 0
    for k in range(5):
        i = random_instance(rng.choice((8, 10, 12)), rng,
                            "overlap" if k % 2 else "any")
        sched = solve(i, "ch2c").schedule
        for rules in (BilleRules(), BilleRules(assist=False), STRICT):
            g = bille_ch2c(i, rules=rules, time_limit=2,
                           variants=VARIANTS[:3])
            conv = convert(i, sched, rules)
            if g.status != Status.FEASIBLE:
                assert g.meta["reason"] and not conv.ok
                continue
            checked += 1
            v = verify_gait(i, g.start.back, g.start.front, g.primitives,
                            rules)
            assert v.ok and v.gait_makespan == g.cost
            assert g.lower_bound <= g.cost
            if not rules.assist:
                assert v.assists == 0
            if conv.ok:
                assert g.cost <= conv.gait_makespan
            else:
                rescued += g.meta["handover"] is not None
    assert checked >= 10 and rescued >= 1
    res = solve_bille(i, "ch2c", rules=BilleRules(), time_limit=2,
                      gait_aware=True)
    assert res.meta["planner"] == "bille_ch2c" and res.schedule is not None
    blk = from_dict(res.meta["bille"])
    assert verify_gait(i, blk[0].back, blk[0].front, blk[1]).ok
