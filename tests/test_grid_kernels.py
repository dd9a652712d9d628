"""The compiled occupancy BFS equals heuristics.local.carry_len."""

from __future__ import annotations

import random

from heuristics.grid_kernels import Occupancy
from heuristics.local import carry_len
from instances.geometry import neighbours
from tests.shapes import random_polyomino


def test_carry_len_equals_reference() -> None:
    rng = random.Random(5)
    checked = found = 0
    for trial in range(250):
        tiles = set(random_polyomino(rng.randint(2, 60), rng))
        occ = Occupancy(tiles, margin=0 if trial % 2 else 2)
        for _ in range(8):
            t = rng.choice(sorted(tiles))
            empty = sorted({nb for c in tiles for nb in neighbours(c)}
                           - tiles)
            far = (rng.randint(-12, 12), rng.randint(-12, 12))
            g = rng.choice(empty) if rng.random() < 0.8 else far
            limit = rng.choice([None, None, -1, 0, 1, 3, 8])
            ref = carry_len(tiles, t, g, limit)
            assert occ.carry_len(t, g, limit) == ref, (trial, t, g, limit)
            checked += 1
            found += ref is not None
        # the mirror follows changes, also outside its box
        c = rng.choice(sorted(tiles))
        tiles.discard(c)
        occ.remove(c)
        new = (max(x for x, _ in tiles) + 1, 0)
        if new not in tiles:
            tiles.add(new)
            occ.add(new)
        if tiles:
            t = rng.choice(sorted(tiles))
            for g in sorted({nb for c in tiles for nb in neighbours(c)}
                            - tiles)[:5]:
                assert occ.carry_len(t, g) == carry_len(tiles, t, g)
    assert checked == 2000 and found > 800


def test_compiled_walk_is_the_same_walk() -> None:
    """walk_next_to with the mirror takes exactly the Python A*'s walk."""
    from heuristics.builder import Builder, PlanError
    from heuristics.local import walk_next_to

    rng = random.Random(6)
    walks = 0
    for _ in range(300):
        tiles = set(random_polyomino(rng.randint(2, 50), rng))
        occ = Occupancy(tiles, margin=rng.randint(0, 2))
        r = rng.choice(sorted(tiles))
        c = rng.choice(sorted(tiles | {nb for t in tiles
                                       for nb in neighbours(t)}))
        a, b = Builder(tiles, r), Builder(tiles, r)
        try:
            walk_next_to(a, c)
        except PlanError:
            try:
                walk_next_to(b, c, occ)
            except PlanError:
                continue
            raise AssertionError("the compiled walk found a walk") from None
        walk_next_to(b, c, occ)
        assert b.ops == a.ops
        walks += len(a.ops) > 0
    assert walks > 150


def test_cut_mask_equals_networkx_articulation_points() -> None:
    """The compiled articulation pass equals networkx's, also after the
    mirror follows pickups and drops (the anchor tile may leave)."""
    import networkx as nx

    rng = random.Random(11)
    cuts = 0
    for trial in range(120):
        tiles = set(random_polyomino(rng.randint(1, 70), rng))
        occ = Occupancy(tiles, margin=trial % 3)
        for _ in range(4):
            g = nx.Graph()
            g.add_nodes_from(tiles)
            g.add_edges_from((c, nb) for c in tiles for nb in neighbours(c)
                             if nb in tiles)
            truth = set(nx.articulation_points(g)) if len(tiles) > 2 \
                else set()
            assert occ.cut_tiles() == truth, trial
            assert all(occ.is_cut(c) == (c in truth) for c in tiles)
            cuts += len(truth)
            # a legal transfer: lift a non-cut tile, drop it on the border
            movable = sorted(tiles - truth)
            if len(tiles) < 2 or not movable:
                break
            t = rng.choice(movable)
            tiles.discard(t)
            occ.remove(t)
            g2 = sorted({nb for c in tiles for nb in neighbours(c)} - tiles
                        - {t})
            d = rng.choice(g2)
            tiles.add(d)
            occ.add(d)
    assert cuts > 500


def test_compiled_lockstep_equals_lockstep_split() -> None:
    """Same verdict as instances.config.lockstep_split under every budget
    (so CH2C's conservative "no" on a spent budget is unchanged)."""
    from instances.config import lockstep_split, ring_groups

    rng = random.Random(12)
    seen = {True: 0, False: 0, None: 0}
    for trial in range(150):
        tiles = set(random_polyomino(rng.randint(3, 80), rng))
        occ = Occupancy(tiles, margin=trial % 3)
        for p in rng.sample(sorted(tiles), min(12, len(tiles))):
            starts = ring_groups(tiles, p)
            for budget in (1, 3, 12, 40, 4096):
                ref = lockstep_split(tiles, p, starts, budget)[0]
                assert occ.lockstep(p, starts, budget) == ref, (trial, p)
                seen[ref] += 1
    assert min(seen.values()) > 50, seen


def test_carry_len_to_a_tile_cell_equals_reference() -> None:
    """The bucketed A* also when g is itself a tile (h = −1 there)."""
    rng = random.Random(3)
    for _ in range(120):
        tiles = set(random_polyomino(rng.randint(3, 60), rng))
        occ = Occupancy(tiles)
        for _ in range(5):
            t, g = rng.choice(sorted(tiles)), rng.choice(sorted(tiles))
            limit = rng.choice([None, 0, 2, 5, 20])
            assert occ.carry_len(t, g, limit) == carry_len(tiles, t, g,
                                                           limit)


def _walk_cases(rng: random.Random, count: int):
    """Random shapes (polyominoes and thin snakes, many equal-f ties)
    with a start tile and a goal cell on or next to the shape."""
    from instances.generators import boxy, snakey

    for _ in range(count):
        n = rng.randint(2, 400)
        gen = rng.choice((random_polyomino, boxy, snakey))
        tiles = set(gen(n, rng))
        occ = Occupancy(tiles, margin=rng.randint(0, 2))
        r = rng.choice(sorted(tiles))
        c = rng.choice(sorted(tiles | {nb for t in tiles
                                       for nb in neighbours(t)}))
        yield occ, r, c


def test_bucketed_walk_kernel_equals_the_heapq_kernel() -> None:
    """The bucketed A* (integer keys, levels) returns the tuple-heap A*'s walk
    exactly, beside (off = 1) and onto (off = 0) the goal, on polyominoes,
    Boxy and snake shapes (ties everywhere)."""
    from heuristics.grid_kernels import _walk_astar, _walk_astar_heapq

    rng = random.Random(15)
    long_walks = 0
    for occ, r, c in _walk_cases(rng, 600):
        occ._fit(c)
        args = (occ.occ, r[0] - occ.x0, r[1] - occ.y0, c[0] - occ.x0,
                c[1] - occ.y0)
        for off in (1, 0):
            a = _walk_astar(*args, occ.dist, occ.parent, occ.queue, off)
            b = _walk_astar_heapq(*args, occ.dist, occ.parent, occ.queue,
                                  off)
            assert a.tolist() == b.tolist()
            assert (occ.dist == -1).all()  # scratch left clean
            long_walks += len(a) > 20
    assert long_walks > 100


def _astar_walk(tiles, r, c, cell_key):
    """walk_next_to's A* in Python with the tie key ``(f, −g,
    cell_key(cell))``: ``cell_key = identity`` is the planners' order."""
    import heapq

    cx, cy = c
    best = {r: 0}
    parent = {r: None}
    heap = [(max(abs(r[0] - cx) + abs(r[1] - cy) - 1, 0), 0, cell_key(r),
             r)]
    while heap:
        _f, ng, _k, cur = heapq.heappop(heap)
        g = -ng
        if g > best[cur]:
            continue
        if abs(cur[0] - cx) + abs(cur[1] - cy) == 1:
            out = []
            while parent[cur] is not None:
                out.append(cur)
                cur = parent[cur]
            return out[::-1]
        for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1)):
            nb = (cur[0] + dx, cur[1] + dy)
            if nb in tiles and g + 1 < best.get(nb, 1 << 60):
                best[nb] = g + 1
                parent[nb] = cur
                h = max(abs(nb[0] - cx) + abs(nb[1] - cy) - 1, 0)
                heapq.heappush(heap, (g + 1 + h, -g - 1, cell_key(nb), nb))
    return None


def test_walk_comparison_detects_a_wrong_tie_order() -> None:
    """The walks depend on the order inside a level, so comparing walks
    catches a kernel that breaks it: on the cases above the compiled walk
    is the Python A*'s with ties by ``(x, y)`` every time, and differs
    from the same A* with ties by ``(y, x)`` (a kernel that numbered
    cells ``y·W + x``) on many of them."""
    rng = random.Random(15)
    same = differ = 0
    for occ, r, c in _walk_cases(rng, 200):
        if abs(r[0] - c[0]) + abs(r[1] - c[1]) <= 1:
            continue
        xs, ys = occ.occ.nonzero()
        tiles = {(int(x) + occ.x0, int(y) + occ.y0)
                 for x, y in zip(xs, ys, strict=True)}
        w = occ.walk(r, c)
        assert w == _astar_walk(tiles, r, c, lambda t: t)
        same += 1
        differ += w != _astar_walk(tiles, r, c, lambda t: (t[1], t[0]))
    assert same > 150 and differ > same // 4


def test_first_removable_is_the_first_non_cut_tile_in_order() -> None:
    """Occupancy.first_removable (ring test of the first tile, else the
    articulation pass) returns the first tile of the (−w, y, x) order
    that networkx does not call an articulation point, on polyominoes
    that follow transfers, with many tied weights; both of its ways of
    answering are exercised."""
    import networkx as nx
    import numpy as np

    rng = random.Random(21)
    occ_stats = np.zeros(2, dtype=np.int64)
    for trial in range(150):
        tiles = set(random_polyomino(rng.randint(1, 60), rng))
        occ = Occupancy(tiles, margin=trial % 3)
        for _ in range(5):
            g = nx.Graph()
            g.add_nodes_from(tiles)
            g.add_edges_from((c, nb) for c in tiles for nb in neighbours(c)
                             if nb in tiles)
            cut = set(nx.articulation_points(g)) if len(tiles) > 2 \
                else set()
            cells = sorted(tiles)
            rng.shuffle(cells)
            cells = cells[:rng.randint(0, len(cells))]
            w = np.array([float(rng.randint(0, 3)) for _ in cells])
            order = sorted(range(len(cells)),
                           key=lambda i: (-w[i], cells[i][1], cells[i][0]))
            want = next((i for i in order if cells[i] not in cut), -1)
            arr = np.array(cells, dtype=np.int64).reshape(-1, 2)
            assert occ.first_removable(arr, w) == want, trial
            movable = sorted(tiles - cut)
            if len(tiles) < 2:
                break
            t = rng.choice(movable)
            tiles.discard(t)
            occ.remove(t)
            d = rng.choice(sorted({nb for c in tiles for nb in neighbours(c)}
                                  - tiles - {t}))
            tiles.add(d)
            occ.add(d)
        occ_stats += occ.select_stats
    assert occ_stats[0] > 100 and occ_stats[1] > 100


def test_numbered_cut_pass_equals_the_grid_kernel() -> None:
    """cut_mask (the articulation pass on tiles numbered once and kept
    numbered through add/remove, the last number filling a gap) equals
    the grid kernel _cut_mask after every one of many transfers, also
    when a drop outside the box grows it (the numbering is rebuilt)."""
    import numpy as np

    from heuristics.grid_kernels import _cut_mask

    rng = random.Random(23)
    steps = grown = 0
    for trial in range(40):
        tiles = set(random_polyomino(rng.randint(3, 150), rng))
        occ = Occupancy(tiles, margin=trial % 3)
        for _ in range(30):
            mask = occ.cut_mask()
            a = next(iter(tiles))
            ref = np.zeros(occ.occ.shape, dtype=np.uint8)
            _cut_mask(occ.occ, a[0] - occ.x0, a[1] - occ.y0, occ.dist,
                      occ.parent, np.empty(2 * len(tiles) + 64,
                                           dtype=np.int64), occ.queue, ref)
            assert np.array_equal(mask, ref), trial
            steps += 1
            cut = occ.cut_tiles()
            t = rng.choice(sorted(tiles - cut))
            tiles.discard(t)
            occ.remove(t)
            border = sorted({nb for c in tiles for nb in neighbours(c)}
                            - tiles - {t})
            d = rng.choice(border)
            if rng.random() < 0.1:  # an arm out of the box
                shape = occ.occ.shape
                x = max(c[0] for c in tiles)
                ys = [c[1] for c in tiles if c[0] == x]
                d = (x + 1, ys[0])
                grown += x + 1 - occ.x0 >= shape[0]
            tiles.add(d)
            occ.add(d)
    assert steps == 1200 and grown > 5
