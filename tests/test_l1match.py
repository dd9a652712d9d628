"""heuristics.l1match.L1Assignment (MWPMexpand's matching above
``sparse_above``): the grid min-cost flow's matching costs what SciPy's
dense assignment costs, the updates stay optimal, and MWPMexpand run on
it returns verified schedules."""

from __future__ import annotations

import random

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from shapes import random_instance

from heuristics.l1match import L1Assignment
from heuristics.local import IncrementalAssignment
from instances.result import Status
from solvers.registry import solve


def random_cells(rng, k, extra=0):
    """``2k + extra`` distinct cells of a random box, shifted anywhere."""
    w = int(rng.integers(1, 12))
    h = int(-(-(2 * k + extra) // w)) + int(rng.integers(0, 6))
    idx = rng.choice(w * h, 2 * k + extra, replace=False)
    cells = np.stack([idx // h, idx % h], axis=1)
    return cells + rng.integers(-20, 20, 2)


def l1(a, b):
    return np.abs(a[:, None, :] - b[None, :, :]).sum(axis=2).astype(float)


def optimum(rows, cols):
    c = l1(rows, cols)
    return c[linear_sum_assignment(c)].sum() if len(rows) else 0.0


def test_initial_matching_costs_the_dense_optimum():
    rng = np.random.default_rng(0)
    same = 0
    for _ in range(150):
        k = int(rng.integers(1, 40))
        cells = random_cells(rng, k)
        rows, cols = cells[:k], cells[k:]
        a = L1Assignment(rows, cols)
        assert a.total() == optimum(rows, cols)
        assert a.flow_cost == a.total()
        assert sorted(a.col4row.tolist()) == list(range(k))
        assert a.reduced_min() >= 0  # duals feasible, tight on pairs
        w = a.weights(np.arange(k))
        assert np.array_equal(a.u + a.v[a.col4row], w)
        # where the matching is SciPy's, the duals are the dense class's
        d = IncrementalAssignment(l1(rows, cols))
        if np.array_equal(d.col4row, a.col4row):
            same += 1
            assert np.array_equal(d.v, a.v) and np.array_equal(d.u, a.u)
    assert same > 10


def test_live_weights_equal_weights_of_the_live_rows():
    rng = np.random.default_rng(7)
    for _ in range(40):
        k = int(rng.integers(1, 40))
        cells = random_cells(rng, k)
        a = L1Assignment(cells[:k], cells[k:])
        a.row_alive[rng.random(k) < 0.3] = False
        live, w = a.live_weights()
        assert np.array_equal(live, np.nonzero(a.row_alive)[0])
        assert np.array_equal(w, a.weights(live))


@pytest.mark.parametrize("flow", ["dfs", "dinic"])
def test_both_flow_kernels_give_certified_optima(flow):
    """The depth-first sweeps and Dinic's level graphs both end at a
    minimum matching (SciPy's cost; the certificate in _solve holds, or
    it would raise), also on larger boxes where the sweeps repeat many
    times."""
    rng = np.random.default_rng(7)
    phases = 0
    for trial in range(80):
        k = int(rng.integers(1, 40)) if trial % 4 else int(
            rng.integers(100, 300))
        cells = random_cells(rng, k)
        rows, cols = cells[:k], cells[k:]
        a = L1Assignment(rows, cols, flow=flow)
        assert a.total() == optimum(rows, cols) == a.flow_cost
        assert a.reduced_min() >= 0
        phases += a.phases
    assert phases > 500


def test_rows_on_column_cells():
    """A row cell that is also a column cell (distance 0)."""
    rows = np.array([(0, 0), (3, 1), (5, 5)])
    cols = np.array([(3, 1), (0, 2), (9, 0)])
    a = L1Assignment(rows, cols)
    assert a.total() == optimum(rows, cols)
    assert a.col4row[1] == 0


def test_updates_stay_optimal():
    """replace_row and delete keep a minimum matching (cost of a fresh
    SciPy solve) and feasible, tight duals."""
    rng = np.random.default_rng(1)
    steps = 0
    for _ in range(60):
        k = int(rng.integers(2, 25))
        cells = random_cells(rng, k, extra=k)
        rows, cols, extra = cells[:k].copy(), cells[k:2 * k], cells[2 * k:]
        a = L1Assignment(rows, cols)
        for step in range(2 * k):
            live_r = np.nonzero(a.row_alive)[0]
            if not live_r.size:
                break
            i = int(rng.choice(live_r))
            if rng.random() < 0.5:
                cell = (int(extra[step % k, 0]), int(extra[step % k, 1]))
                rows[i] = cell
                a.replace_row(i, cell)
            else:
                a.delete(i, int(rng.choice(np.nonzero(a.col_alive)[0])))
            live_r = np.nonzero(a.row_alive)[0]
            live_c = np.nonzero(a.col_alive)[0]
            assert a.total() == optimum(rows[live_r], cols[live_c])
            assert sorted(a.col4row[live_r].tolist()) == live_c.tolist()
            assert a.reduced_min() >= 0
            steps += 1
    assert steps > 300


def test_augmenting_paths_equal_the_dense_kernel():
    """Started from the dense class's matching and duals, the block-
    pruned augmenting paths give the same matching and duals, bit for
    bit, after every update (ties included; blocks of side 1–8)."""
    rng = np.random.default_rng(2)
    steps = 0
    for _ in range(50):
        k = int(rng.integers(2, 50))
        cells = random_cells(rng, k, extra=k)
        rows, cols, extra = cells[:k].copy(), cells[k:2 * k], cells[2 * k:]
        d = IncrementalAssignment(l1(rows, cols))
        a = L1Assignment(rows, cols)
        a._blocks(int(rng.integers(1, 9)))
        for x in ("col4row", "row4col", "u", "v"):
            getattr(a, x)[:] = getattr(d, x)
        for step in range(2 * k):
            live_r = np.nonzero(d.row_alive)[0]
            if not live_r.size:
                break
            i = int(rng.choice(live_r))
            if rng.random() < 0.5:
                cell = (int(extra[step % k, 0]), int(extra[step % k, 1]))
                a.replace_row(i, cell)
                d.replace_row(i, l1(np.array([cell]), cols)[0])
            else:
                j = int(rng.choice(np.nonzero(d.col_alive)[0]))
                a.delete(i, j)
                d.delete(i, j)
            for x in ("col4row", "row4col", "u", "v"):
                assert np.array_equal(getattr(a, x), getattr(d, x)), x
            steps += 1
    assert steps > 500


def test_mwpm_on_the_flow_matching_is_verified():
    """sparse_above = 0: every obstacle-free run uses L1Assignment; its
    schedules pass the verifier (solve replays them), its failures are
    honest, and its initial matching cost is the dense run's."""
    rng = random.Random("l1-mwpm")
    feasible = 0
    for _ in range(40):
        inst = random_instance(rng.randint(2, 40), rng,
                               rng.choice(("separated", "overlap")))
        res = solve(inst, "mwpm", sparse_above=0, fallback="glc",
                    l1_flow=rng.choice(("dinic", "dfs")))
        dense = solve(inst, "mwpm", fallback="glc")
        if inst.start == inst.target:
            continue
        assert res.meta["matching"] == "l1_flow"
        assert dense.meta["matching"] == "dense"
        assert res.meta["initial_matching"] == dense.meta["initial_matching"]
        assert res.status in (Status.FEASIBLE, Status.OPTIMAL), res.meta
        feasible += res.meta.get("fallback") is None
    assert feasible > 10



def test_augmenting_paths_equal_the_dense_kernel_in_mwpm_runs():
    """As above on MWPMexpand's own updates, where the L1 duals leave long
    chains of zero reduced cost (ties everywhere): Boxy and Snakey runs
    with ``sparse_above=0`` whose L1 matching starts from the dense
    class's state and is compared with it after every update. The block
    skips (a block's bounds against the free column's value, its largest
    unscanned value and the current distance) must change nothing."""
    import heuristics.mwpm as mwpm_module
    from instances.cost import CostModel
    from instances.generators import boxy_family, snakey_family

    stats = {"updates": 0, "long": 0}

    class Lockstep(L1Assignment):
        def __init__(self, rows, cols, flow="dinic"):
            super().__init__(rows, cols, flow=flow)
            self.d = IncrementalAssignment(l1(rows, cols))
            self.cols = cols
            for x in ("col4row", "row4col", "u", "v"):
                getattr(self, x)[:] = getattr(self.d, x)

        def _check(self, before):
            for x in ("col4row", "row4col", "u", "v"):
                assert np.array_equal(getattr(self, x), getattr(self.d, x))
            stats["updates"] += 1
            stats["long"] += self.rows_scanned - before > 10

        def replace_row(self, i, cell):
            before = self.rows_scanned
            super().replace_row(i, cell)
            self.d.replace_row(i, l1(np.array([cell]), self.cols)[0])
            self._check(before)

        def delete(self, i, j):
            before = self.rows_scanned
            super().delete(i, j)
            self.d.delete(i, j)
            self._check(before)

    old = mwpm_module.L1Assignment
    mwpm_module.L1Assignment = Lockstep
    try:
        for fam, n, seed in ((snakey_family, 600, 0), (boxy_family, 300, 0),
                             (boxy_family, 600, 1), (snakey_family, 400, 2)):
            inst = fam(seed, tiles=n, case="horizontal")
            res = mwpm_module.mwpm(inst, cost=CostModel.unit(),
                                   sparse_above=0)
            assert res.meta["matching"] == "l1_flow"
    finally:
        mwpm_module.L1Assignment = old
    assert stats["updates"] > 1000 and stats["long"] > 50, stats
