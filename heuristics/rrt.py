"""RRT* over configurations with GLC steering: a documented
reconstruction (ALGORITHMS.md §4 [R]; the IROS 2022 text was not
available).

The tree's nodes are states ``(C, r)`` between transfers (the robot is
not carrying); an edge is the exact operation sequence of a few GLC
transfers from the parent's state, so its cost includes walking. One
iteration:

1. *Sample* ``Z``: the target ``T`` with probability ``p_goal``, else ``T``
   perturbed by ``perturb`` random legal transfers (a random removable
   tile of ``Z`` moved to a random empty cell next to the rest), so every
   sample is a connected configuration of ``n`` tiles off the obstacles.
2. *Nearest* ``X``: the node minimising ``D(X.C, Z)``, the L1 matching cost
   of ``X.C∖Z`` against ``Z∖X.C`` (ties: oldest node).
3. *Steer*: at most ``steer_transfers`` GLC transfers from ``X`` toward
   ``Z`` give the new configuration ``Y.C``; a failing GLC step ends the
   steer early (no new node if nothing moved).
4. *Choose parent*: each of the ``k_near`` nodes nearest to ``Y.C`` (by
   ``D``) is steered toward ``Y.C`` with up to ``2·steer_transfers``
   transfers; the cheapest one that reaches ``Y.C`` exactly becomes the
   parent (``X`` always does).
5. *Rewire*: for those near nodes ``W`` (not ancestors of ``Y``), steer
   ``Y → W.C``; if it reaches ``W.C`` exactly and, after a walk back to
   ``W``'s robot cell, is cheaper, ``W`` is re-hung below ``Y`` and its
   subtree's costs drop by the same amount (the subtree's edges stay
   valid because ``W``'s state is unchanged).

After the budget, candidates are the cheapest tree node with ``C = T`` and
a GLC finish from each of the ``finish_candidates`` nodes nearest to
``T`` plus the root; the cheapest complete schedule is returned. The root
candidate makes the result never costlier than plain GLC [P].

Choices (ALGORITHMS.md §9, question 7): the sampler is goal-biased
perturbation; steering is GLC; "radius" is the ``k_near`` nearest nodes
under ``D``; costs use the run's cost model. ``iterations`` is the budget
(reproducible: same seed → same schedule); ``time_limit`` may cut it
short (then runs are no longer reproducible across machines).
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from heuristics.builder import Builder, PlanError
from heuristics.glc import GLCPlanner, Stuck, TimeUp, removable
from heuristics.local import schedule_stats, yx
from instances.cost import CostModel
from instances.geometry import Cell, neighbours
from instances.instance import Instance
from instances.result import Result, Status
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule


@dataclass
class _Node:
    tiles: frozenset[Cell]
    robot: Cell
    g: float
    parent: int | None
    ops: tuple[Op, ...]
    children: list[int] = field(default_factory=list)


def ops_cost(ops: tuple[Op, ...] | list[Op], cost: CostModel) -> float:
    """Weight of an operation sequence that starts without a load."""
    counters = {"move_empty": 0, "move_loaded": 0, "pickup": 0, "dropoff": 0}
    loaded = False
    for op in ops:
        if op.kind == MOVE:
            counters["move_loaded" if loaded else "move_empty"] += 1
        elif op.kind == PICKUP:
            counters["pickup"] += 1
            loaded = True
        elif op.kind == DROPOFF:
            counters["dropoff"] += 1
            loaded = False
    return cost.weigh(counters)


def matching_distance(a: frozenset[Cell], b: frozenset[Cell]) -> float:
    """L1 min-weight matching of ``a∖b`` against ``b∖a``."""
    xs = sorted(a - b, key=yx)
    ys = sorted(b - a, key=yx)
    if not xs:
        return 0.0
    pa = np.asarray(xs)
    pb = np.asarray(ys)
    c = np.abs(pa[:, None, :] - pb[None, :, :]).sum(axis=2)
    r, k = linear_sum_assignment(c)
    return float(c[r, k].sum())


def _steer(tiles: frozenset[Cell], robot: Cell, goal: frozenset[Cell],
           obstacles: frozenset[Cell], k: int
           ) -> tuple[frozenset[Cell], Cell, tuple[Op, ...]] | None:
    """Up to ``k`` GLC transfers from ``(tiles, robot)`` toward ``goal``."""
    b = Builder(tiles, robot, obstacles)
    planner = GLCPlanner(b, goal, obstacles)
    try:
        for _ in range(k):
            if not planner.step():
                break
    except (Stuck, PlanError):
        pass
    if not b.ops:
        return None
    return frozenset(b.tiles), b.robot, tuple(b.ops)


def _perturb(cells: frozenset[Cell], obstacles: frozenset[Cell],
             rng: random.Random, steps: int) -> frozenset[Cell]:
    z = set(cells)
    for _ in range(steps):
        rem = sorted(removable(z), key=yx)
        if not rem:
            break
        t = rem[rng.randrange(len(rem))]
        z.discard(t)
        free = sorted({nb for c in z for nb in neighbours(c)
                       if nb not in z and nb not in obstacles and nb != t},
                      key=yx)
        z.add(free[rng.randrange(len(free))] if free else t)
    return frozenset(z)


def rrt(instance: Instance, *, cost: CostModel,
        time_limit: float | None = None, seed: int = 0,
        iterations: int = 60, p_goal: float = 0.1, steer_transfers: int = 3,
        perturb: int = 3, k_near: int = 4,
        finish_candidates: int = 3) -> Result:
    """RRT* with GLC steering and a GLC finish (seeded, anytime).

    Parameters
    ----------
    instance : Instance
    cost : CostModel
        Edge costs and the final choice use this model.
    time_limit : float, optional
        Sampling stops at half of it; the GLC finish from the start
        always runs (the guarantee), the near-goal finishes only while
        time remains.
    seed : int
        Sampler seed; same seed and budget → same schedule.
    iterations : int
        Number of samples (the reproducible budget).
    p_goal, steer_transfers, perturb, k_near, finish_candidates
        See the module docstring.

    Returns
    -------
    Result
        ``feasible`` (GLC guarantees completion without obstacles);
        ``failed``/``infeasible`` as GLC when no candidate finishes.
    """
    params = {"iterations": iterations, "p_goal": p_goal,
              "steer_transfers": steer_transfers, "perturb": perturb,
              "k_near": k_near, "finish_candidates": finish_candidates}
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    rng = random.Random(seed)
    target = instance.target
    obstacles = instance.obstacles
    nodes = [_Node(instance.start, instance.robot, 0.0, None, ())]
    index: dict[tuple[frozenset[Cell], Cell], int] = {
        (instance.start, instance.robot): 0}
    samples = rewires = 0
    time_hit = False

    def ancestors(i: int) -> set[int]:
        out = set()
        while i is not None:
            out.add(i)
            i = nodes[i].parent  # type: ignore[assignment]
        return out

    def shift_subtree(i: int, delta: float) -> None:
        stack = [i]
        while stack:
            j = stack.pop()
            nodes[j].g += delta
            stack.extend(nodes[j].children)

    def reparent(i: int, parent: int, ops: tuple[Op, ...]) -> None:
        old = nodes[i].parent
        if old is not None:
            nodes[old].children.remove(i)
        nodes[parent].children.append(i)
        new_g = nodes[parent].g + ops_cost(ops, cost)
        delta = new_g - nodes[i].g
        nodes[i].parent = parent
        nodes[i].ops = ops
        shift_subtree(i, delta)

    # Sampling may use half of the limit; the rest is for the finishes.
    sample_end = None if time_limit is None else t0 + 0.5 * time_limit
    for _ in range(iterations):
        if sample_end is not None and time.perf_counter() > sample_end:
            time_hit = True
            break
        samples += 1
        z = (target if rng.random() < p_goal
             else _perturb(target, obstacles, rng, perturb))
        dz = [matching_distance(nd.tiles, z) for nd in nodes]
        x = int(np.argmin(dz))
        st = _steer(nodes[x].tiles, nodes[x].robot, z, obstacles,
                    steer_transfers)
        if st is None:
            continue
        y_tiles, y_robot, y_ops = st
        best = (nodes[x].g + ops_cost(y_ops, cost), x, y_robot, y_ops)
        dy = [matching_distance(nd.tiles, y_tiles) for nd in nodes]
        near = [int(i) for i in np.argsort(dy, kind="stable")[:k_near]]
        for w in near:
            if w == x or nodes[w].tiles == y_tiles:
                continue
            st2 = _steer(nodes[w].tiles, nodes[w].robot, y_tiles, obstacles,
                         2 * steer_transfers)
            if st2 is None or st2[0] != y_tiles:
                continue
            c2 = nodes[w].g + ops_cost(st2[2], cost)
            if c2 < best[0]:
                best = (c2, w, st2[1], st2[2])
        g_y, par, y_robot, y_ops = best
        key = (y_tiles, y_robot)
        if key in index:
            yi = index[key]
            if g_y < nodes[yi].g and yi not in ancestors(par):
                reparent(yi, par, y_ops)
            continue
        yi = len(nodes)
        nodes.append(_Node(y_tiles, y_robot, g_y, par, y_ops))
        nodes[par].children.append(yi)
        index[key] = yi
        anc = ancestors(yi)
        for w in near:
            if w in anc or nodes[w].tiles == y_tiles:
                continue
            st3 = _steer(y_tiles, y_robot, nodes[w].tiles, obstacles,
                         2 * steer_transfers)
            if st3 is None or st3[0] != nodes[w].tiles:
                continue
            ops = st3[2]
            if st3[1] != nodes[w].robot:
                b = Builder(st3[0], st3[1], obstacles)
                try:
                    b.walk_to([nodes[w].robot])
                except PlanError:
                    continue
                ops = ops + tuple(b.ops)
            if nodes[yi].g + ops_cost(ops, cost) < nodes[w].g - 1e-9:
                reparent(w, yi, ops)
                rewires += 1

    # Candidates: the best goal node, and GLC finishes from near-goal nodes.
    def path_ops(i: int) -> list[Op]:
        segs = []
        while i is not None:
            segs.append(nodes[i].ops)
            i = nodes[i].parent  # type: ignore[assignment]
        return [op for seg in reversed(segs) for op in seg]

    cands: list[tuple[float, int, list[Op], str]] = []
    goal_nodes = [i for i, nd in enumerate(nodes) if nd.tiles == target]
    if goal_nodes:
        gi = min(goal_nodes, key=lambda i: (nodes[i].g, i))
        cands.append((nodes[gi].g, 0, path_ops(gi), "tree"))
    dt = [matching_distance(nd.tiles, target) for nd in nodes]
    order = [int(i) for i in np.argsort(dt, kind="stable")]
    starts = [*order[:finish_candidates], 0]
    last_err: Stuck | PlanError | None = None
    ranked = list(enumerate(dict.fromkeys(starts)))
    # The root's finish (plain GLC: the completeness guarantee) runs
    # first and always; the others only while the time limit allows.
    ranked.sort(key=lambda ri: ri[1] != 0)
    for rank, i in ranked:
        nd = nodes[i]
        if nd.tiles == target:
            continue
        if i != 0 and deadline is not None and (
                time.perf_counter() > deadline):
            time_hit = True
            break
        b = Builder(nd.tiles, nd.robot, obstacles)
        try:
            GLCPlanner(b, target, obstacles).run(
                None if i == 0 else deadline)
        except TimeUp:
            time_hit = True
            continue
        except (Stuck, PlanError) as e:
            last_err = e
            continue
        ops = list(b.ops)
        cands.append((nd.g + ops_cost(ops, cost), rank + 1,
                      path_ops(i) + ops, "glc_finish"))
    meta = {"samples": samples, "nodes": len(nodes), "rewires": rewires,
            "goal_in_tree": bool(goal_nodes), "time_limit_hit": time_hit}
    if not cands:
        status = Status.FAILED
        reason = "no_candidate_finished"
        if isinstance(last_err, Stuck):
            reason = last_err.reason
            if reason == "target_unreachable":
                status = Status.INFEASIBLE
        meta["reason"] = reason
        return Result("rrt", instance.name, status, None, params=params,
                      meta=meta)
    _c, _r, ops, how = min(cands, key=lambda c: (c[0], c[1]))
    while ops and ops[-1].kind == MOVE:
        ops.pop()
    sched = Schedule(instance.robot, tuple(ops))
    meta["finished_by"] = how
    meta.update(schedule_stats(sched.operations))
    return Result("rrt", instance.name, Status.FEASIBLE, sched,
                  params=params, meta=meta)
