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
The seed used Concorde. Here the tour is solved first as a symmetric TSP
on the 2n + 1 nodes (node 0 joined to every node at cost 0, start–target
edges at cost d, no start–start or target–target edges: a Hamiltonian
cycle of that graph alternates and so is the seed's tour) by the
Dantzig–Fulkerson–Johnson model in HiGHS, with subtour cuts added until
the solution is one cycle (:func:`_dfj`: exact, proven optimal when it
finishes); if that does not finish in its share of the time, CP-SAT
``add_circuit`` on the directed model below gets the rest. Use
:func:`scaled_time_limit` for a limit that grows with n.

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

#: :func:`scaled_time_limit`: ``min(cap, max(floor, n² / per))`` seconds.
TIME_PER_N2 = 400.0
TIME_FLOOR = 2.0
TIME_CAP = 60.0


def scaled_time_limit(n: int, *, per: float = TIME_PER_N2,
                      floor: float = TIME_FLOOR, cap: float = TIME_CAP
                      ) -> float:
    """A time limit for :func:`tsp_paper` that grows with n:
    ``min(cap, max(floor, n²/per))`` (2 s up to n = 28, 25 s at n = 100,
    the 60 s cap from n = 155)."""
    return float(min(cap, max(floor, n * n / per)))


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
    method: str = "cpsat"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (pairs as ``[[sx, sy], [tx, ty]]`` lists)."""
        return {"value": self.value, "tour_length": self.tour_length,
                "n": self.n, "status": self.status, "bound": self.bound,
                "gap": self.gap, "method": self.method,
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


def _dfj(starts: list[Cell], targets: list[Cell], time_limit: float
         ) -> tuple[list[int] | None, float, bool]:
    """The symmetric tour by DFJ in HiGHS (``scipy.optimize.milp``):
    degree 2 at every node, subtour-elimination rows ``Σ_{e ⊆ C} x_e ≤
    |C| − 1`` for every component C of the current solution, first on the
    LP relaxation (components of its support), then on integer solutions,
    each MIP solved with zero gap. Returns ``(node order without 0 or
    None, lower bound on the tour length, proven)``; the node numbering is
    :func:`tsp_paper`'s."""
    import time

    import numpy as np
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix, csr_matrix, vstack
    from scipy.sparse.csgraph import connected_components

    t0 = time.perf_counter()
    n = len(starts)
    nn = 2 * n + 1
    si, tj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    si, tj = si.ravel(), tj.ravel()
    sx = np.array([c[0] for c in starts])
    sy = np.array([c[1] for c in starts])
    tx = np.array([c[0] for c in targets])
    ty = np.array([c[1] for c in targets])
    eu = np.concatenate([np.zeros(2 * n, int), 1 + si])
    ev = np.concatenate([1 + np.arange(n), 1 + n + np.arange(n), 1 + n + tj])
    w = np.concatenate([np.zeros(2 * n),
                        np.abs(sx[si] - tx[tj]) + np.abs(sy[si] - ty[tj])])
    m = len(w)
    deg = coo_matrix((np.ones(2 * m), (np.concatenate([eu, ev]),
                                       np.tile(np.arange(m), 2))),
                     shape=(nn, m)).tocsr()
    cuts: list[csr_matrix] = []
    rhs: list[float] = []
    bound = 0.0

    def solve(integral: bool):
        cons = [LinearConstraint(deg, 2, 2)]
        if cuts:
            cons.append(LinearConstraint(vstack(cuts), -np.inf,
                                         np.array(rhs)))
        left = time_limit - (time.perf_counter() - t0)
        if left <= 0.05:
            return None
        return milp(w, constraints=cons, bounds=Bounds(0, 1),
                    integrality=np.ones(m) if integral else None,
                    options={"time_limit": left, "mip_rel_gap": 0.0,
                             "presolve": True})

    def components(sel) -> tuple[int, Any]:
        g = csr_matrix((np.ones(int(sel.sum())), (eu[sel], ev[sel])),
                       shape=(nn, nn))
        return connected_components(g, directed=False)

    def add_cuts(k: int, lab) -> None:
        for c in range(k):
            inside = lab == c
            cuts.append(csr_matrix(
                (inside[eu] & inside[ev]).astype(float)[None, :]))
            rhs.append(float(inside.sum() - 1))

    def fractional_cuts(x) -> bool:
        """Violated subtour rows among the components of ``x > t`` for a
        few thresholds t (a cheap heuristic separation on the LP)."""
        added = False
        seen: set[bytes] = set()
        for t in (1e-6, 0.3, 0.5, 0.7, 0.9):
            k, lab = components(x > t)
            if k == 1:
                continue
            for c in range(k):
                inside = lab == c
                size = int(inside.sum())
                sig = inside.tobytes()
                if size < 2 or size >= nn or sig in seen:
                    continue
                seen.add(sig)
                sel = inside[eu] & inside[ev]
                if x[sel].sum() > size - 1 + 1e-6:
                    cuts.append(csr_matrix(sel.astype(float)[None, :]))
                    rhs.append(float(size - 1))
                    added = True
        return added

    for integral in (False, True):
        while True:
            r = solve(integral)
            if r is None or r.status != 0:  # time limit (or a failure)
                return None, bound, False
            bound = max(bound, float(r.fun))
            if not integral:
                if not fractional_cuts(r.x):
                    break
                continue
            k, lab = components(r.x > 0.5)
            if k == 1:
                break
            add_cuts(k, lab)
        if not integral:
            continue
        # One Hamiltonian cycle: read it from node 0 towards a start.
        x = r.x > 0.5
        adj: dict[int, list[int]] = {v: [] for v in range(nn)}
        for a, b in zip(eu[x], ev[x], strict=True):
            adj[int(a)].append(int(b))
            adj[int(b)].append(int(a))
        order: list[int] = []
        prev, node = 0, min(v for v in adj[0] if v <= n)
        while node != 0:
            order.append(node)
            nxt = adj[node][0] if adj[node][0] != prev else adj[node][1]
            prev, node = node, nxt
        return order, float(round(r.fun)), True
    return None, bound, False  # pragma: no cover


def tsp_paper(instance: Instance, time_limit: float = 10.0,
              num_workers: int = 1, *, neighbours: int | None = None,
              seed: int = 0, method: str = "auto",
              dfj_share: float = 0.7) -> TSPBaseline:
    """Solve the seed's TSP baseline: DFJ in HiGHS, then CP-SAT.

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
    method : str
        ``"auto"``: :func:`_dfj` for ``dfj_share`` of the limit (full arc
        set only), then CP-SAT for the rest when DFJ did not finish;
        ``"dfj"`` or ``"cpsat"`` alone.

    Returns
    -------
    TSPBaseline
        ``status = "optimal"`` only when CP-SAT proves the (full) tour
        optimal, with ``relative_gap_limit = 0``.
    """
    import time

    t0 = time.perf_counter()
    if method not in ("auto", "dfj", "cpsat"):
        raise ValueError(f"method must be auto, dfj or cpsat, not "
                         f"{method!r}")
    starts = sorted(instance.start, key=lambda c: (c[1], c[0]))
    targets = sorted(instance.target, key=lambda c: (c[1], c[0]))
    n = len(starts)
    if neighbours is None and n > FULL_ARCS_MAX_N:
        neighbours = 12
    restricted = neighbours is not None and neighbours < n
    greedy = _greedy(starts, targets)

    def cell(node: int) -> Cell:
        return starts[node - 1] if node <= n else targets[node - 1 - n]

    dfj_bound = 0.0
    if method != "cpsat" and not restricted:
        share = 1.0 if method == "dfj" else dfj_share
        order, dfj_bound, proven = _dfj(starts, targets,
                                        share * float(time_limit))
        if order is not None and proven:
            pairs = tuple((cell(order[k]), cell(order[k + 1]))
                          for k in range(0, len(order), 2))
            return TSPBaseline(value=dfj_bound - 2 * n,
                               tour_length=dfj_bound, n=n,
                               status="optimal", bound=dfj_bound - 2 * n,
                               gap=0.0, pairs=pairs, method="dfj")
        if method == "dfj":
            length = float(sum(manhattan(cell(a), cell(b))
                               for a, b in itertools.pairwise(greedy)))
            pairs = tuple((cell(greedy[k]), cell(greedy[k + 1]))
                          for k in range(0, len(greedy), 2))
            lo = min(dfj_bound, length)
            return TSPBaseline(value=length - 2 * n, tour_length=length,
                               n=n, status="feasible", bound=lo - 2 * n,
                               gap=(length - lo) / length if length else 0.0,
                               pairs=pairs, method="dfj")
    time_limit = max(0.1, float(time_limit) - (time.perf_counter() - t0))
    cycle = [0, *greedy, 0]
    hint_arcs = set(itertools.pairwise(cycle))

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
        tour_bound = min(max(tour_bound, dfj_bound), length)
        optimal = optimal or length - tour_bound < 0.5  # integer lengths
        bound = tour_bound - 2 * n
        gap = 0.0 if optimal or length == 0 else (
            (length - tour_bound) / length)
    return TSPBaseline(value=length - 2 * n, tour_length=length, n=n,
                       status="optimal" if optimal else "feasible",
                       bound=bound, gap=gap, pairs=pairs,
                       method="cpsat" if method == "cpsat" else "dfj+cpsat")
