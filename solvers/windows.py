"""Window moves on a schedule: cut it into trips, re-solve ``w``
consecutive trips as a sub-instance, splice the result back, keep it
only when the verifier says it is strictly cheaper.

The states between trips are ``(C_k, r_k)``. One move picks a window of
``w`` consecutive trips ``[i, j)`` and re-solves the sub-instance ``C_i →
C_j`` from ``r_i`` with an injected window solver (exact A*:
:func:`solvers.astar.astar_window`), the window itself as initial upper
bound and a short time limit. The new window ends on some robot cell e;
the walk that opened trip j is replaced by a shortest walk from e on
``C_j``. Windows are drawn at random (seeded); a window size is retired
after ``3·trips`` fruitless tries in a row.

Guarantee: the schedule returned is verified and costs no more than the
input. This module imports no solver, so that A* (its warm start's
polish), :mod:`solvers.lns` and :mod:`solvers.portfolio` can all use it
without importing each other.
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from typing import Any

from heuristics.builder import shortest_path
from instances.cost import CostModel
from instances.geometry import Cell
from instances.instance import Instance, InstanceError
from instances.result import Result
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule
from instances.verify import verify

#: ``(sub_instance, cost, time_limit, initial, clock_name) -> Result``
WindowSolver = Callable[[Instance, CostModel, float, Schedule, str], Result]

_EPS = 1e-9


def boundaries(instance: Instance, ops: list[Op]
               ) -> list[tuple[int, frozenset[Cell], Cell]]:
    """``(op index, tiles, robot)`` at the start and after every dropoff."""
    tiles = set(instance.start)
    robot = instance.robot
    out = [(0, frozenset(tiles), robot)]
    for k, op in enumerate(ops):
        if op.kind == MOVE:
            robot = op.cell
        elif op.kind == PICKUP:
            tiles.discard(op.cell)
        elif op.kind == DROPOFF:
            tiles.add(op.cell)
            out.append((k + 1, frozenset(tiles), robot))
    return out


def _end_cell(start: Cell, ops: tuple[Op, ...]) -> Cell:
    for op in reversed(ops):
        if op.kind == MOVE:
            return op.cell
    return start


def splice(ops: list[Op], b_i: int, b_j: int, r_j: Cell, sub: list[Op],
           end: Cell, tiles_j: frozenset[Cell]) -> list[Op] | None:
    """``ops[:b_i] + sub + walk(end → stand of the next pickup) + rest``;
    ``r_j`` is the old robot cell at ``b_j``. None if no walk exists."""
    k = b_j
    while k < len(ops) and ops[k].kind == MOVE:
        k += 1
    if k == len(ops):  # the window ends the schedule
        return ops[:b_i] + sub
    stand = ops[k - 1].cell if k > b_j else r_j
    path = shortest_path(end, [stand], tiles_j)
    if path is None:
        return None
    walk = [Op(MOVE, x, y) for x, y in path[1:]]
    return ops[:b_i] + sub + walk + ops[k:]


def improve(instance: Instance, schedule: Schedule, cost: CostModel, *,
            deadline: float, seed: int = 0,
            sizes: tuple[int, ...] = (2, 3, 4, 6),
            window_time: float = 1.5,
            clock: Callable[[], float] = time.perf_counter,
            max_windows: int | None = None,
            grow: tuple[int, ...] = (8, 10, 12),
            solve_window: WindowSolver
            ) -> tuple[Schedule, dict[str, Any]]:
    """LNS from ``schedule`` until ``deadline`` (on ``clock``) or after
    ``max_windows`` window solves: the best verified schedule found and
    counters. ``solve_window(sub_instance, cost, time_limit, initial,
    clock)`` re-solves one window (exact A* in :mod:`solvers.astar`);
    whatever it returns is verified before it is spliced in.

    When every window size is retired, the next size of ``grow`` joins
    (with twice the window time per size step), so the time left goes to
    larger neighbourhoods instead of ending the search early."""
    rng = random.Random(seed)
    sizes = tuple(sizes)
    pending = [g for g in grow if g > max(sizes, default=0)]
    best = schedule.trimmed()
    best_cost = verify(instance, best, cost).cost
    stats: dict[str, Any] = {"windows": 0, "improved": 0,
                             "start_cost": best_cost}
    fails = dict.fromkeys(sizes, 0)
    clk = "process" if clock is time.process_time else "wall"
    while clock() < deadline:
        if max_windows is not None and stats["windows"] >= max_windows:
            break
        ops = list(best.operations)
        bounds = boundaries(instance, ops)
        trips = len(bounds) - 1
        live = [w for w in sizes if w <= trips and fails[w] < 3 * trips]
        while not live and pending and pending[0] <= trips:
            g = pending.pop(0)
            sizes += (g,)
            fails[g] = 0
            window_time *= 2
            live = [g]
            stats["grown"] = g
        if not live:
            break
        w = rng.choice(live)
        i = rng.randrange(0, trips - w + 1)
        (b_i, c_i, r_i), (b_j, c_j, r_j) = bounds[i], bounds[i + w]
        window = Schedule(r_i, tuple(ops[b_i:b_j])).trimmed()
        try:
            sub_inst = Instance(c_i, c_j, r_i, name="lns-window",
                                obstacles=instance.obstacles)
        except InstanceError:
            fails[w] += 1
            continue
        win_cost = verify(sub_inst, window, cost).cost
        left = deadline - clock()
        if left <= 0:
            break
        res = solve_window(sub_inst, cost, min(window_time, left), window,
                           clk)
        stats["windows"] += 1
        sub = res.schedule.trimmed() if res.schedule is not None else None
        if sub is None:
            fails[w] += 1
            continue
        v_sub = verify(sub_inst, sub, cost)
        if not v_sub.ok or v_sub.cost >= win_cost - _EPS:
            fails[w] += 1
            continue
        new_ops = splice(ops, b_i, b_j, r_j, list(sub.operations),
                         _end_cell(r_i, sub.operations), c_j)
        if new_ops is None:
            fails[w] += 1
            continue
        if clock() >= deadline:
            break  # no time left to verify the splice: keep the best
        cand = Schedule(instance.robot, tuple(new_ops))
        v = verify(instance, cand, cost)
        if v.ok and v.cost < best_cost - _EPS:
            best, best_cost = cand.trimmed(), v.cost
            stats["improved"] += 1
            fails = dict.fromkeys(sizes, 0)
        else:
            fails[w] += 1
    stats["final_cost"] = best_cost
    return best, stats
