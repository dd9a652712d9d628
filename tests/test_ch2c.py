"""Tests of CH2C (heuristics/ch2c.py): validity on every kind of input,
the exact 2-scaled path's optimal displacement, REVERSE, options, strategy
and determinism. Every schedule goes through solvers.registry.solve, which
replays it in the independent verifier."""

from __future__ import annotations

import itertools
import random

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from heuristics.ch2c import (
    _SIG_RIGHT,
    l1_separated,
    removable,
    reverse_ops,
)
from instances import Instance
from instances.config import (
    articulation_points,
    is_connected,
    is_two_scaled,
    scale_cells,
)
from instances.cost import CostModel
from instances.geometry import bounding_box, manhattan, symmetry
from instances.result import Status
from instances.schedule import Schedule
from instances.verify import verify
from solvers.registry import solve
from tests.shapes import (
    random_instance,
    random_polyomino,
    shift,
    special_instances,
)

OK = (Status.FEASIBLE, Status.OPTIMAL)


def _solve(inst: Instance, **kw):
    r = solve(inst, "ch2c", **kw)
    assert r.status in OK, (inst.name, kw, r.meta.get("reason"))
    assert r.schedule is not None
    return r


def _lsa(start, target) -> int:
    s, t = sorted(start), sorted(target)
    d = np.array([[manhattan(a, b) for b in t] for a in s])
    r, c = linear_sum_assignment(d)
    return int(d[r, c].sum())


def _two_scaled_separated(rng: random.Random, lo: int = 1, hi: int = 10,
                          below: bool = True) -> Instance:
    """2-scaled start and target, target strictly below the start."""
    k = rng.randint(lo, hi)
    s = scale_cells(random_polyomino(k, rng))
    t = scale_cells(random_polyomino(k, rng))
    dy = (min(y for _, y in s) - max(y for _, y in t)
          - rng.randint(1, 6))
    t = shift(t, rng.randint(-10, 10), dy)
    if not below:
        s, t = t, s
    return Instance(frozenset(s), frozenset(t), rng.choice(sorted(s)),
                    name="two-scaled")


# ------------------------------------------------------------ validity
@pytest.mark.parametrize("kind", ["separated", "bisectors", "overlap"])
def test_random_instances_all_solved(kind):
    rng = random.Random({"separated": 1, "bisectors": 2, "overlap": 3}[kind])
    for _ in range(110):
        n = rng.randint(2, 40)
        inst = random_instance(n, rng, kind)
        r = _solve(inst)
        if inst.start == inst.target:
            continue
        assert r.meta["ch2c_path"] in ("exact", "fallback")
        assert r.meta["case"] in ("horizontal", "vertical", "bisectors",
                                  "overlap")
        sx0, sy0, sx1, sy1 = bounding_box(inst.start)
        tx0, ty0, tx1, ty1 = bounding_box(inst.target)
        boxes_meet = (sx0 <= tx1 and tx0 <= sx1 and sy0 <= ty1
                      and ty0 <= sy1)
        assert (r.meta["case"] == "overlap") == boxes_meet


def test_special_instances_every_option():
    combos = list(itertools.product(
        ["one_by_one", "all_at_once"],
        ["auto", "horizontal", "vertical", "best"],
        ["target-top", "mid", "start-bottom"],
        ["flow", "seed"]))
    for inst in special_instances():
        for strategy, bisector, base, pairing in combos:
            _solve(inst, strategy=strategy, bisector=bisector, base=base,
                   pairing=pairing)


def test_options_on_random_instances():
    rng = random.Random(7)
    insts = [random_instance(rng.randint(2, 30), rng, "any")
             for _ in range(40)]
    opts = [dict(shift="crawl"), dict(shift="rows"), dict(exact="never"),
            dict(pairing="seed"), dict(strategy="all_at_once"),
            dict(base="mid"), dict(base="start-bottom"),
            dict(bisector="best"), dict(bisector="vertical"),
            dict(cost=CostModel.lam(0.5)),
            dict(cost=CostModel.expensive_pickup(5))]
    for inst in insts:
        for kw in opts:
            _solve(inst, **kw)


def test_two_scaled_all_options_valid():
    rng = random.Random(11)
    for _ in range(12):
        inst = _two_scaled_separated(rng, 1, 8)
        for strategy, base, pairing, sh in itertools.product(
                ["one_by_one", "all_at_once"],
                ["target-top", "mid", "start-bottom"], ["flow", "seed"],
                ["auto", "crawl"]):
            _solve(inst, strategy=strategy, base=base, pairing=pairing,
                   shift=sh)


def test_meta_and_phase_counters():
    rng = random.Random(3)
    for _ in range(30):
        inst = random_instance(rng.randint(2, 30), rng, "any")
        r = _solve(inst)
        if inst.start == inst.target:
            continue
        m = r.meta
        for key in ("ch2c_path", "fallback_phases", "case", "bisector",
                    "phases", "guarantee", "beta"):
            assert key in m
        total = {k: sum(m["phases"][ph][k] for ph in ("I", "II", "III"))
                 for k in ("move_empty", "move_loaded", "pickup",
                           "dropoff")}
        for k, v in total.items():
            assert v == r.counters[k]
        assert (m["ch2c_path"] == "fallback") == bool(m["fallback_phases"])
        if m["ch2c_path"] == "fallback":
            assert "no approximation guarantee" in m["guarantee"]


def test_obstacles_and_bad_options():
    inst = Instance(frozenset({(0, 0), (1, 0)}), frozenset({(0, 3),
                                                          (0, 4)}),
                    obstacles=frozenset({(5, 5)}))
    r = _solve(inst)  # the obstacle is far from every plan's drops
    assert verify(inst, r.schedule).ok
    plain = Instance(inst.start, inst.target)
    with pytest.raises(ValueError):
        solve(plain, "ch2c", strategy="sideways")
    with pytest.raises(ValueError):
        solve(plain, "ch2c", frobnicate=1)


# ------------------------------------------------------------ exact path
def test_l1_formula_matches_linear_sum_assignment():
    rng = random.Random(5)
    for _ in range(60):
        inst = random_instance(rng.randint(1, 25), rng, "separated")
        assert l1_separated(inst.start, inst.target) == _lsa(
            inst.start, inst.target)


def test_two_scaled_displacement_equals_l1_bound():
    rng = random.Random(2)
    checked = 0
    for i in range(70):
        inst = _two_scaled_separated(rng, 1, 12)
        assert is_two_scaled(inst.start) and is_two_scaled(inst.target)
        m = l1_separated(inst.start, inst.target)
        if i < 12:
            assert m == _lsa(inst.start, inst.target)
        for strategy in ("one_by_one", "all_at_once"):
            base = ("target-top", "mid", "start-bottom")[i % 3]
            r = _solve(inst, strategy=strategy, base=base)
            assert r.meta["ch2c_path"] == "exact", r.meta["phase_info"]
            assert r.meta["case"] in ("horizontal", "bisectors")
            c = r.counters
            assert c["tile_displacement"] == m == r.meta["l1_matching"]
            # monotone carries: loaded moves = displacement − 2·pairs
            assert c["move_loaded"] == c["tile_displacement"] - 2 * c[
                "pairs"]
            checked += 1
    assert checked == 140


def test_two_scaled_other_orientations_exact():
    """Target above (mirror) and beside (rotation): still exact and
    optimal in displacement."""
    rng = random.Random(9)
    for i in range(20):
        inst = _two_scaled_separated(rng, 1, 8, below=bool(i % 2))
        if i % 4 >= 2:  # rotate the whole instance: vertical bisector
            f = symmetry(1)
            inst = Instance(frozenset(map(f, inst.start)),
                            frozenset(map(f, inst.target)), f(inst.robot))
        r = _solve(inst)
        assert r.meta["ch2c_path"] == "exact"
        assert r.counters["tile_displacement"] == _lsa(inst.start,
                                                       inst.target)


def test_seed_pairing_not_better_than_flow_in_displacement():
    rng = random.Random(4)
    for _ in range(15):
        inst = _two_scaled_separated(rng, 2, 10)
        flow = _solve(inst, pairing="flow")
        seed = _solve(inst, pairing="seed")
        assert (seed.counters["tile_displacement"]
                >= flow.counters["tile_displacement"])


def test_seed_pairing_quadratic_example():
    """§2.6: two tiles above β on the left half, one on the right; the
    mirrored target. Sorted pairing carries nothing sideways."""
    w = 8
    hs = {(x, y) for x in range(w) for y in range(2 if x < w // 2 else 1)}
    hs = {(x, y + 10) for x, y in hs} | {(x, 9) for x in range(w)}
    ht = {(x, 20 - y) for x, y in hs}
    ht = shift(ht, 0, -30)
    inst = Instance(frozenset(hs), frozenset(ht), (0, 9))
    m = l1_separated(inst.start, inst.target)
    flow = _solve(inst, pairing="flow")
    seed = _solve(inst, pairing="seed")
    assert flow.counters["tile_displacement"] == m
    assert seed.counters["tile_displacement"] > m


def test_non_two_scaled_falls_back_and_records_it():
    inst = next(i for i in special_instances() if i.name == "comb-sep")
    r = _solve(inst)
    assert r.meta["ch2c_path"] == "fallback"
    assert r.meta["fallback_phases"]
    r2 = _solve(inst, exact="never")
    assert r2.meta["ch2c_path"] == "fallback"


# ------------------------------------------------------------ strategy
def _goblet() -> Instance:
    """A U on a central stem (2-scaled): the two arms are separate free
    components, so all_at_once makes the robot cross between them."""
    g = ({(3, y) for y in range(4)} | {(x, 4) for x in range(7)}
         | {(0, y) for y in range(5, 8)} | {(6, y) for y in range(5, 8)})
    t = {(x, y) for x in range(4) for y in range(4)} | {(4, 0)}
    return Instance(frozenset(scale_cells(g)),
                    frozenset(shift(scale_cells(t), 0, -14)), (6, 0),
                    name="goblet")


def test_all_at_once_differs_only_in_empty_moves():
    inst = _goblet()
    for base in ("start-bottom", "target-top", "mid"):
        a = _solve(inst, strategy="one_by_one", base=base)
        b = _solve(inst, strategy="all_at_once", base=base)
        assert a.meta["ch2c_path"] == b.meta["ch2c_path"] == "exact"
        for k in ("move_loaded", "pickup", "dropoff", "tile_displacement"):
            assert a.counters[k] == b.counters[k], (base, k)
        pa, pb = a.meta["phases"]["I"], b.meta["phases"]["I"]
        for k in ("move_loaded", "pickup", "dropoff"):
            assert pa[k] == pb[k]
    a = _solve(inst, strategy="one_by_one", base="start-bottom")
    b = _solve(inst, strategy="all_at_once", base="start-bottom")
    assert (a.meta["phases"]["I"]["move_empty"]
            != b.meta["phases"]["I"]["move_empty"])
    assert a.schedule != b.schedule


def test_strategies_same_displacement_on_two_scaled():
    rng = random.Random(8)
    for _ in range(15):
        inst = _two_scaled_separated(rng, 2, 10)
        a = _solve(inst, strategy="one_by_one")
        b = _solve(inst, strategy="all_at_once")
        assert (a.counters["tile_displacement"]
                == b.counters["tile_displacement"])


def test_same_sweep_verifies_and_changes_only_empty_moves():
    """sweep="same" (the seed's fixed-direction shifts) gives verified
    schedules; on the exact path only the walking differs, and on the
    goblet it makes the robot walk back (more empty moves)."""
    rng = random.Random(15)
    exact = 0
    for _ in range(12):
        inst = _two_scaled_separated(rng, 2, 10)
        a = _solve(inst)
        b = _solve(inst, sweep="same")
        assert b.params["sweep"] == "same"
        assert verify(inst, b.schedule).ok
        if a.meta["ch2c_path"] == b.meta["ch2c_path"] == "exact":
            exact += 1
            for k in ("move_loaded", "pickup", "dropoff",
                      "tile_displacement"):
                assert a.counters[k] == b.counters[k], k
    assert exact >= 6
    inst = _goblet()
    for strategy in ("one_by_one", "all_at_once"):
        a = _solve(inst, strategy=strategy, base="start-bottom")
        b = _solve(inst, strategy=strategy, base="start-bottom",
                   sweep="same")
        assert (b.meta["phases"]["I"]["move_empty"]
                > a.meta["phases"]["I"]["move_empty"]), strategy
    with pytest.raises(ValueError, match="sweep"):
        solve(inst, "ch2c", sweep="sideways")


def test_sweep_reaches_the_cli(tmp_path, capsys):
    import json

    from experiments.cli import main
    from instances.io import write_instance

    path = tmp_path / "g.json"
    write_instance(path, _goblet())
    out = tmp_path / "s.json"
    assert main(["solve", str(path), "-a", "ch2c", "--param", "sweep=same",
                 "-o", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["params"]["sweep"] == "same"
    out2 = tmp_path / "s2.json"
    assert main(["solve", str(path), "-a", "ch2c", "-o", str(out2)]) == 0
    assert json.loads(out2.read_text())["params"]["sweep"] == "alternate"
    assert d["operations"] != json.loads(out2.read_text())["operations"]
    assert main(["solve", str(path), "-a", "ch2c", "--param",
                 "sweep=diagonal", "-o", str(tmp_path / "x.json")]) == 2
    assert not (tmp_path / "x.json").exists()
    capsys.readouterr()


# ------------------------------------------------------------ bisectors
def test_bisector_choice_and_best():
    rng = random.Random(6)
    for _ in range(25):
        inst = random_instance(rng.randint(2, 25), rng, "bisectors")
        auto = _solve(inst)
        assert auto.meta["case"] == "bisectors"
        gaps = auto.meta["box_gaps"]
        want = ("horizontal" if gaps["vertical"] <= gaps["horizontal"]
                else "vertical")
        assert auto.meta["bisector"] == want
        h = _solve(inst, bisector="horizontal")
        v = _solve(inst, bisector="vertical")
        assert h.meta["bisector"] == "horizontal"
        assert v.meta["bisector"] == "vertical"
        best = _solve(inst, bisector="best")
        assert best.cost == min(h.cost, v.cost)


def test_vertical_case_uses_rotation():
    rng = random.Random(12)
    s = random_polyomino(15, rng)
    t = shift(random_polyomino(15, rng), 30, 0)
    inst = Instance(frozenset(s), frozenset(t))
    r = _solve(inst)
    if r.meta["case"] == "vertical":
        assert r.meta["symmetry"] == _SIG_RIGHT


# ------------------------------------------------------------ pieces
def test_reverse_ops_is_a_valid_backward_schedule():
    rng = random.Random(1)
    for _ in range(30):
        inst = random_instance(rng.randint(2, 15), rng, "any")
        r = _solve(inst)
        first, rev = reverse_ops(inst.robot, r.schedule.operations)
        back = Instance(inst.target, inst.start, first)
        v = verify(back, Schedule(first, tuple(rev)))
        assert v.ok, v.reason
        assert v.counters["move_loaded"] == r.counters["move_loaded"]
        assert v.counters["tile_displacement"] == r.counters[
            "tile_displacement"]
        # with a mirror map
        mu = symmetry(6)
        first_m, rev_m = reverse_ops(inst.robot, r.schedule.operations, mu)
        back_m = Instance(frozenset(map(mu, inst.target)),
                          frozenset(map(mu, inst.start)), first_m)
        assert verify(back_m, Schedule(first_m, tuple(rev_m))).ok


def test_removable_agrees_with_articulation_points():
    rng = random.Random(13)
    for _ in range(60):
        cells = random_polyomino(rng.randint(2, 40), rng)
        cut = articulation_points(cells)
        for c in cells:
            assert removable(cells, c, 10**6) == (c not in cut)
            if removable(cells, c, 3):  # a small budget may only say no
                assert is_connected(cells - {c})


def test_deterministic():
    rng = random.Random(21)
    for _ in range(10):
        inst = random_instance(rng.randint(2, 35), rng, "any")
        a = _solve(inst, seed=1)
        b = _solve(inst, seed=2)
        assert a.schedule == b.schedule
        assert a.counters == b.counters


def test_time_limit_gives_timeout_without_schedule():
    rng = random.Random(17)
    s = random_polyomino(300, rng)
    t = shift(random_polyomino(300, rng), 0, -60)
    inst = Instance(frozenset(s), frozenset(t))
    r = solve(inst, "ch2c", time_limit=0.0)
    assert r.status == Status.TIMEOUT
    assert r.schedule is None
    assert _solve(inst, time_limit=60.0).status == Status.FEASIBLE


def test_large_gap_and_far_offsets():
    rng = random.Random(23)
    for _ in range(6):
        s = random_polyomino(rng.randint(2, 30), rng)
        t = shift(random_polyomino(len(s), rng), rng.randint(-40, 40),
                  -rng.randint(40, 80))
        _solve(Instance(frozenset(s), frozenset(t)))


# ------------------------------------------------------------ obstacles
def _ell_pair(obstacles) -> Instance:
    """A 2-scaled L above a 2-scaled bar (horizontal bisector only)."""
    return Instance(frozenset(scale_cells({(0, 5), (1, 5), (1, 6)})),
                    frozenset(scale_cells({(0, 0), (1, 0), (2, 0)})),
                    obstacles=frozenset(obstacles), name="ell-pair")


def test_obstacles_clear_of_the_histograms_solve():
    for obst in ([(40, 40)], [(-3, 3), (9, -2), (2, 14)]):
        inst = _ell_pair(obst)
        r = _solve(inst)
        assert verify(inst, r.schedule).ok
        assert r.meta["obstacles"] == {"base": "target-top", "blocked": []}


def test_obstacle_in_the_preferred_area_picks_another_base():
    # (4, 7) is dropped onto with base start-bottom only.
    inst = _ell_pair([(4, 7)])
    r = _solve(inst, base="start-bottom")
    assert verify(inst, r.schedule).ok
    assert r.meta["obstacles"]["base"] != "start-bottom"
    blocked = r.meta["obstacles"]["blocked"]
    assert [b[2] for b in blocked] == ["start-bottom"]
    assert blocked[0][3] == [4, 7]
    assert not any(op.kind == "dropoff" and op.cell == (4, 7)
                   for op in r.schedule.operations)


def test_obstacle_in_the_way_fails_cleanly():
    inst = _ell_pair([(0, 3)])  # every plan lowers column 0 through it
    r = solve(inst, "ch2c")
    assert r.status == Status.FAILED and r.schedule is None
    assert r.meta["reason"] == "obstacle_in_histogram_area"
    assert len(r.meta["blocked"]) == 3  # one axis, three base rows
    r = solve(inst, "ch2c", bisector="best")
    assert r.status == Status.FAILED and r.schedule is None
