"""Tests for instances.generators: shapes, families, sets, bundled data."""

from __future__ import annotations

import json
import random
import time

import pytest

from instances import Instance, default_robot, is_connected, is_two_scaled
from instances.generators import (
    DEFAULT_SETS,
    FAMILIES,
    box_gaps,
    boxy,
    bundled_path,
    derive_seed,
    generate,
    generate_one,
    load_bundled,
    separation_case,
    snakey,
)
from instances.geometry import bounding_box
from instances.io import instance_to_json

SHAPE_FNS = {"boxy": boxy, "snakey": snakey}
#: The separation cases each family promises.
CLAIMED = {
    "boxy": {"horizontal", "both"},
    "snakey": {"horizontal", "both"},
    "overlapping": {"overlap"},
    "bisector": {"both"},
}


def dumps(insts: list[Instance]) -> list[str]:
    return [instance_to_json(i) for i in insts]


def roots(cells: frozenset) -> list:
    """Cells with no tile directly to their left and none directly below."""
    return [(x, y) for x, y in cells
            if (x - 1, y) not in cells and (x, y - 1) not in cells]


# ------------------------------------------------------------ shapes
@pytest.mark.parametrize("name", SHAPE_FNS)
def test_shape_size_connected_normalised(name):
    fn = SHAPE_FNS[name]
    for seed in range(60):
        n = 1 + seed * 3
        cells = fn(n, random.Random(seed))
        assert len(cells) == n
        assert is_connected(cells)
        assert bounding_box(cells)[:2] == (0, 0)


@pytest.mark.parametrize("name", SHAPE_FNS)
def test_shape_deterministic(name):
    fn = SHAPE_FNS[name]
    a = fn(80, random.Random(5))
    assert a == fn(80, random.Random(5)) == fn(80, 5)
    assert a != fn(80, random.Random(6))


def test_boxy_grows_only_right_and_up():
    # Every tile but the seed (0, 0) was added right of or above an
    # existing tile, so (0, 0) is the only tile with neither a left nor a
    # lower neighbour.
    for seed in range(200):
        cells = boxy(random.Random(seed).randint(2, 120), seed)
        assert roots(cells) == [(0, 0)]


def test_snakey_grows_in_all_directions():
    # The same check must fail for snakey shapes (otherwise it proves
    # nothing): they grow left and down as well.
    multi = sum(len(roots(snakey(60, s))) > 1 for s in range(50))
    assert multi >= 40


def test_snakey_is_more_winding_than_boxy():
    # Long winding shapes have a larger perimeter (tile-empty edges).
    def perimeter(cells):
        return sum((x + dx, y + dy) not in cells for x, y in cells
                   for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1)))

    pb = sum(perimeter(boxy(100, s)) for s in range(40))
    ps = sum(perimeter(snakey(100, s)) for s in range(40))
    assert ps > 1.15 * pb


def test_large_shapes_are_fast():
    for fn in (boxy, snakey):
        t = time.perf_counter()
        cells = fn(10_000, 1)
        assert len(cells) == 10_000
        assert time.perf_counter() - t < 2.0


# ------------------------------------------------------------ cases
def test_separation_case_and_gaps_by_hand():
    s = frozenset({(0, 0), (1, 0)})

    def inst(t):
        return Instance(s, frozenset(t))

    below = inst({(1, -3), (2, -3)})
    assert separation_case(below) == "horizontal"
    assert box_gaps(below) == (-1, 2)
    touching = inst({(2, -1), (3, -1)})
    assert separation_case(touching) == "both"
    assert box_gaps(touching) == (0, 0)
    right = inst({(5, 0), (5, 1)})
    assert separation_case(right) == "vertical"
    assert box_gaps(right)[0] == 3
    assert separation_case(inst({(1, 0), (1, 1)})) == "overlap"


# ------------------------------------------------------------ families
@pytest.mark.parametrize("family", FAMILIES)
def test_family_valid_and_claimed_case(family):
    insts = generate(family, 300, 11, tiles=(2, 40), gap=(0, 6))
    cases = set()
    for i, inst in enumerate(insts):
        assert inst.name == f"{family}-{i:04d}"
        back = Instance.from_dict(json.loads(instance_to_json(inst)))
        assert instance_to_json(back) == instance_to_json(inst)
        case = separation_case(inst)
        assert case in CLAIMED[family], (inst.name, case)
        cases.add(case)
        m = inst.meta
        assert m["generator"] == family and m["index"] == i
        assert m["set_seed"] == 11 and m["seed"] == derive_seed(11, i)
        assert m["case"] == case and m["n"] == inst.n
        assert (m["gap_x"], m["gap_y"]) == box_gaps(inst)
        if case != "overlap":
            assert 0 <= m["gap_y"] <= 6
        if case == "both":
            assert 0 <= m["gap_x"] <= 6
        assert inst.start != inst.target
        assert inst.robot == default_robot(inst.start, inst.target)
    assert cases == CLAIMED[family]


def test_family_shapes_use_their_generator():
    for inst in generate("boxy", 50, 3):
        assert inst.meta["shapes"] == ["boxy", "boxy"]
        assert len(roots(inst.start)) == len(roots(inst.target)) == 1
    snakes = generate("snakey", 50, 3)
    assert all(i.meta["shapes"] == ["snakey", "snakey"] for i in snakes)
    assert sum(len(roots(i.start)) > 1 for i in snakes) > 25


def test_bisector_gap_difference_spans_both_signs():
    diffs = [i.meta["gap_x"] - i.meta["gap_y"]
             for i in generate("bisector", 300, 4, gap=(1, 10))]
    assert min(diffs) <= -5 and max(diffs) >= 5
    assert any(d == 0 for d in diffs)


def test_forced_case():
    for case in ("horizontal", "both"):
        insts = generate("snakey", 40, 2, case=case)
        assert {separation_case(i) for i in insts} == {case}


@pytest.mark.parametrize("family", FAMILIES)
def test_deterministic_and_regenerable(family):
    a = dumps(generate(family, 30, 99, tiles=(5, 30)))
    assert a == dumps(generate(family, 30, 99, tiles=(5, 30)))
    b = dumps(generate(family, 30, 100, tiles=(5, 30)))
    assert sum(x != y for x, y in zip(a, b, strict=True)) >= 28
    # Prefix-stable, and any member regenerates alone.
    assert a[:7] == dumps(generate(family, 7, 99, tiles=(5, 30)))
    one = generate_one(family, 99, 17, tiles=(5, 30))
    assert instance_to_json(one) == a[17]
    inst = generate(family, 30, 99, tiles=(5, 30))[23]
    m = inst.meta
    again = FAMILIES[family](m["seed"], index=m["index"], tiles=(5, 30),
                             set_seed=m["set_seed"])
    assert instance_to_json(again) == a[23]


def test_different_families_differ():
    a = dumps(generate("boxy", 5, 1))
    b = dumps(generate("snakey", 5, 1))
    assert all(x != y for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("family", FAMILIES)
def test_scaled_two(family):
    for inst in generate(family, 60, 8, tiles=(4, 60), gap=(0, 7),
                         scaled=2):
        assert inst.n % 4 == 0 and 4 <= inst.n <= 60
        assert is_two_scaled(inst.start) and is_two_scaled(inst.target)
        # Both on one lattice: the union is 2-scaled too.
        assert is_two_scaled(inst.start | inst.target)
        assert separation_case(inst) in CLAIMED[family]
        gx, gy = box_gaps(inst)
        if gy >= 0:
            assert gy % 2 == 0 and gy <= 7
        if gx >= 0:
            assert gx % 2 == 0 and gx <= 7
        assert inst.meta["params"]["scaled"] == 2


def test_scaled_exact_n():
    insts = generate("boxy", 5, 1, tiles=40, scaled=2)
    assert all(i.n == 40 and is_two_scaled(i.start) for i in insts)
    with pytest.raises(ValueError, match="multiple of 4"):
        generate("boxy", 5, 1, tiles=42, scaled=2)


@pytest.mark.parametrize("family", FAMILIES)
def test_tile_range_respected(family):
    ns = [i.n for i in generate(family, 200, 6, tiles=(2, 5))]
    assert set(ns) == {2, 3, 4, 5}
    assert {i.n for i in generate(family, 20, 6, tiles=17)} == {17}


def test_random_robot():
    insts = generate("snakey", 100, 5, robot="random")
    assert all(i.robot in i.start for i in insts)
    differs = sum(i.robot != default_robot(i.start, i.target)
                  for i in insts)
    assert differs > 50
    assert insts[0].meta["params"]["robot"] == "random"


@pytest.mark.parametrize("kwargs, msg", [
    ({"tiles": 1}, ">= 2"),
    ({"tiles": 0}, ">= 2"),
    ({"tiles": (1, 5)}, ">= 2"),
    ({"tiles": (9, 3)}, "lo > hi"),
    ({"tiles": 2.5}, "int"),
    ({"tiles": True}, "int"),
    ({"tiles": (2, 3, 4)}, "pair"),
    ({"gap": (5, 1)}, "lo > hi"),
    ({"gap": -1}, ">= 0"),
    ({"scaled": 3}, "scaled"),
    ({"scaled": 2, "tiles": (5, 7)}, "multiple of 4"),
    ({"scaled": 2, "gap": (1, 1)}, "multiple of 2"),
    ({"robot": "middle"}, "robot"),
    ({"count": 0}, "count"),
    ({"count": 2.0}, "count"),
    ({"family": "blobby"}, "unknown family"),
    ({"seed": "x"}, "seed"),
    ({"family": "snakey", "case": "vertical"}, "case"),
])
def test_bad_arguments(kwargs, msg):
    args = {"family": "boxy", "count": 3, "seed": 1, **kwargs}
    with pytest.raises(ValueError, match=msg) as e:
        generate(**args)
    assert "\n" not in str(e.value)


def test_bad_shape_arguments():
    with pytest.raises(ValueError):
        boxy(0, 1)
    with pytest.raises(ValueError):
        snakey(5, 1, recency=0.0)
    with pytest.raises(ValueError):
        boxy(5, "seed")
    with pytest.raises(ValueError):
        generate_one("boxy", 1, -1)


def test_overlapping_scaled_needs_two_blocks():
    # Two aligned 2x2 blocks cannot overlap unless equal.
    with pytest.raises(ValueError, match="at least 8"):
        generate("overlapping", 2, 1, tiles=4, scaled=2)
    assert all(i.n == 8 for i in generate("overlapping", 10, 1,
                                          tiles=(4, 8), scaled=2))


# ------------------------------------------------------------ bundled
@pytest.mark.parametrize("name", DEFAULT_SETS)
def test_bundled_sets_match_regeneration(name):
    spec = DEFAULT_SETS[name]
    assert spec["count"] == 1000
    path = bundled_path(name)
    lines = path.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 1000
    assert len(path.read_bytes()) < 3_000_000
    fresh = dumps(generate(**{**spec, "count": 20}))
    assert lines[:20] == fresh
    # A member from the end regenerates alone.
    extra = {k: v for k, v in spec.items() if k not in ("family", "count",
                                                        "seed")}
    last = generate_one(spec["family"], spec["seed"], 999, **extra)
    assert lines[999] == instance_to_json(last)


def test_load_bundled():
    insts = load_bundled("bisector")
    assert len(insts) == 1000
    assert insts[5].name == "bisector-0005"
    assert all(separation_case(i) == "both" for i in insts)
    with pytest.raises(ValueError, match="unknown bundled set"):
        load_bundled("nope")


# ------------------------------------------------------------ obstacles
def _obstacle_set(density, seed=11, check=None, family="snakey"):
    return generate(family, 4, seed, tiles=(6, 20), obstacles=density,
                    check=check)


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_obstacles_valid_and_off_start_and_target(family):
    from instances.generators import obstacle_region

    for inst in _obstacle_set(0.2, family=family):
        again = Instance.from_dict(json.loads(instance_to_json(inst)))
        assert again.obstacles == inst.obstacles  # MODEL.md's format
        assert not inst.obstacles & (inst.start | inst.target)
        x0, y0, x1, y1 = obstacle_region(inst)
        assert all(x0 <= x <= x1 and y0 <= y <= y1
                   for x, y in inst.obstacles)
        m = (x1 - x0 + 1) * (y1 - y0 + 1) - len(inst.start | inst.target)
        assert len(inst.obstacles) == round(0.2 * m) > 0
        assert inst.meta["obstacle_density"] == 0.2


def test_obstacles_seeded():
    a = [instance_to_json(i) for i in _obstacle_set(0.1)]
    assert a == [instance_to_json(i) for i in _obstacle_set(0.1)]
    assert a != [instance_to_json(i) for i in _obstacle_set(0.1, seed=12)]
    one = generate_one("snakey", 11, 2, tiles=(6, 20), obstacles=0.1)
    assert instance_to_json(one) == a[2]


def test_density_zero_is_the_plain_generator():
    plain = [instance_to_json(i) for i in generate("boxy", 5, 3)]
    assert plain == [instance_to_json(i)
                     for i in generate("boxy", 5, 3, obstacles=0.0)]


def test_obstacle_draws_follow_the_check():
    calls = []

    def unknown_twice(inst):
        calls.append(inst.obstacles)
        return (None, "unknown") if len(calls) <= 2 else ("solvable", "x")

    inst = generate("boxy", 1, 4, tiles=10, obstacles=0.15,
                    check=unknown_twice)[0]
    assert len(calls) == 3 and len(set(calls)) == 3
    assert inst.obstacles == calls[-1]
    assert inst.meta["obstacle_attempt"] == 2
    assert inst.meta["feasible"] is True
    bad = generate("boxy", 1, 4, tiles=10, obstacles=0.15,
                   check=lambda i: ("infeasible", "proof"))[0]
    assert bad.meta["feasible"] is False
    assert bad.meta["feasibility"] == "proof"


def test_obstacle_arguments_checked():
    for d in (-0.1, 1.0, float("nan"), "0.1"):
        with pytest.raises(ValueError, match="density"):
            generate("boxy", 1, 1, obstacles=d)
