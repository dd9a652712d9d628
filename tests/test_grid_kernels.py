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
