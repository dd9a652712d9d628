"""The compiled A* kernels equal their reference implementations."""

from __future__ import annotations

import random

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from instances.cost import CostModel
from instances.jit import HAVE_NUMBA
from lower_bounds.moment import moment_value, travel_moves
from solvers import astar_kernels as K
from solvers.astar import TripMetric

COSTS = [CostModel.unit(), CostModel(0.5, 2.0, 1.0, 3.0),
         CostModel(2.0, 0.25, 0.5, 0.0), CostModel(1.0, 1.0, 0.0, 0.0)]


def _cells(rng: random.Random, k: int, span: int) -> np.ndarray:
    return np.array([(rng.randint(-span, span), rng.randint(-span, span))
                     for _ in range(k)], dtype=np.int64).reshape(k, 2)


@pytest.mark.parametrize("cost", COSTS)
def test_trip_L_and_matching(cost: CostModel) -> None:
    L = TripMetric(cost)
    for d in range(60):
        assert K.trip_L(d, L.pd, L.ml) == pytest.approx(L(d))
    rng = random.Random(1)
    for trial in range(300):
        k = rng.randint(0, 14)
        o = _cells(rng, k, 3 + trial % 9)
        i = _cells(rng, k, 3 + trial % 9)
        got = K.matching(o, i, L.pd, L.ml)
        if k == 0:
            assert got == 0
            continue
        a = np.array([[L(abs(int(p[0] - q[0])) + abs(int(p[1] - q[1])))
                       for q in i] for p in o])
        r, c = linear_sum_assignment(a)
        assert got == pytest.approx(float(a[r, c].sum()))


def test_far_and_travel() -> None:
    rng = random.Random(2)
    for _ in range(500):
        mis = _cells(rng, rng.randint(1, 9), 6)
        rx, ry = rng.randint(-7, 7), rng.randint(-7, 7)
        ref = max(1 if (x, y) == (rx, ry) else abs(x - rx) + abs(y - ry) - 1
                  for x, y in mis.tolist())
        assert K.far_moves(mis, rx, ry) == max(ref, 0)
        target = [tuple(c) for c in _cells(rng, rng.randint(1, 6), 6)]
        xs = [c[0] for c in target]
        ys = [c[1] for c in target]
        assert K.travel(mis, rx, ry, min(xs), max(xs), min(ys), max(ys)) \
            == travel_moves((rx, ry), [tuple(c) for c in mis.tolist()],
                            target)


#: Input ranges of the moment tests: small grids, and wide ones where the
#: kernel's pruned scan (moment_kernel._grid_min) skips the most.
MOMENT_RANGES = {
    "small": dict(seed=3, trials=400, tm=60, xy=40, span=15, k=8, trav=20,
                  relaxed_every=2, int_tm=False),
    "wide": dict(seed=17, trials=600, tm=150, xy=70, span=25, k=12,
                 trav=30, relaxed_every=3, int_tm=True),
}


@pytest.mark.parametrize("grid", sorted(MOMENT_RANGES))
@pytest.mark.parametrize("cost", COSTS)
def test_moment_equals_reference(cost: CostModel, grid: str) -> None:
    # The compiled kernel (with its pruned grid scan) equals the full scan
    # of the reference, on the exact grid and with the axes relaxed.
    import lower_bounds.moment as mom

    r = MOMENT_RANGES[grid]
    rng = random.Random(r["seed"])
    for trial in range(r["trials"]):
        tm = (float(rng.randint(0, r["tm"])) if r["int_tm"] and trial % 2 == 0
              else rng.uniform(0, r["tm"]))
        X, Y = rng.randint(-r["xy"], r["xy"]), rng.randint(-r["xy"], r["xy"])
        sp = r["span"]
        lo, hi = sorted((rng.randint(-sp, sp), rng.randint(-sp, sp)))
        lo2, hi2 = sorted((rng.randint(-sp, sp), rng.randint(-sp, sp)))
        n_out, n_in = rng.randint(0, r["k"]), rng.randint(0, r["k"] + 1)
        carrying = rng.random() < 0.3
        trav = rng.randint(0, r["trav"])
        gm = 50 if trial % r["relaxed_every"] == 0 else 10**9
        old, mom.GRID_MAX = mom.GRID_MAX, gm
        try:
            ref = moment_value(tm, X, Y, (lo, hi), (lo2, hi2), n_out, n_in,
                               carrying, cost, trav)
        finally:
            mom.GRID_MAX = old
        got = K.moment(tm, X, Y, lo, hi, lo2, hi2, n_out, n_in,
                       int(carrying), cost.pickup, cost.dropoff,
                       cost.move_loaded, cost.move_empty, trav, gm)
        assert got == pytest.approx(ref, abs=1e-9)


def test_state_bounds_decodes_masks() -> None:
    rng = random.Random(4)
    cost = CostModel.unit()
    xy = np.array([(rng.randint(-9, 9), rng.randint(-9, 9))
                   for _ in range(300)], dtype=np.int64)
    for _ in range(200):
        k = rng.randint(1, 10)
        bits = rng.sample(range(300), 2 * k)
        out = sum(1 << b for b in bits[:k])
        inn = sum(1 << b for b in bits[k:])
        nb = 40
        ob = np.frombuffer(out.to_bytes(nb, "little"), np.uint8)
        ib = np.frombuffer(inn.to_bytes(nb, "little"), np.uint8)
        m, far, mo = K.state_bounds(ob, ib, xy, 0, 0, -1.0, 1.0, 1.0, 1.0,
                                    1.0, -2, 2, -3, 3, True, 10**6)
        o, i = xy[bits[:k]], xy[bits[k:]]
        assert m == pytest.approx(K.matching(o, i, 2.0, 1.0))
        assert far == K.far_moves(np.concatenate((o, i)), 0, 0)
        X = int(i[:, 0].sum() - o[:, 0].sum())
        Y = int(i[:, 1].sum() - o[:, 1].sum())
        trav = K.travel(np.concatenate((o, i)), 0, 0, -2, 2, -3, 3)
        assert mo == pytest.approx(moment_value(m, X, Y, (-2, 2), (-3, 3),
                                                k, k, False, cost, trav))
        m2, _f, _m = K.state_bounds(ob, ib, xy, 0, 0, 5.5, 1.0, 1.0, 1.0,
                                    1.0, -2, 2, -3, 3, False, 10**6)
        assert m2 == 5.5 and _m == 0.0


def test_numba_is_used() -> None:
    """The dependency is declared, so the kernels are compiled."""
    assert HAVE_NUMBA
    assert hasattr(K.moment, "signatures")
