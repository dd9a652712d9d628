"""The seed paper's TSP baseline (ALGORITHMS.md §5) — a baseline, *not* a
lower bound.

The seed compares its planners against an alternating tour pickup₁ →
dropoff₁ → pickup₂ → … → dropoff_n over Manhattan distances, with an
auxiliary node joined to every start cell (out) and every target cell (in)
at cost 0, and reports the tour length minus 2n ("the robot can pick up
and drop tiles in adjacent cells without moving"). The robot start is
ignored. Here: node 0 is the auxiliary node, nodes 1..n the start tiles,
n+1..2n the target tiles (a cell of S ∩ T gives one node of each kind:
the seed's literal reading, ALGORITHMS.md §9 item 8); arcs 0 → start and
target → 0 cost 0, start → target and target → start cost d; there are
no start → start or target → target arcs, which encodes the alternation.
The tour is solved with CP-SAT ``add_circuit`` (the seed used Concorde).

*Not a lower bound [S]/[P].* Caterpillar: S = (0,0),(0,1),(0,2), T =
(0,−4),(0,−5),(0,−6), robot (0,0) gives ``tsp_paper = 28 − 6 = 22`` while
OPT = 19 (relaying the top tile below the bottom six times). Never put it
into :data:`lower_bounds.BOUNDS` or ``lower_bound``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

from ortools.sat.python import cp_model

from instances.geometry import Cell, manhattan
from instances.instance import Instance

#: Above this n the arc set is restricted (see :func:`tsp_paper`).
FULL_ARCS_MAX_N = 200


@dataclass(frozen=True)
class TSPBaseline:
    """The seed's baseline and how it was solved.

    ``value = tour_length − 2n``; ``status`` is ``"optimal"`` (CP-SAT proved
    the tour optimal) or ``"feasible"``; ``bound`` is a proven lower bound
    on ``value`` (CP-SAT's best objective bound − 2n; ``None`` when the arc
    set was restricted); ``gap = (tour_length − tour bound)/tour_length``
    (0 when optimal; ``None`` without a bound). ``pairs`` lists the tour's
    (start cell, target cell) pairs in order.
    """

    value: float
    tour_length: float
    n: int
    status: str
    bound: float | None
    gap: float | None
    pairs: tuple[tuple[Cell, Cell], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (pairs as ``[[sx, sy], [tx, ty]]`` lists)."""
        return {"value": self.value, "tour_length": self.tour_length,
                "n": self.n, "status": self.status, "bound": self.bound,
                "gap": self.gap,
                "pairs": [[list(p), list(q)] for p, q in self.pairs]}


def _greedy(starts: list[Cell], targets: list[Cell]) -> list[int]:
    """Nearest-neighbour alternating tour as a node sequence (without 0)."""
    n = len(starts)
    free_s = set(range(n))
    free_t = set(range(n))
    seq: list[int] = []
    here: Cell | None = None
    while free_s:
        if here is None:
            i = min(free_s)
        else:
            i = min(free_s, key=lambda k: (manhattan(here, starts[k]), k))
        free_s.remove(i)
        j = min(free_t, key=lambda k: (manhattan(starts[i], targets[k]), k))
        free_t.remove(j)
        seq += [1 + i, 1 + n + j]
        here = targets[j]
    return seq


def tsp_paper(instance: Instance, time_limit: float = 10.0,
              num_workers: int = 1, *, neighbours: int | None = None,
              seed: int = 0) -> TSPBaseline:
    """Solve the seed's TSP baseline with CP-SAT ``add_circuit``.

    Parameters
    ----------
    instance : Instance
    time_limit : float
        CP-SAT ``max_time_in_seconds``.
    num_workers : int
        CP-SAT workers (1 plus ``seed`` for reproducible runs).
    neighbours : int, optional
        Keep only each node's ``neighbours`` nearest opposite-kind arcs (in
        both directions) plus the greedy tour's arcs. Default: all arcs for
        n ≤ :data:`FULL_ARCS_MAX_N`, 12 beyond. A restricted model is a
        heuristic for the full tour: status ``"feasible"``, bound ``None``.
    seed : int
        CP-SAT ``random_seed``.

    Returns
    -------
    TSPBaseline
        ``status = "optimal"`` only when CP-SAT proves the (full) tour
        optimal, with ``relative_gap_limit = 0``.
    """
    starts = sorted(instance.start, key=lambda c: (c[1], c[0]))
    targets = sorted(instance.target, key=lambda c: (c[1], c[0]))
    n = len(starts)
    if neighbours is None and n > FULL_ARCS_MAX_N:
        neighbours = 12
    restricted = neighbours is not None and neighbours < n
    greedy = _greedy(starts, targets)
    cycle = [0, *greedy, 0]
    hint_arcs = set(itertools.pairwise(cycle))

    def cell(node: int) -> Cell:
        return starts[node - 1] if node <= n else targets[node - 1 - n]

    pairs_st: set[tuple[int, int]] = set()
    for i in range(n):
        if restricted:
            near_t = sorted(range(n), key=lambda k: (
                manhattan(starts[i], targets[k]), k))[:neighbours]
            near_s = sorted(range(n), key=lambda k: (
                manhattan(targets[i], starts[k]), k))[:neighbours]
            pairs_st.update((i, k) for k in near_t)
            pairs_st.update((k, i) for k in near_s)
        else:
            pairs_st.update((i, k) for k in range(n))
    arcs_nodes: set[tuple[int, int]] = set()
    for i, j in pairs_st:
        arcs_nodes.add((1 + i, 1 + n + j))
        arcs_nodes.add((1 + n + j, 1 + i))
    arcs_nodes |= {a for a in hint_arcs if a[0] != 0 and a[1] != 0}
    model = cp_model.CpModel()
    arcs = []
    obj = []
    lits: dict[tuple[int, int], cp_model.IntVar] = {}
    for k in range(1, n + 1):
        for a in ((0, k), (n + k, 0)):
            lits[a] = model.new_bool_var(f"a{a[0]}_{a[1]}")
            arcs.append((a[0], a[1], lits[a]))
    for a in sorted(arcs_nodes):
        lit = model.new_bool_var(f"a{a[0]}_{a[1]}")
        lits[a] = lit
        arcs.append((a[0], a[1], lit))
        w = manhattan(cell(a[0]), cell(a[1]))
        if w:
            obj.append(w * lit)
    model.add_circuit(arcs)
    model.minimize(sum(obj))
    for a, lit in lits.items():
        model.add_hint(lit, a in hint_arcs)
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = float(time_limit)
    solver.parameters.num_workers = int(num_workers)
    solver.parameters.random_seed = int(seed)
    solver.parameters.relative_gap_limit = 0.0
    solver.parameters.absolute_gap_limit = 0.0
    # The circuit's LP relaxation gives the bound; without it even 29-node
    # Manhattan tours can take seconds to prove (measured: 8.7 s → 0.04 s).
    solver.parameters.linearization_level = 2
    status = solver.solve(model)
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        succ = {a[0]: a[1] for a, lit in lits.items()
                if solver.boolean_value(lit)}
        order = []
        node = succ[0]
        while node != 0:
            order.append(node)
            node = succ[node]
        length = float(round(solver.objective_value))
        tour_bound = float(solver.best_objective_bound)
        optimal = status == cp_model.OPTIMAL and not restricted
    else:  # no solution within the limit: report the greedy tour
        order = greedy
        length = float(sum(manhattan(cell(a), cell(b))
                           for a, b in itertools.pairwise(order)))
        tour_bound = 0.0
        if status == cp_model.UNKNOWN:
            tour_bound = max(0.0, float(solver.best_objective_bound))
        optimal = False
    pairs = tuple((cell(order[k]), cell(order[k + 1]))
                  for k in range(0, len(order), 2))
    if restricted:
        bound = gap = None
    else:
        tour_bound = min(tour_bound, length)
        bound = tour_bound - 2 * n
        gap = 0.0 if optimal or length == 0 else (
            (length - tour_bound) / length)
    return TSPBaseline(value=length - 2 * n, tour_length=length, n=n,
                       status="optimal" if optimal else "feasible",
                       bound=bound, gap=gap, pairs=pairs)
