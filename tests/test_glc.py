"""GLC (heuristics.glc): completeness, legality, determinism, obstacles.

Every schedule goes through solvers.registry.solve, which replays it in the
independent verifier; an invalid schedule would come back as ``failed``.
"""

from __future__ import annotations

import random

import pytest
from shapes import random_instance, random_polyomino, special_instances

from heuristics.builder import Builder
from heuristics.glc import GLCPlanner, removable
from heuristics.grid_kernels import Occupancy
from heuristics.local import RemovableOracle, cut_tiles
from instances import Instance
from instances.config import (
    articulation_points,
    is_connected,
    removable_tiles,
)
from instances.geometry import manhattan, neighbours
from instances.result import Status
from instances.verify import verify
from solvers.registry import solve

KINDS = ("separated", "bisectors", "overlap")


def random_obstacles(inst: Instance, rng: random.Random,
                     k: int) -> Instance:
    """``inst`` with ``k`` random obstacles near the tiles, off S and T."""
    cells = inst.start | inst.target
    xs = [c[0] for c in cells]
    ys = [c[1] for c in cells]
    free = sorted((x, y) for x in range(min(xs) - 2, max(xs) + 3)
                  for y in range(min(ys) - 2, max(ys) + 3)
                  if (x, y) not in cells)
    obs = rng.sample(free, min(k, len(free)))
    return Instance(inst.start, inst.target, inst.robot,
                    name=inst.name + "-obs", obstacles=frozenset(obs))


def free_reachable(inst: Instance) -> bool:
    """Is T in the free-grid component of S? (plain BFS in a wide box)."""
    cells = inst.start | inst.target | inst.obstacles
    x0 = min(c[0] for c in cells) - 3
    x1 = max(c[0] for c in cells) + 3
    y0 = min(c[1] for c in cells) - 3
    y1 = max(c[1] for c in cells) + 3
    src = next(iter(inst.start))
    seen = {src}
    stack = [src]
    while stack:
        c = stack.pop()
        for nb in neighbours(c):
            if (nb not in seen and nb not in inst.obstacles
                    and x0 <= nb[0] <= x1 and y0 <= nb[1] <= y1):
                seen.add(nb)
                stack.append(nb)
    return next(iter(inst.target)) in seen


@pytest.mark.parametrize("kind", KINDS)
def test_glc_solves_every_random_instance(kind):
    rng = random.Random(f"glc-{kind}")
    for _ in range(150):
        n = rng.randint(2, 30)
        inst = random_instance(n, rng, kind)
        res = solve(inst, "glc")
        assert res.status in (Status.FEASIBLE, Status.OPTIMAL), (
            inst.to_dict(), res.meta)
        assert res.schedule is not None and res.cost is not None
        # The completeness proof's count: gap + n − 1 (disjoint), n − |K0|.
        if inst.start != inst.target:
            gap = min(manhattan(s, t) for s in inst.start
                      for t in inst.target)
            assert res.meta["transfers"] <= gap + n - 1
            assert res.meta["pairs"] == res.meta["transfers"]
            assert res.counters["pickup"] == res.meta["transfers"]


def test_glc_special_instances():
    for inst in special_instances():
        res = solve(inst, "glc")
        assert res.status in (Status.FEASIBLE, Status.OPTIMAL), inst.name
        assert res.schedule is not None


def test_glc_cup_cap_moves_a_placed_leaf():
    inst = next(i for i in special_instances() if i.name == "cup-cap")
    res = solve(inst, "glc")
    assert res.status is Status.FEASIBLE
    # Both removable tiles sit on targets, so GLC must relocate one.
    assert res.meta["pairs"] >= 3


def test_glc_deterministic():
    rng = random.Random(7)
    for _ in range(20):
        inst = random_instance(rng.randint(2, 25), rng)
        a = solve(inst, "glc", seed=1)
        b = solve(inst, "glc", seed=2)
        assert a.schedule == b.schedule


def test_glc_from_intermediate_state():
    """The GLC core runs from any connected state (used by fallbacks)."""
    rng = random.Random(11)
    for _ in range(40):
        inst = random_instance(rng.randint(2, 20), rng)
        b = Builder(inst.start, inst.robot)
        for _ in range(rng.randint(0, 5)):
            rem = sorted(removable(b.tiles))
            t = rng.choice(rem)
            free = sorted({nb for c in b.tiles - {t} for nb in neighbours(c)
                           if nb not in b.tiles})
            b.transfer(t, rng.choice(free))
            assert is_connected(b.tiles)
        GLCPlanner(b, inst.target).run()
        assert b.tiles == inst.target
        verdict = verify(inst, b.schedule())
        assert verdict.ok, verdict.reason


def test_glc_obstacles_legal_or_infeasible():
    rng = random.Random("glc-obstacles")
    solved = 0
    for _ in range(120):
        inst = random_instance(rng.randint(2, 20), rng)
        inst = random_obstacles(inst, rng, rng.randint(1, 25))
        res = solve(inst, "glc")
        if free_reachable(inst):
            assert res.status in (Status.FEASIBLE, Status.OPTIMAL), (
                inst.to_dict(), res.meta)
            drops = {(o.x, o.y) for o in res.schedule.operations
                     if o.kind == "dropoff"}
            assert not drops & inst.obstacles
            solved += 1
        else:
            assert res.status is Status.INFEASIBLE
            assert res.meta["reason"] == "target_unreachable"
    assert solved > 60


def test_glc_enclosed_target_is_infeasible():
    target = frozenset({(0, 0), (1, 0)})
    ring = frozenset({(x, y) for x in range(-1, 3) for y in range(-1, 2)}
                     - target)
    inst = Instance(frozenset({(0, 5), (1, 5)}), target, obstacles=ring)
    res = solve(inst, "glc")
    assert res.status is Status.INFEASIBLE
    assert res.schedule is None


def test_glc_detour_around_wall():
    """A wall between S and T forces the bridge around it."""
    start = frozenset({(x, 4) for x in range(4)})
    target = frozenset({(x, 0) for x in range(4)})
    wall = frozenset({(x, 2) for x in range(-3, 6)})
    inst = Instance(start, target, obstacles=wall)
    res = solve(inst, "glc")
    assert res.status is Status.FEASIBLE
    assert all((o.x, o.y) not in wall for o in res.schedule.operations)


def test_glc_time_limit():
    rng = random.Random(3)
    inst = random_instance(30, rng, "separated")
    res = solve(inst, "glc", time_limit=0.0)
    assert res.status is Status.TIMEOUT
    assert res.schedule is None


def test_removable_oracle_matches_tarjan_on_random_walks():
    """The oracle's answers equal a fresh articulation-point pass after
    arbitrary legal pickups and drops (including ones far from a cached
    cut tile, which may close or open cycles)."""
    rng = random.Random("oracle")
    for trial in range(120):
        tiles = set(random_polyomino(rng.randint(2, 50), rng))
        # every third oracle answers from a compiled mirror's articulation
        # pass (kept up to date like the planners do)
        occ = Occupancy(tiles) if trial % 3 == 0 else None
        oracle = RemovableOracle(tiles, cache_size=rng.choice([1, 4, 64]),
                                 cache_cells=rng.choice([10, 10_000]),
                                 occ=occ)
        for _ in range(30):
            oracle.new_step()
            truth = removable_tiles(tiles)
            assert cut_tiles(tiles) == articulation_points(tiles)
            for t in sorted(tiles, key=lambda _c: rng.random()):
                assert oracle.is_removable(t) == (t in truth)
            t = rng.choice(sorted(truth))
            tiles.remove(t)
            oracle.picked(t)
            free = sorted({nb for c in tiles for nb in neighbours(c)
                           if nb not in tiles})
            g = rng.choice(free)
            tiles.add(g)
            oracle.dropped(g)
            if occ is not None:
                occ.remove(t)
                occ.add(g)


def test_oracle_and_tarjan_give_the_same_schedule():
    rng = random.Random("same")
    for _ in range(60):
        inst = random_instance(rng.randint(2, 30), rng)
        a = solve(inst, "glc", removal="oracle")
        b = solve(inst, "glc", removal="tarjan")
        assert a.schedule == b.schedule
