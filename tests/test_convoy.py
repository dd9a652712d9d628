"""``convoy`` (solvers/convoy.py): valid schedules or an honest failure,
the crawl's cost on a rail, and its place in the portfolio."""

from __future__ import annotations

import random

import pytest

from experiments.best_known import _bundled
from instances import CostModel, Instance, Status, verify
from instances.generators import generate_one
from solvers.convoy import convoy_pairs
from solvers.registry import ALGORITHMS, solve
from tests.shapes import random_instance

KINDS = ("separated", "bisectors", "overlap")


def test_random_instances_valid_or_failed() -> None:
    """Every schedule passes the verifier (also under weighted costs and
    with obstacles); a failure carries its reason."""
    assert ALGORITHMS["convoy"].obstacles
    rng = random.Random(17)
    done = 0
    for k in range(150):
        inst = random_instance(rng.randint(2, 30), rng, KINDS[k % 3])
        cost = (CostModel.unit(), CostModel.expensive_pickup(3),
                CostModel.lam(0.5))[k % 3]
        res = solve(inst, "convoy", cost=cost, seed=k)
        if res.schedule is None:
            assert res.status in (Status.FAILED, Status.TIMEOUT)
            assert res.meta["reason"]
            continue
        v = verify(inst, res.schedule, cost)
        assert v.ok, v.reason
        assert abs(v.cost - res.cost) < 1e-9
        done += 1
    assert done >= 140  # it is meant to solve nearly all of them
    for k in range(20):
        inst = generate_one("snakey", 7, k, tiles=(10, 30), obstacles=0.1)
        res = solve(inst, "convoy", seed=k)
        assert res.schedule is None or verify(inst, res.schedule).ok


def test_pairs_replay_to_the_target() -> None:
    """The pair sequence alone turns S into T (each pickup on a tile,
    each dropoff on a free cell), independently of the walk planner."""
    rng = random.Random(5)
    for k in range(40):
        inst = random_instance(rng.randint(3, 25), rng, KINDS[k % 3])
        pairs, _stats = convoy_pairs(inst, seed=k)
        if pairs is None:
            continue
        tiles = set(inst.start)
        for p, q in pairs:
            assert p in tiles and q not in tiles
            tiles.remove(p)
            tiles.add(q)
        assert tiles == set(inst.target)


def test_three_tiles_crawl_along_a_rail() -> None:
    """Three tiles beside a rail of 14, moved 10 cells along it: the
    crawl costs about the carried distance (3 × 10 = 30, a hop of three
    operations moves a tile three cells), where carrying them one by one
    costs about twice that."""
    rail = {(x, 0) for x in range(14)}
    inst = Instance(rail | {(0, 1), (1, 1), (2, 1)},
                    rail | {(10, 1), (11, 1), (12, 1)}, (1, 1), name="rail")
    res = solve(inst, "convoy")
    assert res.status == Status.FEASIBLE
    glc = solve(inst, "glc")
    assert res.cost <= 36 < glc.cost


def test_cheaper_than_the_paper_on_a_separated_set() -> None:
    """On the first bundled bisector instances the convoy plan alone is
    cheaper than every paper algorithm (measured 0.76-0.91 of the
    cheapest, benchmarks/bench_convoy.py)."""
    for inst in _bundled("bisector")[:3]:
        res = solve(inst, "convoy")
        paper = [solve(inst, a, **p).cost for a, p in (
            ("glc", {}), ("ch2c", {}), ("mwpm", {"fallback": "glc"}))]
        assert res.cost < 0.95 * min(c for c in paper if c is not None)


def test_portfolio_runs_it_in_phase_one() -> None:
    inst = _bundled("bisector")[2]
    solve(inst, "convoy")  # compiled before the timed run
    res = solve(inst, "portfolio", time_limit=20, seed=1,
                neighbourhoods="compact", max_rounds=2)
    rows = [r for r in res.meta["paper"] if r["algorithm"] == "convoy"]
    assert len(rows) == 1 and rows[0]["variant"]
    assert rows[0]["cost"] is not None
    assert res.cost <= rows[0]["cost"] + 1e-9
    assert res.meta["start_cost"] == rows[0]["cost"]  # 1421 against 1749
    # a convoy start only when clearly cheaper than every other run
    alt = solve(inst, "portfolio", time_limit=20, seed=1,
                neighbourhoods="compact", max_rounds=2, convoy_margin=1.0)
    assert alt.meta["start_cost"] == min(
        r["cost"] for r in alt.meta["paper"]
        if r["algorithm"] != "convoy" and r.get("cost") is not None)
    # the paper best is over the paper's three defaults only
    paper = [r["cost"] for r in res.meta["paper"]
             if not r["variant"] and r.get("cost") is not None]
    assert res.meta["paper_best"] == min(paper)


@pytest.mark.parametrize("n", [2, 3])
def test_tiny(n: int) -> None:
    inst = Instance({(x, 0) for x in range(n)},
                    {(x, 0) for x in range(5, 5 + n)}, (0, 0), name="tiny")
    res = solve(inst, "convoy")
    assert res.schedule is None or verify(inst, res.schedule).ok


def test_portfolio_leaves_it_out_on_overlapping_boxes() -> None:
    inst = _bundled("overlapping")[2]
    res = solve(inst, "portfolio", time_limit=20, seed=1,
                neighbourhoods="compact", max_rounds=2)
    assert all(r["algorithm"] != "convoy" for r in res.meta["paper"])
    assert res.schedule is not None
