"""MWPMexpand (heuristics.mwpm): verified or honestly failed, fallback,
determinism, the incremental matching, obstacles.

Every schedule goes through solvers.registry.solve (verifier replay).
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from shapes import random_instance, special_instances
from test_glc import free_reachable, random_obstacles

from heuristics.local import IncrementalAssignment
from heuristics.mwpm import REASONS
from instances.geometry import manhattan
from instances.result import Status
from solvers.registry import solve

KINDS = ("separated", "bisectors", "overlap")


def check(res, inst):
    assert "internal error" not in str(res.meta.get("reason")), res.meta
    if inst.start == inst.target:
        assert res.status is Status.OPTIMAL
    elif res.status is Status.FEASIBLE:
        assert res.schedule is not None and res.cost is not None
        assert res.meta["transfers"] <= res.meta["initial_matching"]
    else:
        assert res.status is Status.FAILED, res.meta
        assert res.schedule is None and res.cost is None
        assert res.meta["reason"] in REASONS
        assert res.meta["transfers_before_failure"] >= 0
        assert 0 <= res.meta["tiles_placed"] < inst.n


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("mode", ["literal", "scan"])
def test_mwpm_valid_or_failed(kind, mode):
    rng = random.Random(f"mwpm-{kind}-{mode}")
    failed = 0
    for _ in range(100):
        inst = random_instance(rng.randint(2, 30), rng, kind)
        res = solve(inst, "mwpm", mode=mode)
        check(res, inst)
        failed += res.status is Status.FAILED
    assert failed < 100  # it is a planner, not a stub


@pytest.mark.parametrize("kind", KINDS)
def test_mwpm_fallback_always_solves(kind):
    rng = random.Random(f"mwpm-fb-{kind}")
    used = 0
    for _ in range(80):
        inst = random_instance(rng.randint(2, 30), rng, kind)
        plain = solve(inst, "mwpm")
        res = solve(inst, "mwpm", fallback="glc")
        assert res.status in (Status.FEASIBLE, Status.OPTIMAL), res.meta
        if plain.status is Status.FAILED:
            assert res.meta["fallback"] == "glc"
            assert res.meta["mwpm_reason"] == plain.meta["reason"]
            used += 1
        else:
            assert "fallback" not in res.meta
            assert res.schedule == plain.schedule
    assert used > 0


def test_mwpm_special_instances():
    for inst in special_instances():
        for mode in ("literal", "scan"):
            check(solve(inst, "mwpm", mode=mode), inst)
        assert solve(inst, "mwpm", fallback="glc").status in (
            Status.FEASIBLE, Status.OPTIMAL)


def test_cup_cap_trap():
    inst = next(i for i in special_instances() if i.name == "cup-cap")
    res = solve(inst, "mwpm")
    assert res.status is Status.FAILED
    assert res.meta["reason"] == "no_movable_tile"
    assert res.meta["transfers_before_failure"] == 0
    assert res.meta["tiles_placed"] == 2
    assert solve(inst, "mwpm", mode="scan").meta["reason"] == (
        "no_movable_tile")
    assert solve(inst, "glc").status is Status.FEASIBLE
    fb = solve(inst, "mwpm", fallback="glc")
    assert fb.status is Status.FEASIBLE and fb.meta["fallback"] == "glc"


def test_iteration_limit():
    rng = random.Random(5)
    inst = random_instance(15, rng, "separated")
    res = solve(inst, "mwpm", max_transfers=1)
    assert res.status is Status.FAILED
    assert res.meta["reason"] == "iteration_limit"
    assert res.meta["transfers_before_failure"] == 1


def test_mwpm_deterministic():
    rng = random.Random(9)
    for _ in range(20):
        inst = random_instance(rng.randint(2, 25), rng)
        a = solve(inst, "mwpm", seed=0, fallback="glc")
        b = solve(inst, "mwpm", seed=3, fallback="glc")
        assert a.schedule == b.schedule


def test_restricted_matching_equals_full_matching():
    """Matching only C∖T to T∖C loses nothing for a metric."""
    rng = random.Random(13)
    for _ in range(60):
        inst = random_instance(rng.randint(2, 20), rng, "overlap")
        s = sorted(inst.start)
        t = sorted(inst.target)
        full = np.array([[manhattan(a, b) for b in t] for a in s])
        out = sorted(inst.start - inst.target)
        inn = sorted(inst.target - inst.start)
        part = np.array([[manhattan(a, b) for b in inn] for a in out])
        r, c = linear_sum_assignment(full)
        v_full = full[r, c].sum()
        v_part = part[linear_sum_assignment(part)].sum() if out else 0
        assert v_full == v_part


def test_incremental_assignment_matches_scipy():
    rng = np.random.default_rng(0)
    for _ in range(150):
        k = int(rng.integers(1, 12))
        c = rng.integers(0, 10, (k, k)).astype(float)
        a = IncrementalAssignment(c)
        assert a.total() == c[linear_sum_assignment(c)].sum()
        for _ in range(2 * k):
            rows = np.nonzero(a.row_alive)[0]
            cols = np.nonzero(a.col_alive)[0]
            if not rows.size:
                break
            i = int(rng.choice(rows))
            if rng.random() < 0.5:
                a.replace_row(i, rng.integers(0, 10, k).astype(float))
            else:
                a.delete(i, int(rng.choice(cols)))
            rows = np.nonzero(a.row_alive)[0]
            cols = np.nonzero(a.col_alive)[0]
            sub = a.c[np.ix_(rows, cols)]
            opt = sub[linear_sum_assignment(sub)].sum() if rows.size else 0
            assert a.total() == opt
            assert sorted(a.col4row[rows].tolist()) == cols.tolist()


def test_compiled_augmentation_equals_numpy_reference():
    """The compiled augmenting path gives the same matching and the same
    duals, bit for bit, as the numpy reference (ties included)."""
    rng = np.random.default_rng(1)
    steps = 0
    for _ in range(60):
        k = int(rng.integers(2, 30))
        c = rng.integers(0, 6, (k, k)).astype(float)  # many ties
        a, b = IncrementalAssignment(c), IncrementalAssignment(c)
        b._augment = b._augment_numpy
        for _ in range(2 * k):
            rows = np.nonzero(a.row_alive)[0]
            if not rows.size:
                break
            i = int(rng.choice(rows))
            if rng.random() < 0.6:
                row = rng.integers(0, 6, k).astype(float)
                a.replace_row(i, row)
                b.replace_row(i, row)
            else:
                j = int(rng.choice(np.nonzero(a.col_alive)[0]))
                a.delete(i, j)
                b.delete(i, j)
            for x in ("col4row", "row4col", "u", "v"):
                assert np.array_equal(getattr(a, x), getattr(b, x)), x
            steps += 1
    assert steps > 500


def test_mwpm_obstacles():
    rng = random.Random("mwpm-obstacles")
    for _ in range(80):
        inst = random_instance(rng.randint(2, 16), rng)
        inst = random_obstacles(inst, rng, rng.randint(1, 20))
        res = solve(inst, "mwpm")
        if not free_reachable(inst):
            assert res.status is Status.INFEASIBLE
            continue
        check(res, inst)
        fb = solve(inst, "mwpm", fallback="glc")
        assert fb.status in (Status.FEASIBLE, Status.OPTIMAL), fb.meta
        drops = {(o.x, o.y) for o in fb.schedule.operations
                 if o.kind == "dropoff"}
        assert not drops & inst.obstacles


def test_oracle_and_tarjan_give_the_same_result():
    rng = random.Random("mwpm-same")
    for _ in range(40):
        inst = random_instance(rng.randint(2, 30), rng)
        for mode in ("literal", "scan"):
            a = solve(inst, "mwpm", mode=mode, removal="oracle")
            b = solve(inst, "mwpm", mode=mode, removal="tarjan")
            assert a.schedule == b.schedule
            assert a.meta.get("reason") == b.meta.get("reason")


def test_matching_size_guard():
    rng = random.Random(21)
    inst = random_instance(8, rng, "separated")
    res = solve(inst, "mwpm", max_matching=3)
    assert res.status == Status.FAILED and res.schedule is None
    assert res.meta["reason"] == "matching_too_large"
    assert solve(inst, "mwpm", max_matching=8).meta.get(
        "reason") != "matching_too_large"


def test_compiled_candidate_scan_equals_the_numpy_scan():
    """_nearest_cells (MWPMexpand's obstacle-free candidate scan) returns
    the cells of the numpy scan it replaces: border cells other than ℓ
    with a tile neighbour besides ℓ, at the least distance to the target
    cell, if below w, sorted by (y, x), the first kc."""
    from heuristics.mwpm import _nearest_cells

    rng = np.random.default_rng(3)
    found = ties = 0
    for _ in range(400):
        m = int(rng.integers(0, 40))
        idx = rng.choice(100, m, replace=False)
        qa = np.stack([idx // 10, idx % 10], axis=1).astype(np.int64) - 4
        cnt = rng.integers(1, 5, m).astype(np.int64)
        ell = (int(rng.integers(-5, 6)), int(rng.integers(-5, 6)))
        if m and rng.random() < 0.3:
            ell = (int(qa[0, 0]), int(qa[0, 1]))
        t = (int(rng.integers(-8, 9)), int(rng.integers(-8, 9)))
        w = float(rng.integers(0, 12))
        kc = int(rng.integers(1, 5))
        dl = np.abs(qa - np.asarray(ell)).sum(axis=1)
        cand = qa[(dl > 0) & ~((cnt == 1) & (dl == 1))]
        want: list = []
        if len(cand):
            d = np.abs(cand - np.asarray(t)).sum(axis=1).astype(float)
            if d.min() < w:
                cells = [(int(x), int(y)) for x, y in
                         cand[d == d.min()].tolist()]
                want = sorted(cells, key=lambda c: (c[1], c[0]))[:kc]
        got = _nearest_cells(qa.reshape(-1, 2), cnt, ell[0], ell[1], t[0],
                             t[1], w, kc)
        assert [tuple(c) for c in got.tolist()] == want
        found += len(want) > 0
        ties += len(want) > 1
    assert found > 150 and ties > 30
