"""Tests for lower_bounds.marginal: the bound is ≤ the exact optimum (A*)
at the start and at every few states along an A*-optimal schedule, for
the unit and for weighted models; ≤ the brute-force cost-to-go at random
states; the compiled kernel equals the plain reference; it is > 0 where
it must be, tight on some instances and strictly above
the other registered bounds on most separated ones (so the tests can fail both
ways)."""

from __future__ import annotations

import random

import pytest

try:  # run as the ``tests`` package or with tests/ on sys.path
    from tests import brute
    from tests.shapes import random_instance, special_instances
except ImportError:
    import brute
    from shapes import random_instance, special_instances

from instances import CostModel, Instance
from instances.schedule import DROPOFF, MOVE, PICKUP
from lower_bounds import BOUNDS, State
from lower_bounds.marginal import (
    MAX_TILES,
    marginal_bound,
    marginal_optimum,
    marginal_py,
)
from solvers.registry import solve

KINDS = ("separated", "bisectors", "overlap")
WEIGHTED = {
    "lambda=0.5": CostModel.lam(0.5),
    "pickup=3": CostModel.expensive_pickup(3),
    "arbitrary": CostModel(move_empty=0.7, move_loaded=1.6, pickup=0.3,
                           dropoff=2.2),
    "cheap-loaded": CostModel(move_empty=1.3, move_loaded=0.4, pickup=0.9,
                              dropoff=0.2),
}
EPS = 1e-9


def best_other(instance: Instance, skip: tuple[str, ...] = ()) -> float:
    """The maximum of the other registered bounds (less ``skip``)."""
    return max(f(instance, None, None) or 0.0
               for name, f in BOUNDS.items()
               if name != "marginal" and name not in skip)


def sample(count: int, seed: int, nmin: int, nmax: int) -> list[Instance]:
    rng = random.Random(seed)
    return [random_instance(rng.randint(nmin, nmax), rng, KINDS[i % 3])
            for i in range(count)]


def weight(op, carrying: bool, cost: CostModel) -> float:
    if op.kind == MOVE:
        return cost.move_loaded if carrying else cost.move_empty
    return cost.pickup if op.kind == PICKUP else cost.dropoff


def schedule_states(instance: Instance, result, cost: CostModel
                    ) -> list[tuple[State, float]]:
    """``(state, cost so far)`` after every operation of the schedule."""
    tiles = set(instance.start)
    r = instance.robot
    k = False
    so_far = 0.0
    out = [(State(frozenset(tiles), r, k), 0.0)]
    for op in result.schedule.operations:
        so_far += weight(op, k, cost)
        c = (op.x, op.y)
        if op.kind == MOVE:
            r = c
        elif op.kind == PICKUP:
            tiles.remove(c)
            k = True
        else:
            assert op.kind == DROPOFF
            tiles.add(c)
            k = False
        out.append((State(frozenset(tiles), r, k), so_far))
    return out


def check_along_optimal(instance: Instance, cost: CostModel | None,
                        stride: int = 3) -> int:
    """Bound ≤ OPT − cost so far at every ``stride``-th state of an
    A*-optimal schedule (status optimal required); returns the count."""
    c = cost or CostModel.unit()
    res = solve(instance, "astar", cost=c, time_limit=60)
    assert res.status.value == "optimal", (instance.name, res.status)
    opt = res.cost
    states = schedule_states(instance, res, c)
    assert states[-1][0].is_goal(instance)
    assert abs(states[-1][1] - opt) < 1e-6
    k = 0
    for i, (s, so_far) in enumerate(states):
        if i % stride and i != 1:
            continue
        v = marginal_bound(instance, s, cost)
        assert v is not None
        assert v <= opt - so_far + EPS, (instance.to_dict(), s, v,
                                         opt - so_far)
        k += 1
    return k


def test_below_optimum_unit_along_astar_schedules():
    """≥ 300 random instances n = 2..6 of every kind plus the special
    instances that fit: bound ≤ OPT at the start and along the schedule."""
    insts = sample(306, 21, 2, 6)
    insts += [i for i in special_instances() if i.n <= 7]
    checks = sum(check_along_optimal(inst, None, 2) for inst in insts)
    assert len(insts) >= 300
    assert checks > 3000


@pytest.mark.parametrize("name", list(WEIGHTED))
def test_below_optimum_weighted_along_astar_schedules(name):
    cost = WEIGHTED[name]
    # the λ-model has free pickups: no useful heuristic, smaller instances
    nmax = 4 if name.startswith("lambda") else 5
    insts = sample(20 if nmax == 4 else 30, 22 + len(name), 2, nmax)
    checks = sum(check_along_optimal(inst, cost, 2) for inst in insts)
    assert checks > 100


def test_below_brute_cost_to_go_at_random_states():
    """Off the optimal paths too: random states of the brute-force
    cost-to-go table (an upper estimate of the true cost-to-go, so a
    failure is a real violation), unit and weighted, carrying included."""
    rng = random.Random(23)
    checks = carrying = 0
    models = [None, *WEIGHTED.values()]
    for j, inst in enumerate(sample(40, 24, 2, 4)):
        cost = models[j % len(models)]
        table = brute.CostToGo(inst, cost=cost, extra=3)
        for s, v in table.sample(rng, 12):
            b = marginal_bound(inst, s, cost)
            assert b <= v + EPS, (inst.to_dict(), s, b, v)
            checks += 1
            carrying += s.carrying
    assert checks > 400 and carrying > 40


def test_kernel_equals_reference():
    """The compiled search (with the moment heuristic at pops) and the
    plain reference (marginal heuristic only) give the same value on small
    states, unit and weighted, whenever both finish."""
    rng = random.Random(25)
    n = 0
    for j, inst in enumerate(sample(24, 26, 2, 4)):
        cost = [CostModel.unit(), *WEIGHTED.values()][j % 5]
        table = brute.CostToGo(inst, cost=cost, extra=2)
        states = [State.initial(inst), *(s for s, _ in table.sample(rng, 3))]
        for s in states:
            a = marginal_py(s.tiles, s.robot, s.carrying, inst.target, cost,
                            budget=20_000)
            b = marginal_optimum(s.tiles, s.robot, s.carrying, inst.target,
                                 cost, budget=20_000)
            if a[1] and b[1]:
                assert a[0] == pytest.approx(b[0]), (inst.to_dict(), s, cost)
                n += 1
            elif a[1] or b[1]:   # a budget-stopped value is ≤ the exact one
                ex, cut = (a, b) if a[1] else (b, a)
                assert cut[0] <= ex[0] + EPS
    # a tiny budget: both stop early, and the frontier value is ≤ exact
    inst = sample(1, 27, 6, 6)[0]
    s = State.initial(inst)
    full = marginal_optimum(s.tiles, s.robot, False, inst.target,
                            CostModel.unit())
    cut = marginal_optimum(s.tiles, s.robot, False, inst.target,
                           CostModel.unit(), budget=50)
    assert not cut[1] and cut[0] <= full[0] + EPS
    assert n > 50


def test_positive_where_it_must_be_and_zero_at_goal():
    """Not carrying with different marginals, the abstract goal is not
    reached: the bound is ≥ the earth-mover distance > 0 (unit); carrying,
    a dropoff is still due. At the goal it is 0."""
    rng = random.Random(28)
    for inst in sample(60, 29, 2, 6):
        rows = sorted(c[1] for c in inst.start) != sorted(
            c[1] for c in inst.target)
        cols = sorted(c[0] for c in inst.start) != sorted(
            c[0] for c in inst.target)
        v = marginal_bound(inst)
        if rows or cols:
            assert v >= 1
        goal = State(inst.target, rng.choice(sorted(inst.target)), False)
        assert marginal_bound(inst, goal) == 0
        for cost in WEIGHTED.values():
            assert marginal_bound(inst, goal, cost) == 0
    # carrying: one tile lifted from a 3-line, target = the line itself
    line = frozenset({(0, 0), (0, 1), (0, 2)})
    inst = Instance(line, line, (0, 1), name="line")
    s = State(frozenset({(0, 0), (0, 1)}), (0, 1), True)
    assert marginal_bound(inst, s) >= 1


def test_same_marginals_give_zero():
    """The documented blind spot: S and Z tetrominoes have equal row and
    column counts, so the relaxation is at its goal (value 0) although
    the optimum is positive."""
    s = frozenset({(1, 0), (2, 0), (0, 1), (1, 1)})
    z = frozenset({(0, 0), (1, 0), (1, 1), (2, 1)})
    inst = Instance(s, z, (1, 0), name="s-to-z")
    assert marginal_bound(inst) == 0
    assert brute.optimum(inst) > 0


def test_tight_somewhere_and_stronger_than_best_on_separated():
    """Equal to OPT on some instances (an upward error would show), and
    strictly above every other registered bound but ``flow_lp`` on most
    separated and two-bisector instances n = 5..6 (and above ``flow_lp``
    too somewhere: 1 of these 24 since flow_lp's standing walk cuts, 3
    before)."""
    tight = better = above_all = total = 0
    for inst in sample(36, 30, 5, 6):
        if inst.name.startswith("rand-overlap"):
            continue
        res = solve(inst, "astar", time_limit=60, root_bounds=False)
        assert res.status.value == "optimal"
        v = marginal_bound(inst)
        assert v <= res.cost + EPS
        tight += abs(v - res.cost) < EPS
        better += v > best_other(inst, ("flow_lp",)) + EPS
        above_all += v > best_other(inst) + EPS
        total += 1
    assert tight >= 2
    assert better >= (2 * total) // 3, (better, total)
    assert above_all >= 1, (above_all, total)


def test_shapes_from_the_moment_docstring():
    """A two-wide band moved one row costs 3w − 1 = its optimum (1.5× the
    matching, minus the last walk): the bound attains it; so it does on
    the vertical 3-tile caterpillar, which crawls near its matching."""
    for w in (2, 3):
        s = frozenset((x, y) for x in range(w) for y in (0, 1))
        t = frozenset((x, y) for x in range(w) for y in (-1, 0))
        inst = Instance(s, t, (0, 0), name=f"band-{w}")
        assert marginal_bound(inst) == brute.optimum(inst) == 3 * w - 1
    cat = next(i for i in special_instances() if i.name == "caterpillar")
    assert marginal_bound(cat) == brute.optimum(cat)


def test_declines_large_inputs():
    n = MAX_TILES + 1
    s = frozenset((x, 0) for x in range(n))
    t = frozenset((x, -3) for x in range(n))
    assert marginal_bound(Instance(s, t, (0, 0), name="big")) is None
