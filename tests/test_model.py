"""The model's building blocks against brute force and networkx: cut
tiles, 2-scaling, grid symmetries, the default robot and cost models."""

from __future__ import annotations

import itertools
import math
import random

import networkx as nx
import pytest

from instances import CostModel, Instance, default_robot
from instances.config import (
    RING,
    RING_ARCS,
    articulation_points,
    is_two_scaled,
    lockstep_split,
    removable_tiles,
    scale_cells,
)
from instances.geometry import adjacent, inverse_symmetry, manhattan, symmetry

try:  # run as the ``tests`` package or with tests/ on sys.path
    from tests.shapes import comb, random_polyomino, ring, shift, spiral
except ImportError:
    from shapes import comb, random_polyomino, ring, shift, spiral


def grid(cells) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(cells)
    g.add_edges_from((a, b) for a, b in itertools.combinations(cells, 2)
                     if abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1)
    return g


def holey(rng: random.Random) -> set:
    """A rectangle with random removals that keep it connected."""
    w, h = rng.randint(2, 8), rng.randint(2, 8)
    cells = {(x, y) for x in range(w) for y in range(h)}
    for _ in range(rng.randint(0, w * h)):
        c = rng.choice(sorted(cells))
        rest = cells - {c}
        if rest and nx.is_connected(grid(rest)):
            cells = rest
    return cells


def shapes(rng: random.Random) -> list[set]:
    out = [ring(w, h) for w in range(2, 7) for h in range(2, 7)]
    out += [comb(t, k) for t in range(1, 5) for k in range(0, 4)]
    out += [spiral(t) for t in range(0, 4)]
    out += [{(0, 0)}, {(0, 0), (1, 0)}, {(0, 0), (1, 0), (2, 0)}]
    out += [random_polyomino(rng.randint(1, 45), rng, (rng.randint(-9, 9),
                                                       rng.randint(-9, 9)))
            for _ in range(200)]
    out += [holey(rng) for _ in range(100)]
    return out


# ------------------------------------------------------------ cut tiles
def test_articulation_points_match_networkx():
    rng = random.Random(3)
    nontrivial = 0
    for cells in shapes(rng):
        want = set(nx.articulation_points(grid(cells)))
        got = articulation_points(cells)
        assert got == want, sorted(cells)
        assert articulation_points(frozenset(cells)) == want
        assert articulation_points(sorted(cells)) == want
        rem = removable_tiles(cells)
        assert rem == (set() if len(cells) == 1 else set(cells) - want)
        nontrivial += bool(want)
    assert nontrivial > 100


def test_lockstep_split_matches_networkx():
    """The shared lock-step cut test (used by CH2C and the GLC oracle):
    its verdict equals networkx's, a witness is a union of components of
    ``C − {p}`` that leaves some tile outside, and a tiny budget gives
    None instead of a wrong answer."""
    rng = random.Random(31)
    ring8 = RING
    decided = unknown = 0
    for cells in shapes(rng):
        if len(cells) < 3:
            continue
        cut = set(nx.articulation_points(grid(cells)))
        for p in cells:
            mask = sum(1 << i for i, (dx, dy) in enumerate(ring8)
                       if (p[0] + dx, p[1] + dy) in cells)
            starts = [(p[0] + ring8[i][0], p[1] + ring8[i][1])
                      for i in RING_ARCS[mask]]
            res, w, _ = lockstep_split(cells, p, starts, 10**9, True)
            assert res is (p not in cut), (sorted(cells), p)
            if res is False:
                rest = grid(cells - {p})
                comps = [set(c) for c in nx.connected_components(rest)]
                assert w and all(c <= w or not (c & w) for c in comps)
                assert w | {p} != cells
            small, _, work = lockstep_split(cells, p, starts, 1)
            if small is None:
                unknown += 1
                assert work == 2
            else:
                assert small is res
            decided += 1
    assert decided > 3000 and unknown > 100


def test_articulation_points_large_is_iterative():
    line = {(x, 0) for x in range(20000)}  # deep DFS, no recursion limit
    assert articulation_points(line) == line - {(0, 0), (19999, 0)}


# ------------------------------------------------------------ 2-scaling
def two_scaled_reference(cells: set) -> bool:
    if not cells:
        return False
    for ox, oy in itertools.product((0, 1), repeat=2):
        blocks = {((x - ox) // 2, (y - oy) // 2) for x, y in cells}
        full = {(2 * bx + ox + i, 2 * by + oy + j) for bx, by in blocks
                for i in (0, 1) for j in (0, 1)}
        if full == cells:
            return True
    return False


def test_is_two_scaled():
    rng = random.Random(8)
    yes = no = 0
    for _ in range(300):
        base = random_polyomino(rng.randint(1, 12), rng)
        scaled = scale_cells(base, 2)
        assert is_two_scaled(scaled)
        moved = shift(scaled, rng.randint(-3, 3), rng.randint(-3, 3))
        assert is_two_scaled(moved)
        for cand in (moved, moved - {rng.choice(sorted(moved))},
                     moved | {(99, 99)}, random_polyomino(
                         4 * rng.randint(1, 6), rng), scale_cells(base, 3)):
            want = two_scaled_reference(cand)
            assert is_two_scaled(cand) == want, sorted(cand)
            yes += want
            no += not want
    assert yes > 300 and no > 300
    assert not is_two_scaled(set())
    assert is_two_scaled({(0, 0), (1, 0), (0, 1), (1, 1)})
    # Two blocks on different lattices are not 2-scaled.
    assert not is_two_scaled({(0, 0), (1, 0), (0, 1), (1, 1),
                              (3, 1), (4, 1), (3, 2), (4, 2)})


# ------------------------------------------------------------ symmetries
def test_symmetries_inverse_and_adjacency():
    rng = random.Random(1)
    cells = [(rng.randint(-50, 50), rng.randint(-50, 50))
             for _ in range(200)]
    images = set()
    for k in range(8):
        f, g = symmetry(k), inverse_symmetry(k)
        for c in cells:
            assert g(f(c)) == c and f(g(c)) == c
        for a, b in itertools.pairwise(cells):
            assert manhattan(f(a), f(b)) == manhattan(a, b)
        for a in cells[:50]:
            for d in ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (2, 0)):
                b = (a[0] + d[0], a[1] + d[1])
                assert adjacent(f(a), f(b)) == adjacent(a, b)
                assert adjacent(g(a), g(b)) == adjacent(a, b)
        assert f((0, 0)) == (0, 0)
        images.add((f((1, 0)), f((0, 1))))
    assert len(images) == 8  # eight distinct symmetries
    assert symmetry(0)((3, -4)) == (3, -4)
    assert symmetry(1)((1, 0)) == (0, 1)  # ccw quarter turn
    assert symmetry(4)((1, 2)) == (-1, 2)  # mirror x -> -x
    # Closed under composition.
    maps = [symmetry(k) for k in range(8)]
    table = {k: (m((1, 0)), m((0, 1))) for k, m in enumerate(maps)}
    for f, g in itertools.product(maps, repeat=2):
        comp = (f(g((1, 0))), f(g((0, 1))))
        assert comp in table.values()
    for bad in (-1, 8):
        with pytest.raises(ValueError):
            symmetry(bad)


def test_symmetry_preserves_cut_tiles():
    rng = random.Random(4)
    for _ in range(30):
        cells = random_polyomino(rng.randint(3, 25), rng)
        cut = articulation_points(cells)
        for k in range(8):
            f = symmetry(k)
            assert articulation_points({f(c) for c in cells}) == {
                f(c) for c in cut}


# ------------------------------------------------------------ robot
def robot_reference(start, target):
    best = None
    for s in start:
        d = min(abs(s[0] - t[0]) + abs(s[1] - t[1]) for t in target)
        key = (d, s[1], s[0])
        if best is None or key < best[0]:
            best = (key, s)
    return best[1]


def test_default_robot_rule():
    rng = random.Random(9)
    for _ in range(300):
        n = rng.randint(1, 20)
        s = random_polyomino(n, rng)
        t = shift(random_polyomino(n, rng), rng.randint(-8, 8),
                  rng.randint(-8, 8))
        want = robot_reference(s, t)
        assert default_robot(s, t) == want
        assert default_robot(sorted(s), sorted(t)) == want
        try:
            inst = Instance(frozenset(s), frozenset(t))
        except ValueError:
            continue
        assert inst.robot == want


def test_default_robot_ties():
    # The unique nearest start tile wins.
    start = {(0, 1), (1, 1), (2, 1), (1, 2)}
    assert default_robot(start, {(1, 3)}) == (1, 2)
    # Ties on distance: smallest y first, then smallest x.
    assert default_robot({(2, 0), (0, 2), (1, 1)}, {(5, 5)}) == (2, 0)
    assert default_robot({(3, 1), (1, 3), (2, 2)}, {(0, 0)}) == (3, 1)
    assert default_robot({(1, 0), (-1, 0)}, {(0, 5)}) == (-1, 0)
    # Overlap: a shared cell is at distance 0; smallest (y, x) of those.
    assert default_robot({(0, 0), (1, 0), (1, 1)},
                         {(1, 1), (1, 0), (2, 0)}) == (1, 0)


def test_default_robot_large_shapes():
    rng = random.Random(12)
    for n in (80, 300):
        s = random_polyomino(n, rng)
        t = shift(random_polyomino(n, rng), rng.randint(20, 40),
                  rng.randint(-40, 40))
        assert default_robot(s, t) == robot_reference(s, t)
    # Equidistant large shapes exercise the tie break on the vector path.
    s = {(x, 0) for x in range(100)}
    t = {(x, 10) for x in range(100)}
    assert default_robot(s, t) == (0, 0)


# ------------------------------------------------------------ costs
@pytest.mark.parametrize(("text", "want"), [
    ("", CostModel()),
    ("unit", CostModel(1, 1, 1, 1)),
    ("  makespan ", CostModel.unit()),
    ("lambda=0.25", CostModel(0.25, 1, 0, 0)),
    ("lambda=0", CostModel(0, 1, 0, 0)),
    ("lambda=1", CostModel(1, 1, 0, 0)),
    ("pickup=3", CostModel(1, 1, 3, 3)),
    ("pickup=0", CostModel(1, 1, 0, 0)),
    ("move_empty=2", CostModel(2, 1, 1, 1)),
    ("move_empty=2,move_loaded=3,pickup=4,dropoff=5", CostModel(2, 3, 4, 5)),
    (" dropoff = 0.5 , move_loaded=7 ", CostModel(1, 7, 1, 0.5)),
    ("pickup=2,dropoff=9", CostModel(1, 1, 2, 9)),
])
def test_cost_parse(text, want):
    assert CostModel.parse(text) == want


@pytest.mark.parametrize("text", [
    "lambda=2", "lambda=-0.1", "lambda=x", "lambda=nan", "lambda=inf",
    "foo", "foo=1", "=1", "pickup", "pickup=-1", "pickup=nan",
    "move_empty=-1", "move_empty=inf", "move_empty=1e400",
    "lambda=0.5,pickup=2", "pickup=1,pickup=2", "unit,pickup=2", ",",
    "move_empty=1;dropoff=2",
])
def test_cost_parse_errors(text):
    with pytest.raises(ValueError) as e:
        CostModel.parse(text)
    assert "\n" not in str(e.value)


def test_cost_model_values():
    assert CostModel.unit().is_unit
    assert not CostModel.lam(0.5).is_unit
    assert CostModel.lam(0.5).to_dict() == {
        "move_empty": 0.5, "move_loaded": 1.0, "pickup": 0.0,
        "dropoff": 0.0}
    assert CostModel.expensive_pickup(4) == CostModel(1, 1, 4, 4)
    counters = {"move_empty": 3, "move_loaded": 2, "pickup": 1,
                "dropoff": 1, "makespan": 7, "pairs": 1}
    assert CostModel.unit().weigh(counters) == 7
    assert CostModel.lam(0.5).weigh(counters) == 3.5
    assert CostModel.expensive_pickup(10).weigh(counters) == 25
    assert CostModel(0, 0, 0, 0).weigh({}) == 0
    for bad in ({"move_empty": -1}, {"pickup": math.nan},
                {"dropoff": math.inf}, {"move_loaded": True},
                {"pickup": "1"}):
        with pytest.raises(ValueError):
            CostModel(**bad)
    for lam in (-0.01, 1.01):
        with pytest.raises(ValueError):
            CostModel.lam(lam)
