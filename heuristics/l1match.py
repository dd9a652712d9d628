"""A minimum-weight perfect matching under the L1 distance for thousands
of cells, without a k×k cost matrix: MWPMexpand's matching on large
obstacle-free inputs (``heuristics.mwpm``, ``sparse_above``).

:class:`L1Assignment` has the interface of
:class:`heuristics.local.IncrementalAssignment` (the same updates, the
same duals ``u, v`` with ``c[i,j] ≥ u[i] + v[j]``, tight on matched
pairs) for the cost ``c[i,j] = |x_i − x'_j| + |y_i − y'_j|`` between row
cells and column cells, computed from the coordinates wherever it is
needed, so memory is O(k).

Initial matching (exact, certified): without obstacles the L1 distance
is the shortest-path distance of the grid graph on the cells' bounding
box, so a minimum-weight perfect matching is a min-cost flow on that grid
(every row cell supplies one unit, every column cell demands one, every
grid arc costs 1 and is uncapacitated) — O(box) nodes and arcs instead
of k² pairs, solved by a compiled primal–dual method
(:func:`_grid_flow`; OR-Tools' cost-scaling ``SimpleMinCostFlow`` took
20 s / 62 s on the n = 10⁴ Boxy / Snakey grids, this 3 s / 17 s). The
flow is split into one path per row (its partner: where the path ends).
The flow's node potentials ``φ`` give duals ``u_i = −φ(s_i)``,
``v_j = φ(t_j)``. They are checked, not trusted: ``φ`` is 1-Lipschitz on
the grid, so ``u_i + v_j ≤ c[i,j]`` for all k² pairs, and every matched
pair is tight — LP duality then certifies that the matching is optimal
for the full cost matrix (a failed check raises). The duals kept are then
those the dense class would compute for the same matching (shortest
distances over columns, :func:`_column_duals`), so that where the two
classes hold the same matching they hold the same duals.

Updates (:meth:`replace_row`, :meth:`delete`) re-optimise by one shortest
augmenting path over all live columns, as the dense class does (same
arithmetic and tie rule), with the costs computed on the fly. The result
is a minimum-weight perfect matching of the same costs as the dense
class; where several exist the two may pick different ones (ties), so
MWPMexpand's schedules can differ from the dense path's, never its
matching costs.
"""

from __future__ import annotations

import numpy as np

from heuristics.local import MatchingUpdates, flip_path
from instances.jit import njit

INF = np.inf
BLOCK = 8  # side of the column tiles of the augmenting paths' bounds


@njit(cache=True)
def _decompose(Hp: int, flow: np.ndarray, row_node: np.ndarray,
               col_sorted: np.ndarray, col_start: np.ndarray,
               col4row: np.ndarray) -> bool:
    """Split a grid flow into one path per row (rows in index order):
    follow arcs with flow left until a node with an unused column
    (``col_sorted[col_start[a]:col_start[a + 1]]``, used in order) is
    reached; that column is the row's partner. ``flow`` (one row per
    node of the padded grid of :func:`_grid_flow`, directions +x, +y,
    −x, −y) is consumed. False if a path gets stuck (not a feasible
    flow)."""
    off = np.array([Hp, 1, -Hp, -1], dtype=np.int64)
    nxt = col_start[:-1].copy()
    for i in range(row_node.shape[0]):
        a = row_node[i]
        while True:
            if nxt[a] < col_start[a + 1]:
                col4row[i] = col_sorted[nxt[a]]
                nxt[a] += 1
                break
            d = 0
            while d < 4 and flow[a, d] <= 0:
                d += 1
            if d == 4:
                return False
            flow[a, d] -= 1
            a += off[d]
    return True


@njit(cache=True)
def _raise_potentials(srcs, ns, excess, flow, pi, inside, off, dist, done,
                      q, qh, qn, stats) -> bool:
    """The primal–dual step both grid flows share: a Dijkstra (bucket
    queue over the reduced costs 0, 1, 2) from the ``ns`` sources up to
    the nearest sink (distance δ), then every potential raised by
    ``min(dist, δ)``; ``dist`` and ``done`` are reset for the next call.
    False if no sink is reachable."""
    BIG = 1 << 60
    A = inside.shape[0]
    R = q.shape[1]
    for t in range(3):
        qh[t] = 0
        qn[t] = 0
    for s in range(ns):
        q[0, s] = srcs[s]
        dist[srcs[s]] = 0
    qn[0] = ns
    cur = 0
    delta = -1
    while True:
        t = cur % 3
        if qn[t] == 0:
            if qn[0] + qn[1] + qn[2] == 0:
                break
            cur += 1
            continue
        a = q[t, qh[t]]
        qh[t] = (qh[t] + 1) % R
        qn[t] -= 1
        if done[a] or dist[a] != cur:
            continue
        done[a] = True
        stats[3] += 1
        if excess[a] < 0:
            delta = cur
            break
        for d in range(4):
            b = a + off[d]
            if not inside[b] or done[b]:
                continue
            rc = 0 if flow[b, (d + 2) % 4] > 0 else 1 + pi[a] - pi[b]
            nd = cur + rc
            if nd < dist[b]:
                dist[b] = nd
                t2 = nd % 3
                q[t2, (qh[t2] + qn[t2]) % R] = b
                qn[t2] += 1
    if delta < 0:
        return False
    for a in range(A):
        if inside[a]:
            pi[a] += dist[a] if dist[a] < delta else delta
        dist[a] = BIG
        done[a] = False
    return True


@njit(cache=True)
def _grid_flow(W: int, H: int, excess: np.ndarray, flow: np.ndarray,
               pi: np.ndarray, stats: np.ndarray) -> int:
    """Min-cost flow on the W×H grid (every arc costs 1, uncapacitated)
    from the nodes of positive ``excess`` to those of negative excess,
    by the primal–dual method: blocking flows (Dinic: BFS levels,
    current-arc DFS) on the arcs of reduced cost 0 while they reach a
    sink; else a Dijkstra (bucket queue: reduced costs are 0, 1 or 2)
    from all sources raises the potentials ``pi`` so that the nearest
    sink is reached by arcs of reduced cost 0.

    Nodes are those of the grid padded by one blocked cell on each side,
    ``a = (x + 1)·(H + 2) + y + 1``, so that a neighbour is ``a`` plus an
    offset. Reduced cost of the residual arc ``a → b``: 0 if ``b → a``
    carries flow (cancelling it), else ``1 + pi[a] − pi[b]``; every
    residual arc keeps a reduced cost ≥ 0. ``flow`` (``((W+2)·(H+2),
    4)``), ``pi`` and ``excess`` are updated in place; ``stats`` counts
    the Dijkstra runs (``[0]``), the blocking flows (``[1]``) and the
    nodes their searches visit (``[3]``, ``[2]``). Returns the number of
    phases, −1 if some sink is unreachable."""
    Hp = H + 2
    A = (W + 2) * Hp
    off = np.array([Hp, 1, -Hp, -1], dtype=np.int64)
    inside = np.zeros(A, dtype=np.bool_)
    for x in range(W):
        for y in range(H):
            inside[(x + 1) * Hp + y + 1] = True
    BIG = 1 << 60
    dist = np.full(A, BIG, dtype=np.int64)
    done = np.zeros(A, dtype=np.bool_)
    R = 5 * A + 8
    q = np.empty((3, R), dtype=np.int64)
    qh = np.zeros(3, dtype=np.int64)
    qn = np.zeros(3, dtype=np.int64)
    level = np.full(A, -1, dtype=np.int64)
    ptr = np.zeros(A, dtype=np.int64)
    bfs = np.empty(A, dtype=np.int64)
    stack = np.empty(A + 1, dtype=np.int64)
    sdir = np.empty(A + 1, dtype=np.int64)
    srcs = np.empty(A, dtype=np.int64)
    ns = 0
    left = 0
    for a in range(A):
        if excess[a] > 0:
            left += excess[a]
            srcs[ns] = a
            ns += 1
    phases = 0
    fresh = False  # potentials just updated
    while left > 0:
        phases += 1
        m = 0
        for s in range(ns):  # the sources with excess left
            if excess[srcs[s]] > 0:
                srcs[m] = srcs[s]
                m += 1
        ns = m
        # 1. BFS levels over the arcs of reduced cost 0
        nb_ = 0
        for s in range(ns):
            a = srcs[s]
            level[a] = 0
            bfs[nb_] = a
            nb_ += 1
        sink_level = BIG
        h = 0
        while h < nb_:
            a = bfs[h]
            h += 1
            if level[a] >= sink_level:
                continue
            if excess[a] < 0:
                sink_level = level[a]
                continue
            for d in range(4):
                b = a + off[d]
                if not inside[b] or level[b] >= 0:
                    continue
                if flow[b, (d + 2) % 4] > 0 or 1 + pi[a] - pi[b] == 0:
                    level[b] = level[a] + 1
                    bfs[nb_] = b
                    nb_ += 1
        stats[2] += nb_
        if sink_level < BIG:
            fresh = False
            stats[1] += 1
            # 2. blocking flow: unit paths along increasing levels
            for s in range(ns):
                a0 = srcs[s]
                while excess[a0] > 0 and level[a0] == 0:
                    top = 0
                    stack[0] = a0
                    found = False
                    while top >= 0:
                        v = stack[top]
                        if top > 0 and excess[v] < 0:
                            found = True
                            break
                        moved = False
                        while ptr[v] < 4:
                            d = ptr[v]
                            b = v + off[d]
                            if (inside[b] and level[b] == level[v] + 1
                                    and level[b] <= sink_level
                                    and (flow[b, (d + 2) % 4] > 0
                                         or 1 + pi[v] - pi[b] == 0)):
                                sdir[top] = d
                                top += 1
                                stack[top] = b
                                moved = True
                                break
                            ptr[v] += 1
                        if not moved:
                            level[v] = -1  # dead end
                            top -= 1
                            if top >= 0:
                                ptr[stack[top]] += 1
                    if not found:
                        break
                    for s2 in range(top):
                        a = stack[s2]
                        d = sdir[s2]
                        b = stack[s2 + 1]
                        if flow[b, (d + 2) % 4] > 0:
                            flow[b, (d + 2) % 4] -= 1
                        else:
                            flow[a, d] += 1
                    excess[a0] -= 1
                    excess[stack[top]] += 1
                    left -= 1
        for t in range(nb_):  # every node given a level is in bfs
            level[bfs[t]] = -1
            ptr[bfs[t]] = 0
        if sink_level < BIG:
            continue
        if fresh:
            return -2  # cannot happen: a shortest path has reduced cost 0
        # 3. no sink by reduced cost 0: Dijkstra from all sources up to
        # the nearest sink (distance δ), potentials raised by min(d, δ)
        stats[0] += 1
        fresh = True
        if not _raise_potentials(srcs, ns, excess, flow, pi, inside, off,
                                 dist, done, q, qh, qn, stats):
            return -1
    return phases


@njit(cache=True)
def _grid_flow_dfs(W: int, H: int, excess: np.ndarray, flow: np.ndarray,
                   pi: np.ndarray, stats: np.ndarray) -> int:
    """:func:`_grid_flow` (same arguments, same grid, the same
    primal–dual invariants and Dijkstra steps) with the flow at fixed
    potentials found by depth-first sweeps instead of Dinic's level
    graphs: a sweep runs a DFS from each source with excess over the
    arcs of reduced cost 0, a node entered once per sweep unless it lies
    on a path just augmented (then it stays usable, with its current arc:
    grid arcs are uncapacitated), so a sweep costs O(grid) however long
    the paths are; sweeps repeat while they augment, and a sweep that
    augments nothing was a plain search from every source, which proves
    that no path of reduced cost 0 is left (then the Dijkstra step
    raises the potentials). Every augmenting path has reduced cost 0, so
    the flow is a minimum-cost flow like :func:`_grid_flow`'s, though
    where several exist not necessarily the same one. ``stats``: the
    Dijkstra runs (``[0]``), the sweeps (``[1]``), the nodes the sweeps
    entered (``[2]``) and the nodes Dijkstra settled (``[3]``). Returns
    the number of sweeps, −1 if some sink is unreachable."""
    Hp = H + 2
    A = (W + 2) * Hp
    off = np.array([Hp, 1, -Hp, -1], dtype=np.int64)
    inside = np.zeros(A, dtype=np.bool_)
    for x in range(W):
        for y in range(H):
            inside[(x + 1) * Hp + y + 1] = True
    BIG = 1 << 60
    dist = np.full(A, BIG, dtype=np.int64)
    done = np.zeros(A, dtype=np.bool_)
    R = 5 * A + 8
    q = np.empty((3, R), dtype=np.int64)
    qh = np.zeros(3, dtype=np.int64)
    qn = np.zeros(3, dtype=np.int64)
    mark = np.zeros(A, dtype=np.int64)  # stamp: entered; −stamp: usable
    ptr = np.zeros(A, dtype=np.int64)
    stack = np.empty(A + 1, dtype=np.int64)
    sdir = np.empty(A + 1, dtype=np.int64)
    srcs = np.empty(A, dtype=np.int64)
    ns = 0
    left = 0
    for a in range(A):
        if excess[a] > 0:
            left += excess[a]
            srcs[ns] = a
            ns += 1
    sweeps = 0
    stamp = 0
    fresh = False  # potentials just updated
    while left > 0:
        m = 0
        for s in range(ns):  # the sources with excess left
            if excess[srcs[s]] > 0:
                srcs[m] = srcs[s]
                m += 1
        ns = m
        sweeps += 1
        stats[1] += 1
        stamp += 1
        found_any = False
        for s in range(ns):
            a0 = srcs[s]
            while excess[a0] > 0 and mark[a0] != stamp:
                if mark[a0] != -stamp:
                    ptr[a0] = 0
                mark[a0] = stamp
                stats[2] += 1
                top = 0
                stack[0] = a0
                found = False
                while top >= 0:
                    v = stack[top]
                    if top > 0 and excess[v] < 0:
                        found = True
                        break
                    moved = False
                    while ptr[v] < 4:
                        d = ptr[v]
                        b = v + off[d]
                        if (inside[b] and mark[b] != stamp
                                and (flow[b, (d + 2) % 4] > 0
                                     or 1 + pi[v] - pi[b] == 0)):
                            if mark[b] != -stamp:
                                ptr[b] = 0
                            mark[b] = stamp
                            stats[2] += 1
                            sdir[top] = d
                            top += 1
                            stack[top] = b
                            moved = True
                            break
                        ptr[v] += 1
                    if not moved:  # v stays entered: dead this sweep
                        top -= 1
                        if top >= 0:
                            ptr[stack[top]] += 1
                if not found:
                    break
                for s2 in range(top):
                    a = stack[s2]
                    d = sdir[s2]
                    b = stack[s2 + 1]
                    if flow[b, (d + 2) % 4] > 0:
                        flow[b, (d + 2) % 4] -= 1
                    else:
                        flow[a, d] += 1
                excess[a0] -= 1
                excess[stack[top]] += 1
                left -= 1
                found_any = True
                for s2 in range(top + 1):  # usable again, arcs kept
                    mark[stack[s2]] = -stamp
        if found_any:
            fresh = False
            continue
        if fresh:
            return -2  # cannot happen: a shortest path has reduced cost 0
        # no path of reduced cost 0: Dijkstra from all sources up to the
        # nearest sink (distance δ), potentials raised by min(d, δ)
        stats[0] += 1
        fresh = True
        if not _raise_potentials(srcs, ns, excess, flow, pi, inside, off,
                                 dist, done, q, qh, qn, stats):
            return -1
    return sweeps


@njit(cache=True)
def _column_duals(rx: np.ndarray, ry: np.ndarray, cx: np.ndarray,
                  cy: np.ndarray, col4row: np.ndarray,
                  row4col: np.ndarray) -> np.ndarray:
    """The dense class's duals for a given optimal matching: ``v`` the
    shortest distances from a virtual source (0 to every column) in the
    residual graph over columns, an arc ``j' → j`` costing ``c[row(j'),
    j] − c[row(j'), j']``, for the full k×k cost (queue-based
    Bellman–Ford, each pop scanning all columns). Raises on a negative
    cycle (the matching would not be optimal)."""
    m = row4col.shape[0]
    dist = np.zeros(m)
    inq = np.ones(m, dtype=np.bool_)
    queue = np.empty(m + 1, dtype=np.int64)
    for j in range(m):
        queue[j] = j
    head = 0
    size = m
    pops = np.zeros(m, dtype=np.int64)
    while size > 0:
        jp = queue[head]
        head = (head + 1) % (m + 1)
        size -= 1
        inq[jp] = False
        pops[jp] += 1
        if pops[jp] > m + 1:
            raise ValueError("negative cycle: matching not optimal")
        i = row4col[jp]
        xi = rx[i]
        yi = ry[i]
        base = dist[jp] - (abs(xi - cx[jp]) + abs(yi - cy[jp]))
        for j in range(m):
            nd = base + abs(xi - cx[j]) + abs(yi - cy[j])
            if nd < dist[j]:
                dist[j] = nd
                if not inq[j]:
                    inq[j] = True
                    queue[(head + size) % (m + 1)] = j
                    size += 1
    return dist


@njit(cache=True)
def _live_weights(row_alive: np.ndarray, rx: np.ndarray, ry: np.ndarray,
                  cx: np.ndarray, cy: np.ndarray,
                  col4row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The live rows (increasing) and their matched costs, as
    :meth:`L1Assignment.weights` computes them."""
    n = 0
    for i in range(row_alive.shape[0]):
        n += row_alive[i]
    rows = np.empty(n, dtype=np.int64)
    w = np.empty(n)
    n = 0
    for i in range(row_alive.shape[0]):
        if row_alive[i]:
            j = col4row[i]
            rows[n] = i
            w[n] = np.abs(rx[i] - cx[j]) + np.abs(ry[i] - cy[j])
            n += 1
    return rows, w


@njit(cache=True)
def _lipschitz(W: int, H: int, phi: np.ndarray) -> bool:
    """``|φ(a) − φ(b)| ≤ 1`` for all neighbours ``a, b`` of the W×H grid
    (nodes numbered as in :func:`_grid_flow`)."""
    Hp = H + 2
    for x in range(W):
        for y in range(H):
            a = (x + 1) * Hp + y + 1
            if x + 1 < W and abs(phi[a + Hp] - phi[a]) > 1.0:
                return False
            if y + 1 < H and abs(phi[a + 1] - phi[a]) > 1.0:
                return False
    return True


@njit(cache=True)
def _row_min(xi: float, yi: float, cx: np.ndarray, cy: np.ndarray,
             v: np.ndarray, col_alive: np.ndarray) -> float:
    """``min_j c[i,j] − v[j]`` over the live columns."""
    best = np.inf
    for j in range(cx.shape[0]):
        if col_alive[j]:
            r = abs(xi - cx[j]) + abs(yi - cy[j]) - v[j]
            if r < best:
                best = r
    return best


@njit(cache=True)
def _quad_min(tx: np.ndarray, ty: np.ndarray, tv: np.ndarray, lo: int,
              hi: int, out: np.ndarray, b: int) -> None:
    """``out[s, b] = min (±tx ± ty − tv)`` over ``lo ≤ t < hi`` for the
    sign pairs ``s = ++, +−, −+, −−`` (``+inf`` when empty; retired
    columns, ``tv = −inf``, count as absent)."""
    a0 = np.inf
    a1 = np.inf
    a2 = np.inf
    a3 = np.inf
    for t in range(lo, hi):
        x = tx[t]
        y = ty[t]
        w = tv[t]
        if w == -np.inf:
            continue
        if x + y - w < a0:
            a0 = x + y - w
        if x - y - w < a1:
            a1 = x - y - w
        if y - x - w < a2:
            a2 = y - x - w
        if -x - y - w < a3:
            a3 = -x - y - w
    out[0, b] = a0
    out[1, b] = a1
    out[2, b] = a2
    out[3, b] = a3


@njit(cache=True)
def _bheap_less(hp: np.ndarray, i: int, j: int) -> bool:
    return hp[i, 0] < hp[j, 0] or (hp[i, 0] == hp[j, 0]
                                   and hp[i, 1] < hp[j, 1])


@njit(cache=True)
def _bheap_push(hp: np.ndarray, hn: int, k1: float, k2: int, b: int
                ) -> tuple[np.ndarray, int]:
    """Push ``(k1, k2, b)`` onto the binary heap ``hp[:hn]`` (ordered by
    ``(k1, k2)``, grown when full); returns the heap and its size."""
    if hn == hp.shape[0]:
        grown = np.empty((2 * hn, 3))
        grown[:hn] = hp
        hp = grown
    hp[hn, 0] = k1
    hp[hn, 1] = k2
    hp[hn, 2] = b
    i = hn
    while i > 0:
        q = (i - 1) >> 1
        if not _bheap_less(hp, i, q):
            break
        for c in range(3):
            hp[i, c], hp[q, c] = hp[q, c], hp[i, c]
        i = q
    return hp, hn + 1


@njit(cache=True)
def _bheap_pop(hp: np.ndarray, hn: int) -> int:
    """Remove the top of the heap ``hp[:hn]``; returns the new size."""
    hn -= 1
    for c in range(3):
        hp[0, c] = hp[hn, c]
    i = 0
    while True:
        q = 2 * i + 1
        if q >= hn:
            break
        if q + 1 < hn and _bheap_less(hp, q + 1, q):
            q += 1
        if not _bheap_less(hp, q, i):
            break
        for c in range(3):
            hp[i, c], hp[q, c] = hp[q, c], hp[i, c]
        i = q
    return hn


@njit(cache=True)
def _augment_l1(rx: np.ndarray, ry: np.ndarray, cx: np.ndarray,
                cy: np.ndarray, u: np.ndarray, v: np.ndarray,
                col4row: np.ndarray, row4col: np.ndarray,
                col_alive: np.ndarray, bcols: np.ndarray,
                bptr: np.ndarray, bbox: np.ndarray, cur: int,
                spc: np.ndarray, path: np.ndarray) -> int:
    """:func:`heuristics.local._augment_kernel` with L1 costs from the
    coordinates: the same shortest augmenting path from row ``cur`` (the
    first minimal column in index order, the first free one preferred
    among ties) and the same dual update, bit for bit, without scanning
    every column for every row.

    The columns are grouped in spatial blocks (``bcols[bptr[b]:bptr[b +
    1]]``, ascending; ``bbox[b] = x0, x1, y0, y1``). A row's new values
    ``r = base + c[i,t] − v[t]`` (``base = min_val − u[i]``) on a block's
    unscanned columns are at least (i) ``base + d(row, box) − max v``,
    (ii) ``base + max_s (min_t (s_x·x_t + s_y·y_t − v_t) − s_x·x_i −
    s_y·y_i)`` over the four sign pairs ``s`` (``|a| ≥ ±a``; exact when
    the row is diagonal to the block; the minima are kept per block,
    :func:`_quad_min`) and (iii) ``min_val`` (reduced costs are ≥ 0).
    The block is skipped when that bound ``lb`` is not below ``bmax``, an
    upper bound on the values of its unscanned columns (no value would
    drop: the skip changes nothing), or not below ``UB``, the free
    column's tentative distance, unless the block holds a free column:
    the path's final length is at most ``UB``, so every column nearer
    than the free one gets its exact distance and the columns are chosen
    in the same order as by a full scan, and the free columns' values
    are exact. Once ``bmax ≤ min_val`` a block can never change again in
    this search and leaves the list of blocks scanned per row.
    Each block keeps its minimum and first position at the minimum; the
    least of them (minimum, then column index: the full scan's first
    minimal column) comes from a lazy heap of the blocks' entries, an
    entry used only while it is the block's current one.
    ``spc``, ``path`` (length m) receive the scanned columns' values.
    Returns the number of rows scanned, 0 when no column is reachable."""
    nb = bptr.shape[0] - 1
    m = bcols.shape[0]
    # gather the live columns, block by block
    tid = np.empty(m, dtype=np.int64)
    lp = np.empty(nb + 1, dtype=np.int64)
    n = 0
    for b in range(nb):
        lp[b] = n
        for t in range(bptr[b], bptr[b + 1]):
            j = bcols[t]
            if col_alive[j]:
                tid[n] = j
                n += 1
    lp[nb] = n
    tx = np.empty(n)
    ty = np.empty(n)
    tv = np.empty(n)
    tspc = np.full(n, np.inf)
    tpath = np.full(n, -1, dtype=np.int64)
    vmax = np.full(nb, -np.inf)
    bmin = np.full(nb, np.inf)
    bmax = np.full(nb, np.inf)  # ≥ every unscanned column's value
    barg = np.full(nb, -1, dtype=np.int64)
    nfree = 0
    for t in range(n):
        j = tid[t]
        tx[t] = cx[j]
        ty[t] = cy[j]
        tv[t] = v[j]
        if row4col[j] < 0:
            nfree += 1
    fpos = np.empty(nfree, dtype=np.int64)  # free columns, by index
    nfree = 0
    for t in range(n):
        if row4col[tid[t]] < 0:
            fpos[nfree] = t
            nfree += 1
    for a in range(nfree):  # sort by column index (insertion)
        q = a
        while q > 0 and tid[fpos[q - 1]] > tid[fpos[q]]:
            fpos[q - 1], fpos[q] = fpos[q], fpos[q - 1]
            q -= 1
    tblk = np.empty(n, dtype=np.int64)
    bleft = np.empty(nb, dtype=np.int64)  # live columns not scanned
    keep = np.zeros(nb, dtype=np.bool_)  # blocks with a free column
    # qmin[s, b] = min over the block's unscanned columns of
    # ±x ± y − v (signs s = ++, +−, −+, −−)
    qmin = np.full((4, nb), np.inf)
    bx0 = bbox[:, 0].copy()
    bx1 = bbox[:, 1].copy()
    by0 = bbox[:, 2].copy()
    by1 = bbox[:, 3].copy()
    act = np.empty(nb, dtype=np.int64)  # blocks a row may still improve
    nact = 0
    for b in range(nb):
        bleft[b] = lp[b + 1] - lp[b]
        for t in range(lp[b], lp[b + 1]):
            tblk[t] = b
            if tv[t] > vmax[b]:
                vmax[b] = tv[t]
        _quad_min(tx, ty, tv, lp[b], lp[b + 1], qmin, b)
        if bleft[b] > 0:
            act[nact] = b
            nact += 1
    for a in range(nfree):
        keep[tblk[fpos[a]]] = True
    # the blocks by (minimum, column index at the minimum): a lazy heap
    # of (bmin, column, block) rows, an entry current while it matches
    hp = np.empty((64, 3))
    hn = 0
    sr = np.empty(n + 1, dtype=np.int64)
    sc = np.empty(n, dtype=np.int64)
    nsr = 0
    nsc = 0
    min_val = 0.0
    i = cur
    sink = -1
    ub = np.inf
    while sink < 0:
        sr[nsr] = i
        nsr += 1
        base = min_val - u[i]
        xi = rx[i]
        yi = ry[i]
        e = 0
        while e < nact:
            b = act[e]
            if bleft[b] == 0 or not min_val < bmax[b]:
                # no column of b can improve again (values ≥ min_val)
                nact -= 1
                act[e] = act[nact]
                continue
            e += 1
            lb = qmin[0, b] - xi - yi
            if qmin[1, b] + yi - xi > lb:
                lb = qmin[1, b] + yi - xi
            if qmin[2, b] + xi - yi > lb:
                lb = qmin[2, b] + xi - yi
            if qmin[3, b] + xi + yi > lb:
                lb = qmin[3, b] + xi + yi
            lb += base
            dx = bx0[b] - xi
            if xi - bx1[b] > dx:
                dx = xi - bx1[b]
            dy = by0[b] - yi
            if yi - by1[b] > dy:
                dy = yi - by1[b]
            lbb = base + (max(dx, 0.0) + max(dy, 0.0)) - vmax[b]
            if lbb > lb:
                lb = lbb
            if min_val > lb:
                lb = min_val
            if not lb < bmax[b]:
                continue  # no column of the block improves
            if not lb < ub and not keep[b]:
                continue
            hi = -np.inf
            m0 = bmin[b]
            a0 = barg[b]
            for t in range(lp[b], lp[b + 1]):
                r = base + (abs(xi - tx[t]) + abs(yi - ty[t])) - tv[t]
                if r < tspc[t]:
                    tspc[t] = r
                    tpath[t] = i
                    if r < bmin[b] or (r == bmin[b] and t < barg[b]):
                        bmin[b] = r
                        barg[b] = t
                if tspc[t] > hi and tv[t] > -np.inf:
                    hi = tspc[t]
            bmax[b] = hi
            if bmin[b] != m0 or barg[b] != a0:
                hp, hn = _bheap_push(hp, hn, bmin[b], tid[barg[b]], b)
        for a in range(nfree):
            if tspc[fpos[a]] < ub:
                ub = tspc[fpos[a]]
        while hn > 0:  # drop entries that are no longer current
            b = int(hp[0, 2])
            if (barg[b] >= 0 and hp[0, 0] == bmin[b]
                    and hp[0, 1] == tid[barg[b]]):
                break
            hn = _bheap_pop(hp, hn)
        if hn == 0:
            return 0
        best = hp[0, 0]
        p = -1
        for a in range(nfree):
            if tspc[fpos[a]] == best:
                p = fpos[a]
                break
        if p < 0:
            p = barg[int(hp[0, 2])]
        min_val = best
        j = tid[p]
        spc[j] = best
        path[j] = tpath[p]
        sc[nsc] = j
        nsc += 1
        tspc[p] = np.inf  # retired: never relaxed, never minimal again
        tv[p] = -np.inf
        b = tblk[p]
        bleft[b] -= 1
        bmin[b] = np.inf
        barg[b] = -1
        for t in range(lp[b], lp[b + 1]):
            if tspc[t] < bmin[b]:
                bmin[b] = tspc[t]
                barg[b] = t
        if barg[b] >= 0:
            hp, hn = _bheap_push(hp, hn, bmin[b], tid[barg[b]], b)
        _quad_min(tx, ty, tv, lp[b], lp[b + 1], qmin, b)
        if row4col[j] < 0:
            sink = j
        else:
            i = row4col[j]
    u[cur] += min_val
    for q in range(1, nsr):
        i = sr[q]
        u[i] += min_val - spc[col4row[i]]
    for q in range(nsc):
        j = sc[q]
        v[j] -= min_val - spc[j]
    flip_path(path, row4col, col4row, sink, cur)
    return nsr


class L1Assignment(MatchingUpdates):
    """Min-weight perfect matching of row cells to column cells under the
    L1 distance, kept optimal under updates; see the module docstring.

    Parameters
    ----------
    rows, cols : array of shape (k, 2)
        Integer cell coordinates.
    column_duals : bool
        Replace the flow's certified duals by the dense class's duals of
        the same matching (default; the flow's duals otherwise).
    flow : {"dinic", "dfs"}
        The initial flow's kernel: :func:`_grid_flow` (default) or
        :func:`_grid_flow_dfs`; both exact and certified, they may pick
        different minimum matchings where several exist (then MWPMexpand
        makes other transfers).

    Attributes as in :class:`heuristics.local.IncrementalAssignment`
    (``row_alive``, ``col_alive``, ``col4row``, ``row4col``, ``u``,
    ``v``, ``augmentations``) plus ``flow_cost`` (the initial optimum),
    ``grid_cells`` (nodes of the flow), ``phases`` and ``flow_stats``
    (:func:`_grid_flow`'s counters) and ``rows_scanned`` (by all
    augmenting paths).
    """

    def __init__(self, rows: np.ndarray, cols: np.ndarray,
                 column_duals: bool = True, flow: str = "dinic"):
        if flow not in ("dfs", "dinic"):
            raise ValueError("flow must be 'dfs' or 'dinic'")
        self.column_duals = column_duals
        self.flow = flow
        rows = np.asarray(rows, dtype=np.float64).reshape(-1, 2)
        cols = np.asarray(cols, dtype=np.float64).reshape(-1, 2)
        k = rows.shape[0]
        if cols.shape[0] != k:
            raise ValueError("as many rows as columns needed")
        self.k = k
        self.rx = rows[:, 0].copy()
        self.ry = rows[:, 1].copy()
        self.cx = cols[:, 0].copy()
        self.cy = cols[:, 1].copy()
        self.row_alive = np.ones(k, dtype=bool)
        self.col_alive = np.ones(k, dtype=bool)
        self.col4row = np.full(k, -1, dtype=np.int64)
        self.row4col = np.full(k, -1, dtype=np.int64)
        self.u = np.zeros(k)
        self.v = np.zeros(k)
        self.augmentations = 0
        self.flow_cost = 0
        self.grid_cells = 0
        self._spc = np.empty(k)
        self._path = np.empty(k, dtype=np.int64)
        self.rows_scanned = 0
        self._blocks()
        if k:
            self._solve()

    # ------------------------------------------------------------ initial
    def _blocks(self, side: int = BLOCK) -> None:
        """Group the columns into ``side × side`` tiles for
        :func:`_augment_l1`'s bounds (columns never move)."""
        if not self.k:
            self._bcols = np.zeros(0, dtype=np.int64)
            self._bptr = np.zeros(1, dtype=np.int64)
            self._bbox = np.zeros((0, 4))
            return
        bx = ((self.cx - self.cx.min()) // side).astype(np.int64)
        by = ((self.cy - self.cy.min()) // side).astype(np.int64)
        key = bx * (int(by.max()) + 1) + by
        order = np.argsort(key, kind="stable")  # by block, then index
        _, first = np.unique(key[order], return_index=True)
        self._bcols = order.astype(np.int64)
        self._bptr = np.append(first, self.k).astype(np.int64)
        xs, ys = self.cx[order], self.cy[order]
        self._bbox = np.stack([np.minimum.reduceat(xs, first),
                               np.maximum.reduceat(xs, first),
                               np.minimum.reduceat(ys, first),
                               np.maximum.reduceat(ys, first)], axis=1)

    def _solve(self) -> None:
        """Exact initial matching and duals from a min-cost flow on the
        grid of the cells' bounding box (module docstring)."""
        k = self.k
        rx = self.rx.astype(np.int64)
        ry = self.ry.astype(np.int64)
        cx = self.cx.astype(np.int64)
        cy = self.cy.astype(np.int64)
        x0 = min(rx.min(), cx.min())
        y0 = min(ry.min(), cy.min())
        W = int(max(rx.max(), cx.max()) - x0 + 1)
        H = int(max(ry.max(), cy.max()) - y0 + 1)
        self.grid_cells = W * H
        Hp = H + 2  # the padded grid of _grid_flow
        A = (W + 2) * Hp
        rn = (rx - x0 + 1) * Hp + (ry - y0 + 1)
        cn = (cx - x0 + 1) * Hp + (cy - y0 + 1)
        supply = (np.bincount(rn, minlength=A)
                  - np.bincount(cn, minlength=A)).astype(np.int64)
        flow = np.zeros((A, 4), dtype=np.int64)
        phi = np.zeros(A, dtype=np.int64)
        self.flow_stats = np.zeros(4, dtype=np.int64)
        kernel = _grid_flow_dfs if self.flow == "dfs" else _grid_flow
        self.phases = kernel(W, H, supply.copy(), flow, phi,
                             self.flow_stats)
        if self.phases < 0:
            raise RuntimeError("grid flow: a column cell is unreachable")
        self.flow_cost = int(flow.sum())
        phi = phi.astype(np.float64)
        order = np.argsort(cn, kind="stable")
        start = np.searchsorted(cn[order], np.arange(A + 1))
        if not _decompose(Hp, flow, rn, order.astype(np.int64),
                          start.astype(np.int64), self.col4row):
            raise RuntimeError("grid flow decomposition failed")
        self.row4col[self.col4row] = np.arange(k)
        # certificate: φ is 1-Lipschitz on the grid, so
        # u_i + v_j = φ(t_j) − φ(s_i) ≤ |s_i − t_j|₁ for every pair, and
        # every matched pair is tight, i.e. the matching is optimal
        self.u = -phi[rn]
        self.v = phi[cn]
        w = self.weights(np.arange(k))
        if (not _lipschitz(W, H, phi)
                or not np.array_equal(self.u + self.v[self.col4row], w)
                or w.sum() != self.flow_cost):
            raise RuntimeError("grid flow: optimality certificate failed")
        if self.column_duals:
            self.v = _column_duals(self.rx, self.ry, self.cx, self.cy,
                                   self.col4row, self.row4col)
            self.u = w - self.v[self.col4row]

    # ------------------------------------------------------------ queries
    def _cost(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return (np.abs(self.rx[i] - self.cx[j])
                + np.abs(self.ry[i] - self.cy[j]))

    def partner(self, i: int) -> int:
        return int(self.col4row[i])

    def weight(self, i: int) -> float:
        j = self.col4row[i]
        return float(abs(self.rx[i] - self.cx[j])
                     + abs(self.ry[i] - self.cy[j]))

    def weights(self, rows: np.ndarray) -> np.ndarray:
        """Matched costs of ``rows``."""
        return self._cost(rows, self.col4row[rows])

    def live_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """The live rows and :meth:`weights` of them, in one compiled
        pass."""
        return _live_weights(self.row_alive, self.rx, self.ry, self.cx,
                             self.cy, self.col4row)

    def total(self) -> float:
        rows = np.nonzero(self.row_alive)[0]
        return float(self.weights(rows).sum())

    def reduced_min(self) -> float:
        """``min c[i,j] − u[i] − v[j]`` over live rows and columns (≥ 0
        certifies optimality; O(k²))."""
        rows = np.nonzero(self.row_alive)[0]
        if not rows.size:
            return 0.0
        a = self.col_alive
        cx, cy, v = (self.cx[a], self.cy[a],
                     self.v[a])
        best = INF
        for i in rows.tolist():
            r = (np.abs(self.rx[i] - cx) + np.abs(self.ry[i] - cy)
                 - v).min() - self.u[i]
            best = min(best, float(r))
        return best

    # ------------------------------------------------------------ updates
    def replace_row(self, i: int, cell: tuple[int, int]) -> None:
        """Move row ``i`` to ``cell`` and re-optimise."""
        j = self.col4row[i]
        self.row4col[j] = -1
        self.col4row[i] = -1
        self.rx[i], self.ry[i] = float(cell[0]), float(cell[1])
        self.u[i] = _row_min(self.rx[i], self.ry[i], self.cx, self.cy,
                             self.v, self.col_alive)
        self._augment(i)

    def _augment(self, cur: int) -> None:
        self.augmentations += 1
        nsr = _augment_l1(self.rx, self.ry, self.cx, self.cy, self.u,
                          self.v, self.col4row, self.row4col,
                          self.col_alive, self._bcols, self._bptr,
                          self._bbox, cur, self._spc, self._path)
        self.rows_scanned += nsr
        if not nsr:
            raise ValueError("no perfect matching")
