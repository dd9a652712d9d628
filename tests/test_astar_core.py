"""The compiled A* core (solvers.astar_core) against the Python engine
(solvers.astar._Search, the reference) and the brute force
(solvers.bfs.bfs_optimum).

Every schedule goes through ``solvers.registry.solve``, which replays it
in the verifier. Each test also checks that the compiled engine really
ran (``meta["engine"]``).
"""

from __future__ import annotations

import random

import pytest

from instances import CostModel, Instance, Status
from instances.geometry import neighbours
from solvers import astar_core
from solvers.bfs import bfs_optimum, bfs_search
from solvers.registry import solve
from tests.shapes import random_instance, special_instances

KINDS = ("separated", "bisectors", "overlap")


def _instances(count: int, nmin: int, nmax: int, seed: int
               ) -> list[Instance]:
    rng = random.Random(seed)
    return [random_instance(rng.randint(nmin, nmax), rng, KINDS[i % 3])
            for i in range(count)]


def _both(inst: Instance, cost: CostModel, opt: float | None = None,
          **params) -> float:
    """Compiled == Python == BFS (optimal, with matching bounds)."""
    return _both_result(inst, cost, opt, **params)[0]


def _both_result(inst: Instance, cost: CostModel, opt: float | None = None,
                 **params):
    """:func:`_both`, also returning the compiled engine's result."""
    if opt is None:
        opt = bfs_optimum(inst, cost=cost, max_states=3_000_000)
    assert opt is not None
    res = solve(inst, "astar", cost=cost, engine="compiled", **params)
    if inst.start == inst.target:  # solved before any engine runs
        assert res.status is Status.OPTIMAL and res.cost == opt == 0
        return opt, res
    assert res.meta["engine"] == "compiled", res.meta
    assert res.status is Status.OPTIMAL, (inst.to_dict(), res.meta)
    assert res.cost == pytest.approx(opt), inst.to_dict()
    assert res.lower_bound == pytest.approx(opt)
    ref = solve(inst, "astar", cost=cost, engine="python", **params)
    assert ref.meta["engine"] == "python"
    assert ref.status is Status.OPTIMAL and ref.cost == pytest.approx(opt)
    return opt, res


@pytest.mark.parametrize("seed", range(4))
def test_unit_cost_equals_python_and_bfs(seed: int) -> None:
    for inst in _instances(45, 2, 5, 100 + seed):
        _both(inst, CostModel.unit())


def test_unit_cost_n6() -> None:
    for inst in _instances(4, 6, 6, 7):
        _both(inst, CostModel.unit())


def test_special_instances_that_fit() -> None:
    by_name = {i.name: i for i in special_instances()}
    assert _both(by_name["caterpillar"], CostModel.unit()) == 19
    cup = by_name["cup-cap"].with_robot((0, 1))
    assert _both(cup, CostModel.unit()) == 29
    for name in ("n2-sep", "n2-overlap"):
        _both(by_name[name], CostModel.unit())


@pytest.mark.parametrize("cost", [CostModel.lam(0.5),
                                  CostModel.expensive_pickup(3),
                                  CostModel(1.0, 0.5, 0.25, 0.0)],
                         ids=["lambda0.5", "pickup3", "cheap-loaded"])
def test_weighted_costs_equal_python_and_dijkstra(cost: CostModel) -> None:
    # cheap-loaded (loaded < empty moves) exercises the q = p trips.
    for inst in _instances(24, 2, 4 if cost.pickup == 0 else 5, 11):
        _both(inst, cost)


def test_growing_tables(monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny first tables: every run grows (and rehashes) them many times
    monkeypatch.setattr(astar_core, "INIT_CAP", 8)
    monkeypatch.setattr(astar_core, "CHUNK", 7)
    for inst in _instances(12, 4, 5, 3):
        _both(inst, CostModel.unit())


def test_obstacles() -> None:
    rng = random.Random(5)
    done = 0
    while done < 15:
        inst = random_instance(rng.randint(2, 4), rng)
        occ = inst.start | inst.target
        ring = sorted({nb for c in occ for nb in neighbours(c)} - occ)
        obst = frozenset(rng.sample(ring, min(len(ring), 4)))
        inst = Instance(inst.start, inst.target, inst.robot,
                        name="obst", obstacles=obst)
        opt = bfs_optimum(inst, max_states=300_000)
        if opt is None:
            continue
        _both(inst, CostModel.unit(), opt=opt)
        done += 1


def test_initial_and_upper() -> None:
    for inst in _instances(10, 2, 5, 31):
        out = bfs_search(inst)
        assert out is not None
        opt, sched = out
        res = solve(inst, "astar", initial=sched, use_glc=False,
                    engine="compiled")
        assert res.meta["engine"] == "compiled"
        assert res.status is Status.OPTIMAL and res.cost == opt
        res = solve(inst, "astar", upper=opt, use_glc=False,
                    engine="compiled")
        assert res.meta["engine"] == "compiled"
        assert res.status is Status.OPTIMAL and res.cost == opt
        res = solve(inst, "astar", upper=opt - 1, use_glc=False,
                    engine="compiled")
        assert res.status is Status.FAILED and not res.has_schedule
        assert res.lower_bound == opt - 1


def test_no_upper_bound_falls_back() -> None:
    inst = _instances(1, 4, 4, 2)[0]
    res = solve(inst, "astar", use_glc=False)
    assert res.meta["engine"] == "python"
    assert res.meta["engine_fallback"] == "no finite upper bound"
    assert res.status is Status.OPTIMAL


def test_weighted_mode_is_bounded() -> None:
    costs = (CostModel.unit(), CostModel(1.0, 0.5, 0.25, 0.0))
    for k, inst in enumerate(_instances(30, 3, 5, 21)):
        cost = costs[k % 2]
        opt = bfs_optimum(inst, cost=cost, max_states=3_000_000)
        for decay in (1.0, 0.5):
            res = solve(inst, "astar", cost=cost, weight=2.0, decay=decay,
                        engine="compiled")
            assert res.meta["engine"] == "compiled"
            assert res.has_schedule
            assert res.cost <= 2.0 * opt + 1e-9
            assert res.lower_bound <= opt + 1e-9
            if res.status is Status.OPTIMAL:
                assert res.cost == pytest.approx(opt)


def test_warm_start_keeps_exactness() -> None:
    for inst in _instances(12, 3, 6, 51):
        opt = bfs_optimum(inst, max_states=3_000_000)
        res = solve(inst, "astar", time_limit=60.0, warm=0.5,
                    warm_weight=3.0, engine="compiled")
        assert res.meta["engine"] == "compiled"
        assert res.status is Status.OPTIMAL and res.cost == opt


def test_limits_give_valid_bound_and_schedule() -> None:
    rng = random.Random(8)
    hit = 0
    for i in range(9):
        inst = random_instance(5, rng, KINDS[i % 3])
        opt = bfs_optimum(inst, max_states=3_000_000)
        for lim in ({"max_states": 30}, {"time_limit": 0.0, "warm": 0.0}):
            res = solve(inst, "astar", engine="compiled", **lim)
            assert res.meta["engine"] == "compiled"
            assert res.status in (Status.TIMEOUT, Status.OPTIMAL)
            assert res.lower_bound is not None
            assert res.lower_bound <= opt + 1e-9
            assert res.has_schedule  # the seed, verified by solve()
            assert res.cost >= opt - 1e-9
            if res.status is Status.TIMEOUT:
                hit += 1
                assert res.meta["reason"] in ("state limit", "time limit")
    assert hit >= 3


@pytest.mark.parametrize("cost", [CostModel.unit(),
                                  CostModel.expensive_pickup(3)],
                         ids=["unit", "pickup3"])
def test_flow_lp_potential_in_the_heuristic_keeps_optimality(
        cost: CostModel) -> None:
    """With the flow LP's dual potential in h (``lp_potential=True``;
    by default it is off below seven tiles) both engines still return the
    brute-force optimum."""
    ran = 0
    for inst in _instances(7, 3, 6, 300):
        _, res = _both_result(inst, cost, lp_potential=True)
        if inst.start != inst.target:
            ran += res.meta["potential"]
    assert ran >= 5, ran


def _kernel_potential(tabs, index, inT, tiles, robot) -> float:
    """``astar_core._potential`` of the state ``(tiles, robot)``."""
    import numpy as np

    row = np.array(sorted(index[c] for c in tiles), dtype=np.int32)
    inC = np.zeros(len(index), dtype=np.int64)
    inC[row] = 1
    return astar_core._potential(row, index[robot], inT, inC, 1, tabs)


def test_compiled_potential_equals_flow_potential_value() -> None:
    """``astar_core._potential`` on the universe tables equals
    :meth:`FlowPotential.value` on random configurations and robot cells
    (cut premises included)."""
    import numpy as np

    from lower_bounds.flow_lp import flow_lp_potential

    rng = random.Random(5)
    checked = with_cuts = 0
    for inst in _instances(30, 4, 7, 400):
        pot = flow_lp_potential(inst)
        if pot is None:
            continue
        with_cuts += len(pot.cut_w) > 0
        pts = inst.start | inst.target
        xs = [p[0] for p in pts]
        ys = [p[1] for p in pts]
        cells = [(x, y) for x in range(min(xs) - 3, max(xs) + 4)
                 for y in range(min(ys) - 3, max(ys) + 4)]
        index = {c: i for i, c in enumerate(cells)}
        inT = np.array([c in inst.target for c in cells])
        tabs = astar_core._pot_tables(pot, cells, index, inT)
        for _ in range(20):
            tiles = frozenset(rng.sample(cells, inst.n))
            robot = rng.choice(sorted(tiles))
            got = _kernel_potential(tabs, index, inT, tiles, robot)
            assert got == pytest.approx(pot.value(tiles, robot), abs=1e-9)
            checked += 1
    assert checked >= 200 and with_cuts >= 3, (checked, with_cuts)


def test_compiled_potential_set_equals_its_maximum() -> None:
    """For a :class:`PotentialSet` (LPs of the start and of random
    states) the compiled kernel returns the maximum of the members'
    values, and it exceeds the first member's somewhere (so the other
    members are read, not ignored)."""
    import numpy as np

    from lower_bounds.flow_lp import flow_lp_potential, flow_lp_potentials
    from lower_bounds.state import State

    rng = random.Random(11)
    checked = above = 0
    for inst in _instances(10, 5, 7, 700):  # 16 of 16 used, 60 above
        pts = inst.start | inst.target
        xs = [p[0] for p in pts]
        ys = [p[1] for p in pts]
        cells = [(x, y) for x in range(min(xs) - 2, max(xs) + 3)
                 for y in range(min(ys) - 2, max(ys) + 3)]
        states = []
        for _ in range(2):
            tiles = frozenset(rng.sample(sorted(pts), inst.n))
            states.append(State(tiles, rng.choice(sorted(tiles)), False))
        first = flow_lp_potential(inst)
        pset = flow_lp_potentials(inst, states, first=first)
        if pset is None or len(pset.members) < 2 or first is None:
            continue
        index = {c: i for i, c in enumerate(cells)}
        inT = np.array([c in inst.target for c in cells])
        tabs = astar_core._pot_tables(pset, cells, index, inT)
        for k in range(12):
            if k < 2:
                tiles, robot = states[k].tiles, states[k].robot
            else:
                tiles = frozenset(rng.sample(cells, inst.n))
                robot = rng.choice(sorted(tiles))
            got = _kernel_potential(tabs, index, inT, tiles, robot)
            want = max(p.value(tiles, robot) for p in pset.members)
            assert got == pytest.approx(want, abs=1e-9)
            assert want == pytest.approx(pset.value(tiles, robot))
            above += want > first.value(tiles, robot) + 1e-6
            checked += 1
    assert checked >= 80 and above >= 5, (checked, above)


@pytest.mark.parametrize("cost", [CostModel.unit(),
                                  CostModel.expensive_pickup(3)],
                         ids=["unit", "pickup3"])
def test_path_potentials_keep_optimality(cost: CostModel) -> None:
    """With the potentials of the incumbent's states in h
    (``path_potentials``, forced on for these small instances, no warm
    proof) both engines still return the brute-force optimum."""
    ran = 0
    for inst in _instances(7, 4, 5, 800):
        _, res = _both_result(inst, cost, lp_potential=True,
                              path_potentials=4, warm=0)
        if inst.start != inst.target:
            ran += res.meta["potentials"] > 1
    assert ran >= 3, ran
