"""Tests for lower_bounds: every bound ≤ a brute-force optimum (at the
start and at mid-schedule states, unit and weighted), consistency along
edges, the closed forms of the trip metric, Held–Karp, and the seed's TSP
baseline (which is *not* a bound)."""

from __future__ import annotations

import heapq
import itertools
import random

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

try:  # run as the ``tests`` package or with tests/ on sys.path
    from tests import brute
    from tests.shapes import random_instance, special_instances
except ImportError:
    import brute
    from shapes import random_instance, special_instances

from instances import CostModel, Instance, manhattan
from lower_bounds import (
    BOUNDS,
    State,
    all_bounds,
    best_lower_bound,
    carried_cost,
    count_far_bound,
    l1_matching_bound,
    moment_bound,
    trip_cost,
    trip_matching_bound,
    tsp_nbhd_bound,
    tsp_paper,
)
from lower_bounds.tsp_nbhd import (
    held_karp_path,
    mst_path_bound,
    subset_path_bound,
)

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
#: Bounds checked at every third state only (they take ~30 ms a call).
SLOW = ("flow_lp",)


def sample(count: int, seed: int, nmin: int = 2, nmax: int = 5
           ) -> list[Instance]:
    rng = random.Random(seed)
    return [random_instance(rng.randint(nmin, nmax), rng, KINDS[i % 3])
            for i in range(count)]


def caterpillar() -> Instance:
    return next(i for i in special_instances() if i.name == "caterpillar")


def random_walk(instance: Instance, steps: int, rng: random.Random,
                cost: CostModel | None = None
                ) -> list[tuple[State, float, State]]:
    """Edges (s, w, s') of a random legal walk from the start."""
    s = State.initial(instance)
    out = []
    for _ in range(steps):
        succ = brute.successors(s, cost)
        w, t = rng.choice(succ)
        out.append((s, w, t))
        s = t
    return out


def check_below(instance: Instance, table: brute.CostToGo,
                states: list[State], cost: CostModel | None) -> int:
    """Assert every bound ≤ the brute cost-to-go at each state; returns
    the number of comparisons."""
    k = 0
    for j, s in enumerate(states):
        opt = table.get(s)
        if opt is None:
            continue
        for name, f in BOUNDS.items():
            if name in SLOW and j % 24:
                continue  # the LP at the start and every 24th state (test
                # time; its own tests below check it at every state)
            v = f(instance, s, cost)
            if v is None:
                continue
            assert v <= opt + EPS, (name, v, opt, instance.to_dict(), s)
            k += 1
    return k


# ---------------------------------------------------------------- metric
def brute_closure(cost: CostModel | None, radius: int = 9) -> dict:
    """Dijkstra over offsets in a window: cheapest relay chain of trips
    costing pickup + dropoff + loaded·max(d − 2, [d = 1])."""
    p = 2.0 if cost is None else cost.pickup + cost.dropoff
    lo = 1.0 if cost is None else cost.move_loaded
    cells = [(x, y) for x in range(-radius, radius + 1)
             for y in range(-radius, radius + 1)]
    dist = {(0, 0): 0.0}
    heap = [(0.0, (0, 0))]
    while heap:
        d, c = heapq.heappop(heap)
        if d > dist[c]:
            continue
        for q in cells:
            dd = manhattan(c, q)
            if dd == 0:
                continue
            nd = d + p + lo * max(dd - 2, 1 if dd == 1 else 0)
            if nd < dist.get(q, float("inf")) - EPS:
                dist[q] = nd
                heapq.heappush(heap, (nd, q))
    return dist


@pytest.mark.parametrize("cost", [None, *WEIGHTED.values()],
                         ids=["unit", *WEIGHTED])
def test_closure_formula_matches_relay_dijkstra(cost):
    dist = brute_closure(cost)
    for (x, y), v in dist.items():
        if abs(x) + abs(y) <= 8:  # well inside the window
            assert trip_cost((0, 0), (x, y), cost) == pytest.approx(v)


def test_unit_trip_metric_values():
    assert trip_cost((0, 0), (0, 0)) == 0
    assert trip_cost((0, 0), (1, 0)) == 3
    assert trip_cost((0, 0), (1, 1)) == 2
    assert trip_cost((0, 0), (3, 4)) == 7
    # λ-model: 2-cell relays are free, only odd displacements cost.
    lam = CostModel.lam(0.5)
    assert trip_cost((0, 0), (4, 2), lam) == 0
    assert trip_cost((0, 0), (4, 3), lam) == 1


@pytest.mark.parametrize("cost", [None, *WEIGHTED.values()],
                         ids=["unit", *WEIGHTED])
def test_carried_cost_is_min_over_first_drop(cost):
    """carried_cost(R) = min over drop cells q ≠ r of dropoff + loaded·
    (|r − q| − 1) + c*(q, t), checked by enumeration."""
    wd = 1.0 if cost is None else cost.dropoff
    lo = 1.0 if cost is None else cost.move_loaded
    r = (0, 0)
    window = [(x, y) for x in range(-8, 9) for y in range(-8, 9)
              if (x, y) != r]
    for t in [(0, 0), (1, 0), (1, 1), (2, 1), (3, 0), (2, 3), (4, 1)]:
        best = min(wd + lo * (manhattan(r, q) - 1) + trip_cost(q, t, cost)
                   for q in window)
        assert float(carried_cost(manhattan(r, t), cost)) == \
            pytest.approx(best)


def test_closure_is_a_metric_on_small_grid():
    pts = [(x, y) for x in range(-3, 4) for y in range(-3, 4)]
    for cost in [None, *WEIGHTED.values()]:
        for a, b, c in itertools.product(pts[::5], pts[::3], pts[::4]):
            assert trip_cost(a, c, cost) <= (
                trip_cost(a, b, cost) + trip_cost(b, c, cost) + EPS)


# ---------------------------------------------------------------- bounds
def test_api_shape_and_goal_state():
    inst = sample(1, 3, 4, 4)[0]
    vals = all_bounds(inst)
    assert set(vals) == set(BOUNDS)
    assert best_lower_bound(inst) == max(vals.values())
    assert "tsp_paper" not in BOUNDS
    goal = State(inst.target, next(iter(inst.target)), False)
    for cost in [None, *WEIGHTED.values()]:
        assert all(v == 0 for v in all_bounds(inst, goal, cost).values())
    assert State.initial(inst) == State(inst.start, inst.robot, False)


def test_bounds_below_optimum_unit():
    """~200 random instances n = 2..5: all bounds ≤ OPT at the start, at
    states along an optimal path, along random walks, and at random states
    of the cost-to-go table. (Every bound at the start, the first state
    checked, so also their maximum, ``best_lower_bound``.)"""
    rng = random.Random(11)
    insts = sample(195, 1) + [i for i in special_instances()
                              if i.n <= 5]
    checks = 0
    for inst in insts:
        table = brute.CostToGo(inst, extra=3)
        s0 = State.initial(inst)
        path = table.path()
        assert path[0] == s0 and path[-1].is_goal(inst)
        states = path[1:-1:2]
        states += [t for _, _, t in random_walk(inst, 12, rng)][::3]
        states += [s for s, _ in table.sample(rng, 6)]
        checks += check_below(inst, table, [s0, *states], None)
    assert checks > 5000


def test_bounds_below_optimum_weighted():
    rng = random.Random(12)
    insts = sample(48, 2, 2, 5)
    checks = 0
    for k, inst in enumerate(insts):
        name = list(WEIGHTED)[k % len(WEIGHTED)]
        cost = WEIGHTED[name]
        table = brute.CostToGo(inst, cost=cost, extra=2)
        states = [State.initial(inst)]
        states += [t for _, _, t in random_walk(inst, 10, rng, cost)][::2]
        states += table.path()[1:-1:2]
        states += [s for s, _ in table.sample(rng, 10)]
        checks += check_below(inst, table, states, cost)
    assert checks > 1500


def test_bounds_are_tight_somewhere():
    """The test above can fail: on these instances the best bound equals
    the optimum (so an off-by-one upward would be caught)."""
    tight = 0
    for inst in sample(40, 5, 2, 4):
        opt = brute.optimum(inst)
        lb = best_lower_bound(inst)
        assert lb <= opt
        tight += lb == opt
    assert tight >= 5


@pytest.mark.parametrize("cost", [None, *WEIGHTED.values()],
                         ids=["unit", *WEIGHTED])
def test_consistency_along_edges(cost):
    """h(s) ≤ w(s → s') + h(s') for trip_matching and count_far, and the
    symmetric |h(s) − h(s')| ≤ 1 for the unit model."""
    rng = random.Random(13)
    n_edges = 0
    for inst in sample(25, 4, 2, 6):
        for s, _w, _t in random_walk(inst, 25, rng):
            for w, t in brute.successors(s, cost):
                for f in (trip_matching_bound, count_far_bound):
                    hs, ht = f(inst, s, cost), f(inst, t, cost)
                    assert hs <= w + ht + EPS, (f.__name__, s, t)
                    if cost is None:
                        assert abs(hs - ht) <= 1 + EPS
                    n_edges += 1
    assert n_edges > 1000


def test_carrying_state_extra_source():
    """While carrying, the carried tile's cost to t is |r − t|₁ (unit)."""
    inst = Instance(frozenset({(0, 0), (1, 0)}), frozenset({(0, 3), (0, 4)}),
                    (0, 0))
    s = State(frozenset({(0, 0)}), (0, 0), True)  # carrying (1, 0)'s tile
    # Out = {(0,0)}, In = {(0,3),(0,4)}; rows: (0,0) and the carried tile.
    assert trip_matching_bound(inst, s) == 3 + 4
    assert brute.optimum(inst, s) >= 7


def test_l1_matching_equals_profile_formula_when_separated():
    """ALGORITHMS.md §2.9: with ymin(S) > ymax(T) the L1 matching is
    y(S) − y(T) + Σ_k |P_S(k) − P_T(k)|."""
    seen = 0
    for inst in sample(60, 6, 3, 12):
        s, t = inst.start, inst.target
        if min(c[1] for c in s) <= max(c[1] for c in t):
            continue
        xs = range(min(c[0] for c in s | t), max(c[0] for c in s | t) + 1)
        prof = sum(abs(sum(c[0] <= k for c in s) - sum(c[0] <= k for c in t))
                   for k in xs)
        formula = sum(c[1] for c in s) - sum(c[1] for c in t) + prof
        assert l1_matching_bound(inst) == formula
        seen += 1
    assert seen >= 10


def test_matching_matches_full_assignment():
    """Fixing S∩T (matching Out → In only) equals the full S → T matching
    under the metric c*, for the unit and weighted models."""
    for inst in sample(60, 7, 3, 8):
        s = sorted(inst.start)
        t = sorted(inst.target)
        for cost in [None, *WEIGHTED.values()]:
            m = np.array([[trip_cost(a, b, cost) for b in t] for a in s])
            r, c = linear_sum_assignment(m)
            assert trip_matching_bound(inst, None, cost) == pytest.approx(
                m[r, c].sum())


def test_l1_scaling_under_weights():
    inst = caterpillar()
    assert l1_matching_bound(inst) == 18
    assert l1_matching_bound(inst, None, CostModel.lam(0.5)) == 0
    assert l1_matching_bound(inst, None, CostModel.expensive_pickup(3)) == 18


# ---------------------------------------------------------------- tsp_nbhd
def brute_path(g0: np.ndarray, g: np.ndarray) -> float:
    k = len(g0)
    best = float("inf")
    for perm in itertools.permutations(range(k)):
        v = g0[perm[0]] + sum(g[perm[i], perm[i + 1]] for i in range(k - 1))
        best = min(best, v)
    return best


def test_held_karp_exact_and_relaxations_below():
    rng = np.random.default_rng(0)
    for k in range(1, 8):
        for _ in range(5):
            g0 = rng.integers(0, 6, k).astype(float)
            g = rng.integers(0, 6, (k, k)).astype(float)
            g = np.minimum(g, g.T)  # g is symmetric
            exact = brute_path(g0, g)
            assert held_karp_path(g0, g) == exact
            assert mst_path_bound(g0, g) <= exact + EPS
            subsets = max(
                brute_path(g0[list(b)], g[np.ix_(b, b)])
                for m in range(1, k + 1)
                for b in itertools.combinations(range(k), m))
            assert subset_path_bound(g0, g) == subsets


def test_tsp_nbhd_large_uses_sound_relaxation():
    """Beyond 14 cells the value is the max of an MST and a subset
    Held–Karp: both ≤ the exact subset maximum (checked at 16 cells by
    running Held–Karp on everything)."""
    from lower_bounds.tsp_nbhd import _g, _g0
    rng = random.Random(15)
    for _ in range(3):
        inst = random_instance(8, rng, "separated")
        cells = sorted(inst.start | inst.target)
        g0, g = _g0(inst.robot, cells), _g(cells)
        exact = subset_path_bound(g0, g)
        assert exact >= held_karp_path(g0, g)
        v = tsp_nbhd_bound(inst) - 2 * inst.n
        assert 0 <= v <= exact + EPS


def test_prim_matches_scipy_mst():
    from scipy.sparse.csgraph import minimum_spanning_tree
    rng = np.random.default_rng(1)
    for k in (1, 2, 5, 40, 120):
        g0 = rng.integers(0, 5, k).astype(float)
        g = rng.integers(0, 5, (k, k)).astype(float)
        g = np.minimum(g, g.T)
        w = np.zeros((k + 1, k + 1))
        w[0, 1:] = w[1:, 0] = g0
        w[1:, 1:] = g
        w += 1.0  # SciPy reads 0 as "no edge"
        np.fill_diagonal(w, 0.0)
        ref = minimum_spanning_tree(w).sum() - k
        assert mst_path_bound(g0, g) == pytest.approx(ref)


# ---------------------------------------------------------------- tsp_paper
def brute_tsp(inst: Instance) -> float:
    s = sorted(inst.start)
    t = sorted(inst.target)
    n = len(s)
    best = float("inf")
    for ps in itertools.permutations(range(n)):
        for pt in itertools.permutations(range(n)):
            v = sum(manhattan(s[ps[i]], t[pt[i]]) for i in range(n))
            v += sum(manhattan(t[pt[i]], s[ps[i + 1]]) for i in range(n - 1))
            best = min(best, v)
    return best


@pytest.mark.parametrize("method", ["auto", "dfj", "cpsat"])
def test_tsp_paper_equals_brute_force_tour(method):
    for inst in sample(24, 8, 2, 4):
        r = tsp_paper(inst, time_limit=10, num_workers=1, method=method)
        assert r.status == "optimal"
        assert r.method == ("cpsat" if method == "cpsat" else "dfj")
        assert r.tour_length == brute_tsp(inst)
        assert r.value == r.tour_length - 2 * inst.n
        assert r.bound == r.value and r.gap == 0
        assert len(r.pairs) == inst.n
        assert sorted(p for p, _ in r.pairs) == sorted(inst.start)
        assert sorted(q for _, q in r.pairs) == sorted(inst.target)


def test_tsp_paper_dfj_agrees_with_cpsat_mid_size():
    """DFJ (HiGHS, subtour cuts) and CP-SAT prove the same tours at
    n = 10..30, and the tour the pairs describe has the reported length."""
    from instances.generators import generate
    from lower_bounds.tsp_paper import scaled_time_limit

    for inst in generate("overlapping", 3, 77, tiles=(10, 30)):
        a = tsp_paper(inst, time_limit=20, method="dfj")
        b = tsp_paper(inst, time_limit=20, method="cpsat")
        assert a.status == b.status == "optimal"
        assert a.value == b.value
        walk = [c for p in a.pairs for c in p]
        assert sum(manhattan(u, v) for u, v in itertools.pairwise(walk)) \
            == a.tour_length
    assert scaled_time_limit(10) == 2.0 and scaled_time_limit(100) == 25.0
    assert scaled_time_limit(10**4) == 60.0


def test_tsp_paper_is_not_a_lower_bound():
    """ALGORITHMS.md §5: the caterpillar has tsp_paper = 22 > OPT = 19."""
    inst = caterpillar()
    r = tsp_paper(inst)
    assert (r.tour_length, r.value, r.status) == (28, 22, "optimal")
    opt = brute.optimum(inst)
    assert opt == 19
    assert r.value > opt
    assert best_lower_bound(inst) <= opt
    d = r.to_dict()
    assert d["value"] == 22 and len(d["pairs"]) == 3


# ---------------------------------------------------------------- moment
def _moment(s: State) -> tuple[int, int]:
    """Tile moment per axis, a carried tile counted at the robot."""
    mx = sum(c[0] for c in s.tiles) + (s.robot[0] if s.carrying else 0)
    my = sum(c[1] for c in s.tiles) + (s.robot[1] if s.carrying else 0)
    return mx, my


def test_moment_stop_lemma_on_random_walks():
    """The lemma behind moment_bound: the pickups and dropoffs made while
    the robot stays on one cell gain at most 2 (and lose at most 2) of
    moment per axis; loaded moves gain their Δ, empty moves nothing."""
    rng = random.Random(21)
    stops = 0
    for inst in sample(40, 8, 3, 6):
        walk = random_walk(inst, 60, rng)
        gain = [0, 0]
        for s, _w, t in walk:
            (ax, ay), (bx, by) = _moment(s), _moment(t)
            if s.robot != t.robot:  # a move
                dx = t.robot[0] - s.robot[0]
                dy = t.robot[1] - s.robot[1]
                if s.carrying:
                    assert (bx - ax, by - ay) == (dx, dy)
                else:
                    assert (bx - ax, by - ay) == (0, 0)
                assert all(-2 <= g <= 2 for g in gain), gain
                gain = [0, 0]
                stops += 1
            else:
                gain[0] += bx - ax
                gain[1] += by - ay
        assert all(-2 <= g <= 2 for g in gain), gain
    assert stops > 500


def test_moment_directional_stop_lemma_on_random_walks():
    """Step 2′ of moment_bound: per axis and direction, a stop gains at
    most 2 − [entered by a move against that direction] − [left by one]
    (a deliberately weaker 2 per stop would pass; 2 − 2·[...] fails)."""
    rng = random.Random(22)
    tight = 0
    for inst in sample(60, 9, 3, 7):
        walk = random_walk(inst, 80, rng)
        gain = [0, 0]
        entered = (0, 0)
        for s, _w, t in walk:
            (ax, ay), (bx, by) = _moment(s), _moment(t)
            if s.robot == t.robot:
                gain[0] += bx - ax
                gain[1] += by - ay
                continue
            left = (t.robot[0] - s.robot[0], t.robot[1] - s.robot[1])
            for k in (0, 1):
                for sign in (1, -1):
                    against = ((entered[k] == -sign)
                               + (left[k] == -sign))
                    assert sign * gain[k] <= 2 - against, (
                        gain, entered, left, inst.to_dict())
                    if against and sign * gain[k] == 2 - against:
                        tight += 1
            gain = [0, 0]
            entered = left
    assert tight > 50


def test_moment_bound_strictly_stronger_somewhere():
    """moment_bound is never below trip_matching (it takes it as a term)
    and beats it on some separated instances, staying ≤ the optimum."""
    rng = random.Random(22)
    stronger = 0
    for _ in range(40):
        inst = random_instance(rng.randint(4, 5), rng, "separated")
        tm = trip_matching_bound(inst)
        mb = moment_bound(inst)
        assert mb >= tm - EPS
        if mb > tm + EPS:
            stronger += 1
            assert mb <= brute.optimum(inst) + EPS
    assert stronger >= 3


def test_moment_relaxed_axes_below_exact_grid(monkeypatch):
    """The large-range fallback (axes relaxed apart) never exceeds the
    exact grid minimum and never drops below the trip matching."""
    import lower_bounds.moment as mod
    rng = random.Random(23)
    for k in range(60):
        inst = random_instance(rng.randint(3, 9), rng, KINDS[k % 3])
        cost = [None, *WEIGHTED.values()][k % 5]
        exact = mod.moment_bound(inst, cost=cost)
        monkeypatch.setattr(mod, "ROOT_GRID_MAX", 0)
        relaxed = mod.moment_bound(inst, cost=cost)
        monkeypatch.undo()
        assert trip_matching_bound(inst, cost=cost) - EPS <= relaxed
        assert relaxed <= exact + EPS


def test_travel_1d_matches_brute_force():
    """_travel_1d: the fewest unit steps from r that visit ≤ lo and ≥ hi
    and end in [e_lo, e_hi], against a BFS over (position, seen lo, seen
    hi) on a window."""
    from lower_bounds.moment import _travel_1d
    rng = random.Random(24)
    for _ in range(300):
        r, lo, hi = (rng.randint(-6, 6) for _ in range(3))
        e_lo = rng.randint(-6, 6)
        e_hi = e_lo + rng.randint(0, 4)
        start = (r, r <= lo, r >= hi)
        dist = {start: 0}
        queue = [start]
        for s in queue:
            for dx in (-1, 1):
                x = s[0] + dx
                if -20 <= x <= 20:
                    t = (x, s[1] or x <= lo, s[2] or x >= hi)
                    if t not in dist:
                        dist[t] = dist[s] + 1
                        queue.append(t)
        want = min(d for (x, a, b), d in dist.items()
                   if a and b and e_lo <= x <= e_hi)
        assert _travel_1d(r, lo, hi, e_lo, e_hi) == want


# ---------------------------------------------------------------- flow LP
def test_flow_lp_strictly_stronger_somewhere_and_declines_large():
    """flow_lp is ≤ OPT (also checked with every bound above) and above
    every other registered bound on some instances; regions above
    MAX_CELLS cells are declined, as is an LP HiGHS does not finish."""
    from lower_bounds.flow_lp import MAX_CELLS, flow_lp_bound

    rng = random.Random(31)
    stronger = raised = stood = 0
    for k in range(25):  # 8 / 7 / 6 of the counts below
        inst = random_instance(rng.randint(4, 6), rng, KINDS[k % 3])
        vals = all_bounds(inst)
        lp = vals.pop("flow_lp")
        opt = brute.optimum(inst)
        assert lp <= opt + EPS
        stronger += lp > max(vals.values()) + EPS
        plain = flow_lp_bound(inst, cuts=False)
        assert plain <= lp + EPS
        raised += lp > plain + EPS
        stood += lp > flow_lp_bound(inst, standing=False) + EPS
    assert stronger >= 4
    assert raised >= 3      # the walk cuts (row 5) bite
    assert stood >= 3       # ... more so when empty cells need a drop
    side = int(MAX_CELLS ** 0.5) + 2
    wide = Instance(start={(0, 0), (1, 0)},
                    target={(side, side), (side + 1, side)})
    assert flow_lp_bound(wide) is None
    assert flow_lp_bound(caterpillar(), time_limit=0.0) is None


def test_flow_lp_potential_below_cost_to_go_everywhere():
    """The root LP's duals as a linear bound on every state: ≤ the brute
    cost-to-go at the start, along optimal paths, along random walks
    (carrying states included) and at random table states, for unit and
    weighted costs; equal to the LP at the state it was solved for; a
    potential solved at a mid-path state is valid everywhere too."""
    from lower_bounds.flow_lp import flow_lp_bound, flow_lp_potential

    rng = random.Random(41)
    checks = above_moment = 0
    costs = [None, *WEIGHTED.values()]
    for k, inst in enumerate(sample(40, 41, 3, 5)):
        cost = costs[k % len(costs)] if k % 2 else None
        table = brute.CostToGo(inst, cost=cost, extra=2)
        path = table.path()
        pots = [flow_lp_potential(inst, cost=cost)]
        if len(path) > 4:
            pots.append(flow_lp_potential(inst, path[len(path) // 2], cost))
        states = [path[0], *path[1:-1]]
        states += [t for _, _, t in random_walk(inst, 12, rng, cost)]
        states += [st for st, _ in table.sample(rng, 12)]
        for pot in pots:
            if pot is None:
                continue
            for st in states:
                ctg = table.get(st)
                if ctg is None:
                    continue
                v = pot.value(st.tiles, st.robot, st.carrying)
                assert v <= ctg + EPS, (v, ctg, inst.to_dict(), st)
                checks += 1
        root = pots[0]
        assert root is not None
        v0 = root.value(inst.start, inst.robot)
        assert v0 == pytest.approx(root.root, abs=1e-3)
        b = flow_lp_bound(inst, cost=cost)   # the same LP, maybe rounded up
        assert root.root - 1e-5 <= b <= np.ceil(root.root) + EPS
        above_moment += v0 > BOUNDS["moment"](inst, None, cost) + 0.5
    assert checks > 1500
    assert above_moment >= 5


def test_potential_set_below_cost_to_go_everywhere():
    """The maximum of the potentials of the start and of states along
    an optimal path (``flow_lp_potentials``, as A*'s ``path_potentials``
    builds it) stays ≤ the brute cost-to-go at those and at random
    states, unit and weighted, and is at least every member."""
    from lower_bounds.flow_lp import flow_lp_potential, flow_lp_potentials

    rng = random.Random(43)
    checks = raised = 0
    costs = [None, *WEIGHTED.values()]
    for k, inst in enumerate(sample(40, 43, 3, 5)):
        cost = costs[k % len(costs)]
        table = brute.CostToGo(inst, cost=cost, extra=2)
        path = table.path()
        if len(path) < 4:
            continue
        mids = [st for st in path[1:-1] if not st.carrying][::2]
        pset = flow_lp_potentials(inst, mids, cost,
                                  first=flow_lp_potential(inst, cost=cost))
        if pset is None:
            continue
        states = [*path[:-1], *(st for st, _ in table.sample(rng, 6))]
        for st in states:
            ctg = table.get(st)
            if ctg is None:
                continue
            v = pset.value(st.tiles, st.robot, st.carrying)
            assert v <= ctg + EPS, (v, ctg, inst.to_dict(), st)
            first = pset.members[0].value(st.tiles, st.robot, st.carrying)
            assert v >= first - EPS
            raised += v > first + 1e-6
            checks += 1
    assert checks > 500 and raised > 100, (checks, raised)


def test_time_limit_skips_only_the_expensive_bounds():
    """all_bounds(time_limit=0) leaves out flow_lp and marginal and keeps
    every other bound at its value."""
    from lower_bounds import EXPENSIVE

    inst = caterpillar()
    full = all_bounds(inst)
    quick = all_bounds(inst, time_limit=0.0)
    assert set(EXPENSIVE) <= set(full)
    assert set(quick) == set(full) - set(EXPENSIVE)
    assert all(quick[k] == full[k] for k in quick)
    assert best_lower_bound(inst, time_limit=60.0) == max(full.values())
