"""Exact A* over macro-trip states (ALGORITHMS.md §7.1).

State space
-----------
A state is ``(C, r)`` *between* trips: the tile set ``C`` (a bitmask over
a cell index that grows on demand as tiles reach new cells) and the robot
cell ``r`` (not carrying). One edge is one trip: walk on ``C`` from ``r``
to a tile ``a`` next to a removable tile ``p``, pick ``p`` up, carry it on
``C∖{p}`` to a tile ``u`` next to an empty cell ``q``, and drop it there.
Its cost is ``me·d_C(r, a) + pk + ml·d_{C∖p}(a, u) + dp`` minimised over
``a`` (one BFS from ``r`` and one from each ``a`` per expansion). Every
schedule splits into trips, and the walks of an optimal one can be taken
shortest, so the macro graph has the same optimum as the operation graph.
Dropping a tile back where it was picked up (``q = p``) only relocates the
robot; it is generated only when loaded moves are cheaper than empty ones,
since otherwise an empty walk on ``C ⊇ C∖{p}`` is never worse. The goal is
``C = T``: moves after the last dropoff are not needed.

Heuristic (admissible for any :class:`~instances.cost.CostModel`)
-----------------------------------------------------------------
``h(C, r) = max(M(C), CF(C, r), moment, potential)`` with ``Out = C∖T``,
``In = T∖C``:

* ``M(C)``: min-cost perfect matching ``Out → In`` under the trip metric
  ``L(d) = min_{k≥1} k·(pk+dp) + ml·max(d − 2k, d mod 2)`` (``L(0) = 0``),
  a closed form lower bound of the cheapest relay chain of ``k`` trips:
  a trip over distance ``d_i`` needs ``≥ d_i − 2`` loaded moves, the legs
  sum to ``≥ d``, and an odd ``d`` needs an odd leg (parity of Z²), which
  needs ``≥ 1`` loaded move. Under unit costs ``L`` is the trip metric
  ``c`` of §6 (0 / 3 / d). ``L`` satisfies the triangle inequality on Z²
  (add the two chains; parity gives the odd leg), so by §6 the matching is
  a lower bound, and moving one tile ``p → q`` changes ``M`` by at most
  ``L(p, q) ≤`` the trip's cost: ``M`` is consistent.
* ``CF(C, r) = pk·|Out| + dp·|In| + min(me, ml)·max_{a ∈ Out∪In} g0(r, a)``
  with ``g0(r, a) = d(r, a) − 1`` (1 when ``a = r``): every cell of Out
  needs a pickup, every cell of In a dropoff, and the robot must stand
  next to each of them. One trip lowers the count part by at most
  ``pk + dp`` and the far part by at most its number of moves: consistent.
* ``moment`` (on by default): :func:`lower_bounds.moment.moment_value`,
  the moment–stop bound coupled with ``M``. It is admissible but not
  consistent, so the search re-opens states that are reached again more
  cheaply; the termination test (open minimum ≥ incumbent) needs
  admissibility only. In the weighted anytime mode it finds better
  incumbents (n = 20: 254 vs 275, 599 vs 636, 119 vs 139 after 20 s).

* ``potential`` (``lp_potential``, on with ``root_bounds``): the flow LP
  of the start solved once, its duals read as a linear function of the
  state (:class:`lower_bounds.flow_lp.FlowPotential`, valid for every
  state by weak duality). Exact at the root, weaker away from it; on
  n = 8 separated instances it cuts the expansions by about 40 %, on
  two-bisector ones by about 5 %.

The three terms are computed together by one compiled kernel per popped
state (:func:`solvers.astar_kernels.state_bounds`, numba; each kernel is
tested equal to its reference in ``lower_bounds``).

Only Z² distances enter, never walks through the current tiles (later
drops may build shortcuts). ``M`` depends on ``C`` only and is cached on
the bitmask; ``CF`` depends on ``r`` and is never cached on ``C`` alone
(the caching pitfall of §7.1). ``M`` is evaluated lazily: a generated
state is pushed with the admissible key ``g + w·max(M(parent) − L(p, q),
count)`` and re-keyed when popped, so most generated states never pay for
a matching.

Proven region
-------------
With an upper bound ``UB`` (a known schedule, from ``initial``, ``upper``
or the GLC/CH2C seed) and ``LB0 = M(S)``: a tile whose chain passes a
cell ``v`` pays at least ``L(s, v) + L(v, t)``, so any plan with cost
``≤ UB`` only puts tiles on cells with ``excess(v) = min_{s∈S, t∈T}
L(s,v) + L(v,t) − L(s,t) ≤ UB − LB0``. Drops are restricted to these
cells (the robot stands on tiles, so it stays there too). No other region
restriction is ever made.

Pruning and guarantees
----------------------
* A generated state ``(C', u)`` with cost ``g`` is dropped when a sibling
  of the same trip ``(p, q)`` reaches ``(C', u')`` with ``g' + 2·me ≤ g``
  (the robot could walk ``u' → q → u``), when its ``g`` is not below the
  best known for that state, or when ``g + h ≥ UB`` (cannot improve).
* Dominance on expansion: ``(C, r)`` is not expanded when a known label
  ``(C, r'')`` has ``g'' + me·d_C(r'', r) ≤ g`` (ties broken by cell
  index, so the relation is acyclic): any plan from ``(C, r)`` can be
  replayed from ``(C, r'')`` after that walk. The distances come from the
  BFS out of ``r`` that the expansion needs anyway.
* Symmetry of trip orders is not broken explicitly (it changes the robot
  cell); the dominance rule removes the transpositions whose walking
  difference pays for itself.
* ``weight = 1``: the first goal popped (equivalently: the open list's
  minimum key reaching the incumbent's cost) is optimal, reported as
  ``optimal``. ``weight > 1``: weighted A* with re-opening; every
  incumbent costs ``≤ w·OPT`` and the search goes on (anytime, the
  weight decays toward 1 by ``decay`` after each improvement) until the
  limit or a proof.
* On a time or state limit the result is ``timeout`` with the best
  schedule known and ``lower_bound = min(UB, max(root bound, min over
  open of g + h))``: with re-opening, the open list always holds a state
  of an optimal plan with its optimal ``g`` unless the incumbent is
  optimal. The root bound also takes ``lower_bounds.best_lower_bound``
  when that package is importable (``root_bounds=True``).

Incumbents: the cheapest of ``initial``, GLC's and CH2C's schedules;
with ``weight = 1`` and a time limit, a warm start gets ``warm = 10 %``
of the limit first: half of it a weighted run (``warm_weight = 2``), the
other half (``warm_lns``) large-neighbourhood search with exact A*
windows on that run's schedule (:func:`solvers.windows.improve`). Its
schedule seeds the exact run; on a timeout it is usually what is
returned (n = 12, separated #0, #3 and two-bisector #1 of
``bench_astar.py``: cost ÷ bound 1.15, 1.14, 1.17 instead of 1.29, 1.32,
1.38 with the weighted run alone). When the exact run stops early (state
limit), the time left goes to more windows.

Measured (``benchmarks/bench_astar.py``, 60 s CPU per instance, 20
instances per n). Python engine: every instance up to n = 8 proven
(median 6.7 s); at n = 10 all overlap and most separated instances, no
two-bisector one. Compiled engine: n = 8 20/20 (median 0.6 s, max
5.5 s), n = 10 20/20 (median 8.7 s, max 48 s), n = 12 6/20 (the overlap
ones; the others stop at 4 M states or 60 s with UB/LB 1.32 on average;
with 12 M states 1 of the 7 separated ones more). The moment kernel's
grid scan is pruned exactly (5× faster per call at n = 12, the exact
phase 15–20 % faster at n = 10).
The heuristic ignores the empty walks back between trips, the dominant
part of OPT − h on separated and two-bisector instances, so the search
is exponential in that gap.

Engines: ``engine="auto"`` runs the same search compiled with numba
(:mod:`solvers.astar_core`: fixed cell universe from the proven region,
hashed mask and state tables, array heap; 10–18× the expansions per
second) whenever a finite upper bound is known before the search, and
this module's :class:`_Search` (the reference, ``engine="python"``)
otherwise; ``meta["engine"]`` says which one ran.

Encoding (Python engine): cells get indices on demand; ``C`` is an int
bitmask, a state key is ``C << 12 | r``. The robot-independent part of
an expansion (cut tiles, loaded BFS tables, drop frontier, key bounds)
is cached per mask (LRU of 4000 masks), ``M`` per mask without limit
(cleared above 3 M).
"""

from __future__ import annotations

import heapq
import math
import time
from collections import deque
from typing import Any

import numpy as np

from instances.cost import CostModel
from instances.geometry import Cell
from instances.instance import Instance
from instances.result import Result, Status
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule
from instances.verify import verify
from lower_bounds.moment import GRID_MAX
from solvers import astar_kernels as _k
from solvers.windows import improve

_SH = 12            # robot index bits in a state key
_MAXCELLS = 1 << _SH
_EPS = 1e-9


class TripMetric:
    """The weighted trip metric ``L(d)`` (see the module docstring)."""

    def __init__(self, cost: CostModel):
        self.pd = cost.pickup + cost.dropoff
        self.ml = cost.move_loaded
        self.table: list[float] = [0.0]

    def _value(self, d: int) -> float:
        # k·pd + ml·max(d − 2k, d mod 2) is linear in k up to k = d // 2
        # and increasing beyond, so the minimum is at k = 1 or d // 2.
        if d == 0:
            return 0.0
        odd = d % 2
        k = max(1, d // 2)
        return min(self.pd + self.ml * max(d - 2, odd),
                   k * self.pd + self.ml * max(d - 2 * k, odd))

    def __call__(self, d: int) -> float:
        t = self.table
        while len(t) <= d:
            t.append(self._value(len(t)))
        return t[d]

    def upto(self, d: int) -> list[float]:
        """The table, grown to cover distances ``0..d``."""
        self(d)
        return self.table


class _Grid:
    """Cell index that grows on demand; neighbour lists per index."""

    def __init__(self, obstacles: frozenset[Cell]):
        self.cells: list[Cell] = []
        self.index: dict[Cell, int] = {}
        self.nb: list[tuple[int, ...] | None] = []
        self.obstacles = obstacles
        self.blocked = 0  # bitmask of obstacle indices
        self.xy = np.zeros((_MAXCELLS, 2), dtype=np.int64)  # kernel input

    def idx(self, c: Cell) -> int:
        i = self.index.get(c)
        if i is None:
            i = len(self.cells)
            if i >= _MAXCELLS:
                raise MemoryError("cell index overflow")
            self.index[c] = i
            self.cells.append(c)
            self.xy[i] = c
            self.nb.append(None)
            if c in self.obstacles:
                self.blocked |= 1 << i
        return i

    def nbrs(self, i: int) -> tuple[int, ...]:
        t = self.nb[i]
        if t is None:
            x, y = self.cells[i]
            t = (self.idx((x + 1, y)), self.idx((x, y + 1)),
                 self.idx((x - 1, y)), self.idx((x, y - 1)))
            self.nb[i] = t
        return t

    def mask(self, cells) -> int:
        m = 0
        for c in cells:
            m |= 1 << self.idx(c)
        return m


def _bits(m: int) -> list[int]:
    out = []
    while m:
        low = m & -m
        out.append(low.bit_length() - 1)
        m ^= low
    return out


def _bfs(grid: _Grid, src: int, mask: int) -> dict[int, int]:
    """Walking distances from ``src`` over the tiles of ``mask``."""
    dist = {src: 0}
    queue = deque((src,))
    nb = grid.nb
    nbrs = grid.nbrs
    while queue:
        c = queue.popleft()
        d = dist[c] + 1
        for x in nb[c] or nbrs(c):
            if (mask >> x) & 1 and x not in dist:
                dist[x] = d
                queue.append(x)
    return dist


def _path(grid: _Grid, src: int, dst: int, mask: int) -> list[int]:
    """A shortest walk ``src → dst`` over ``mask`` (both included)."""
    parent = {src: -1}
    queue = deque((src,))
    while queue:
        c = queue.popleft()
        if c == dst:
            break
        for x in grid.nbrs(c):
            if (mask >> x) & 1 and x not in parent:
                parent[x] = c
                queue.append(x)
    out = [dst]
    while parent[out[-1]] != -1:
        out.append(parent[out[-1]])
    out.reverse()
    return out


class _Search:
    """One A* run; see the module docstring."""

    def __init__(self, instance: Instance, cost: CostModel, weight: float,
                 decay: float, max_states: int, deadline: float | None,
                 use_region: bool, use_moment: bool = True):
        self.inst = instance
        self.cost = cost
        self.me, self.ml = cost.move_empty, cost.move_loaded
        self.pk, self.dp = cost.pickup, cost.dropoff
        self.mm = min(self.me, self.ml)
        self.reloc = self.ml < self.me  # generate q = p trips
        self.w = weight
        self.decay = decay
        self.max_states = max_states
        self.deadline = deadline
        self.clock = time.perf_counter
        self.use_region = use_region
        self.L = TripMetric(cost)
        self.grid = _Grid(frozenset(instance.obstacles))
        g = self.grid
        self.S = g.mask(instance.start)
        self.T = g.mask(instance.target)
        self.r0 = g.idx(instance.robot)
        self.tcells = sorted(instance.target)
        self.use_moment = use_moment
        self.tlo = [min(c[a] for c in self.tcells) for a in (0, 1)]
        self.thi = [max(c[a] for c in self.tcells) for a in (0, 1)]
        self.scells = sorted(instance.start)
        self.mcache: dict[int, float] = {}
        self.scache: dict[int, list] = {}
        self.scache_size = 4000
        self.allowed: dict[int, bool] = {}
        self._sxy: np.ndarray | None = None
        self._txy: np.ndarray | None = None
        self._lst: np.ndarray | None = None
        self._lnp: np.ndarray | None = None
        self.UB = math.inf        # cost of the incumbent (or `upper`)
        self.UB_has_sched = False
        self.inc_key: int | None = None
        self.inc_sched: Schedule | None = None
        self.region_slack = math.inf
        self.info: dict[int, tuple[float, int, int]] = {}
        self.expanded = 0
        self.generated = 0
        self.reopened = 0
        self.dominated = 0
        self.stop_reason = ""
        self.extra_root = 0.0  # e.g. lower_bounds.best_lower_bound
        self.potential = None  # a lower_bounds.flow_lp.FlowPotential

    # ------------------------------------------------------------ bounds
    def bounds(self, mask: int, r: int) -> tuple[float, float]:
        """``(M(C), h(C, r))`` through one compiled kernel call
        (:func:`solvers.astar_kernels.state_bounds`); ``M`` is cached on
        the mask."""
        T = self.T
        out = mask & ~T
        inn = T & ~mask
        nb = ((mask | T).bit_length() >> 3) + 1
        m0 = self.mcache.get(mask)
        rx, ry = self.grid.cells[r]
        c = self.cost
        tlo, thi = self.tlo, self.thi
        m, far, mom = _k.state_bounds(
            np.frombuffer(out.to_bytes(nb, "little"), np.uint8),
            np.frombuffer(inn.to_bytes(nb, "little"), np.uint8),
            self.grid.xy, rx, ry, -1.0 if m0 is None else m0, c.pickup,
            c.dropoff, c.move_loaded, c.move_empty, tlo[0], thi[0], tlo[1],
            thi[1], self.use_moment, GRID_MAX)
        if m0 is None:
            if len(self.mcache) > 3_000_000:
                self.mcache.clear()
            self.mcache[mask] = m
        cf = (self.pk * out.bit_count() + self.dp * inn.bit_count()
              + self.mm * far)
        h = max(m, cf, mom)
        if self.potential is not None:
            cells = self.grid.cells
            h = max(h, self.potential.value(
                frozenset(cells[i] for i in _bits(mask)), cells[r]))
        return m, h

    def M(self, mask: int) -> float:
        v = self.mcache.get(mask)
        if v is not None:
            return v
        return self.bounds(mask, self.r0)[0]

    def count(self, mask: int) -> float:
        return (self.pk * (mask & ~self.T).bit_count()
                + self.dp * (self.T & ~mask).bit_count())

    def h(self, mask: int, r: int) -> float:
        """``max(M, CF, moment)`` (see the module docstring)."""
        return self.bounds(mask, r)[1]

    def is_allowed(self, q: int) -> bool:
        """Proven region test for dropping on cell index ``q``: the
        smallest excess ``L(s,v) + L(v,t) − L(s,t)`` over S × T, in numpy
        (O(|S|·|T|) per new cell, once)."""
        if self.region_slack == math.inf:
            return True
        a = self.allowed.get(q)
        if a is None:
            if self._sxy is None:
                self._sxy = np.asarray(self.scells, dtype=np.int64)
                self._txy = np.asarray(self.tcells, dtype=np.int64)
                dst = np.abs(self._sxy[:, None, :]
                             - self._txy[None, :, :]).sum(axis=2)
                self._lst = self._ltab(dst)
            v = np.asarray(self.grid.cells[q], dtype=np.int64)
            lsv = self._ltab(np.abs(self._sxy - v).sum(axis=1))
            lvt = self._ltab(np.abs(self._txy - v).sum(axis=1))
            best = float((lsv[:, None] + lvt[None, :] - self._lst).min())
            a = best <= self.region_slack + _EPS
            self.allowed[q] = a
        return a

    def _ltab(self, d: np.ndarray) -> np.ndarray:
        """The trip metric L applied elementwise to distances ``d``."""
        top = int(d.max()) if d.size else 0
        if self._lnp is None or top >= len(self._lnp):
            self._lnp = np.asarray(self.L.upto(max(top, 512)),
                                   dtype=np.float64)
        return self._lnp[d]

    def set_region(self) -> None:
        if self.use_region and math.isfinite(self.UB):
            slack = self.UB - self.M(self.S)
            if slack < self.region_slack:
                self.region_slack = slack
                self.allowed.clear()
                self.scache.clear()

    # ------------------------------------------------------------ search
    def expand(self, key: int, g: float, heap: list) -> None:
        grid = self.grid
        mask = key >> _SH
        r = key & (_MAXCELLS - 1)
        me, ml, pkdp = self.me, self.ml, self.pk + self.dp
        info = self.info
        T = self.T
        w = self.w
        Mc = self.M(mask)
        thresh = self.UB - _EPS if self.UB_has_sched else self.UB + _EPS
        dr = _bfs(grid, r, mask)
        # Dominance: (C, r'') with g'' + me·d_C(r'', r) <= g makes this
        # state useless (walk r'' -> r first); ties broken by cell index,
        # so the relation is acyclic and a dominator is always kept.
        base_key = mask << _SH
        for r2, d2 in dr.items():
            if r2 == r:
                continue
            e = info.get(base_key | r2)
            if e is not None:
                g2 = e[0]
                if g2 + me * d2 <= g + _EPS and (g2 < g - _EPS or r2 < r):
                    self.dominated += 1
                    return
        info_get = info.get
        push = heapq.heappush
        for p, alist, drops, hmin in self.static(mask, Mc):
            if len(alist) == 1:
                a, da = alist[0]
                base = me * dr[a]
                if g + base + pkdp + hmin > thresh:
                    continue
                cost_u = None
            else:
                base = min(me * dr[a] for a, _ in alist)
                if g + base + pkdp + hmin > thresh:
                    continue
                cost_u = {}
                for a, da in alist:
                    b = me * dr[a]
                    for u, d in da.items():
                        v = b + ml * d
                        if v < cost_u.get(u, math.inf):
                            cost_u[u] = v
            for _q, m2, hq, us in drops:
                if cost_u is None:
                    lst = [(base + ml * da[u], u) for u in us]
                else:
                    lst = [(cost_u[u], u) for u in us]
                if len(lst) > 1:
                    lst.sort()
                    lo = lst[0][0] + 2 * me - _EPS
                else:
                    lo = math.inf
                bmin = lst[0][0]
                if g + bmin + pkdp + hq > thresh:
                    continue
                kb = m2 << _SH
                for bu, u in lst:
                    if bu > bmin and bu >= lo:
                        break  # a sibling is 2 empty moves away
                    g2 = g + bu + pkdp
                    if g2 + hq > thresh:
                        break
                    k2 = kb | u
                    old = info_get(k2)
                    if old is not None:
                        if old[0] <= g2 + _EPS:
                            continue
                        self.reopened += 1
                    info[k2] = (g2, key, p)
                    self.generated += 1
                    if m2 == T:
                        self.new_incumbent(k2, g2, heap)
                        thresh = self.UB - _EPS
                        w = self.w  # the decayed weight keys the rest
                        continue
                    push(heap, (g2 + w * hq, -g2, k2, 0))

    def static(self, mask: int, Mc: float) -> list:
        """The robot-independent part of expanding ``mask`` (cached):
        per removable ``p``: the loaded distances from each tile next to
        it, the legal drops ``(q, C', key lower bound, us)`` with ``us``
        the tiles next to ``q``, and the smallest of those bounds."""
        st = self.scache.get(mask)
        if st is not None:
            return st
        grid = self.grid
        nbrs = grid.nbrs
        cells = grid.cells
        blocked = grid.blocked
        T = self.T
        mget = self.mcache.get
        allowed = self.is_allowed
        tiles = _bits(mask)
        n1 = len(tiles) - 1
        # Empty cells next to C, each with its tiles (the drop frontier).
        front: dict[int, list[int]] = {}
        for u in tiles:
            for q in nbrs(u):
                if (mask >> q) & 1 or (blocked >> q) & 1:
                    continue
                lst = front.get(q)
                if lst is None:
                    front[q] = [u]
                else:
                    lst.append(u)
        cnt = self.count(mask)
        pk, dp = self.pk, self.dp
        # per drop cell: index, tiles next to it, coordinates, its bit and
        # the change of the count bound when it is filled
        fr = [(q, us, cells[q], 1 << q, -dp if (T >> q) & 1 else pk)
              for q, us in front.items() if allowed(q)]
        xs = [cells[u][0] for u in tiles]
        ys = [cells[u][1] for u in tiles]
        Lt = self.L.upto(max(xs) - min(xs) + max(ys) - min(ys) + 2)
        st = []
        for p in tiles:
            cp = mask ^ (1 << p)
            alist = []
            for a in nbrs(p):
                if not (cp >> a) & 1:
                    continue
                da = _bfs(grid, a, cp)
                if len(da) < n1:
                    alist = None  # p is a cut tile
                    break
                alist.append((a, da))
            if not alist:
                continue
            px, py = cells[p]
            cnt_p = cnt + (dp if (T >> p) & 1 else -pk)
            out = []
            hmin = math.inf
            for q, us, (qx, qy), qb, dq in fr:
                if p in us:
                    us = [u for u in us if u != p]
                    if not us:
                        continue
                m2 = cp | qb
                hq = Mc - Lt[abs(px - qx) + abs(py - qy)]
                c2 = cnt_p + dq
                if c2 > hq:
                    hq = c2
                hm = mget(m2)
                if hm is not None and hm > hq:
                    hq = hm
                if hq < hmin:
                    hmin = hq
                out.append((q, m2, hq, us))
            if self.reloc:
                us = [u for u in nbrs(p) if (cp >> u) & 1]
                hq = max(Mc, cnt)
                hmin = min(hmin, hq)
                out.append((p, mask, hq, us))
            st.append((p, alist, out, hmin))
        sc = self.scache
        if len(sc) >= self.scache_size:
            del sc[next(iter(sc))]
        sc[mask] = st
        return st

    def new_incumbent(self, key: int, g: float, heap: list) -> None:
        self.UB = g
        self.UB_has_sched = True
        self.inc_key = key
        self.inc_sched = None
        self.set_region()
        if self.w > 1 and self.decay < 1:
            w0 = self.w
            self.w = max(1.0, 1 + (w0 - 1) * self.decay)
            if self.w != w0:
                rekey = []
                for f, ng, k, ex in heap:
                    gg = -ng
                    hl = (f - gg) / w0
                    if gg + hl < g - _EPS:
                        rekey.append((gg + self.w * hl, ng, k, ex))
                heap[:] = rekey
                heapq.heapify(heap)

    def open_bound(self, heap: list) -> float:
        """``min over open of g + h`` (valid lower bound on OPT)."""
        best = math.inf
        w = self.w
        for f, ng, _key, _ex in heap:
            v = -ng + (f + ng) / w
            if v < best:
                best = v
        return best

    def run(self) -> tuple[bool, float]:
        """Search; returns ``(proved, lower_bound)``."""
        start = (self.S << _SH) | self.r0
        self.info[start] = (0.0, -1, -1)
        self.set_region()
        h0 = self.h(self.S, self.r0)
        self.root_bound = max(h0, self.extra_root)
        if self.root_bound >= self.UB - _EPS and self.UB_has_sched:
            return True, self.UB
        heap: list = [(self.w * h0, 0.0, start, 2)]
        info = self.info
        tick = 0
        while heap:
            tick += 1
            if tick & 7 == 0:
                if (self.deadline is not None
                        and self.clock() > self.deadline):
                    self.stop_reason = "time limit"
                    break
                if len(info) > self.max_states:
                    self.stop_reason = "state limit"
                    break
            f, ng, key, exact = heap[0]
            g = -ng
            if self.w == 1 and f >= self.UB - _EPS and self.UB_has_sched:
                return True, self.UB
            heapq.heappop(heap)
            if info[key][0] < g - _EPS:
                continue  # stale
            if g + (f - g) / self.w >= self.UB - _EPS and self.UB_has_sched:
                continue  # cannot improve on the incumbent
            if exact < 2:
                # The key was a cheap bound from the parent; evaluate the
                # full heuristic once and re-queue if it rose.
                hx = self.h(key >> _SH, key & (_MAXCELLS - 1))
                f2 = g + self.w * hx
                if f2 > f + _EPS:
                    heapq.heappush(heap, (f2, ng, key, 2))
                    continue
            self.expanded += 1
            self.expand(key, g, heap)
        else:
            # Open list exhausted: everything below the incumbent is seen.
            return True, self.UB
        lb = max(self.open_bound(heap), self.root_bound)
        return False, min(lb, self.UB)

    # ------------------------------------------------------------ output
    def schedule_of(self, key: int) -> Schedule:
        """Rebuild the operations of the plan ending in state ``key``."""
        chain = []
        while key != -1:
            _g, parent, p = self.info[key]
            chain.append((key, parent, p))
            key = parent
        chain.reverse()
        grid = self.grid
        cells = grid.cells
        ops: list[Op] = []
        me, ml = self.me, self.ml
        for key, parent, p in chain[1:]:
            mask, r = parent >> _SH, parent & (_MAXCELLS - 1)
            m2, u = key >> _SH, key & (_MAXCELLS - 1)
            cp = mask ^ (1 << p)
            qbits = m2 & ~cp
            q = qbits.bit_length() - 1
            dr = _bfs(grid, r, mask)
            best = None
            for a in grid.nbrs(p):
                if not (cp >> a) & 1:
                    continue
                da = _bfs(grid, a, cp)
                if u not in da:
                    continue
                v = me * dr[a] + ml * da[u]
                if best is None or v < best[0] - _EPS:
                    best = (v, a)
            assert best is not None
            a = best[1]
            for c in _path(grid, r, a, mask)[1:]:
                ops.append(Op(MOVE, *cells[c]))
            ops.append(Op(PICKUP, *cells[p]))
            for c in _path(grid, a, u, cp)[1:]:
                ops.append(Op(MOVE, *cells[c]))
            ops.append(Op(DROPOFF, *cells[q]))
        return Schedule(self.inst.robot, tuple(ops))


def _seed_schedule(instance: Instance, cost: CostModel,
                   initial: Schedule | None, use_glc: bool,
                   time_limit: float | None) -> tuple[Schedule | None, str]:
    """The cheapest valid schedule among ``initial``, GLC's and CH2C's
    (CH2C is far cheaper than GLC on large separated inputs)."""
    cands: list[tuple[float, Schedule, str]] = []
    if initial is not None:
        v = verify(instance, initial, cost)
        if v.ok:
            cands.append((v.cost, initial, "initial"))
    if use_glc:
        import importlib

        tl = None if time_limit is None else max(1.0, 0.05 * time_limit)
        for name in ("glc", "ch2c"):
            try:
                fn = getattr(importlib.import_module(f"heuristics.{name}"),
                             name)
                res = fn(instance, cost=cost, time_limit=tl)
            except Exception:  # a broken heuristic must not stop A*
                continue
            if res.schedule is not None:
                v = verify(instance, res.schedule, cost)
                if v.ok:
                    cands.append((v.cost, res.schedule, name))
    if not cands:
        return None, ""
    c = min(cands, key=lambda t: t[0])
    return c[1], c[2]


def _polish(instance: Instance, cost: CostModel, sched: Schedule,
            deadline: float, now: Any) -> tuple[Schedule, dict[str, Any]]:
    """Exact-A* windows (:func:`solvers.windows.improve`) on ``sched``
    until ``deadline``; the input schedule if anything goes wrong."""
    if now() >= deadline:
        return sched, {}
    try:
        return improve(instance, sched, cost, deadline=deadline,
                       window_time=0.5, clock=now,
                       solve_window=astar_window)
    except Exception:  # polishing must never stop the exact search
        return sched, {}


def _setup(s: _Search, sched: Schedule | None, sched_cost: float,
           upper: float | None) -> None:
    if sched is not None:
        s.UB, s.UB_has_sched = sched_cost, True
        s.inc_sched = sched
    if upper is not None and upper < s.UB:
        s.UB, s.UB_has_sched = float(upper), False


ENGINES = ("auto", "compiled", "python")
#: Default state limits (``max_states=None``): about 0.8 GB of tables per
#: 4 M states in the compiled core, far more as Python objects.
MAX_STATES = {"compiled": 12_000_000, "python": 4_000_000}


def _new_search(engine: str, instance: Instance, cost: CostModel,
                weight: float, decay: float, max_states: int | None,
                deadline: float | None, region: bool, moment: bool,
                clock: Any, extra: float, sched: Schedule | None,
                sched_cost: float, upper: float | None,
                potential: Any = None) -> tuple[Any, str]:
    """A search with its incumbent set: the compiled core
    (:class:`solvers.astar_core.CoreSearch`) unless ``engine`` is
    ``"python"`` or the instance does not fit it (then :class:`_Search`,
    the reference); also the reason of a fallback."""
    why = ""
    if engine != "python":
        from solvers.astar_core import CoreSearch

        cs = CoreSearch(instance, cost, weight, decay,
                        max_states or MAX_STATES["compiled"], deadline,
                        region, moment)
        cs.clock = clock
        cs.extra_root = extra
        cs.potential = potential
        _setup(cs, sched, sched_cost, upper)  # type: ignore[arg-type]
        if cs.prepare():
            return cs, ""
        why = cs.fit_reason
    s = _Search(instance, cost, weight, decay,
                max_states or MAX_STATES["python"], deadline, region, moment)
    s.clock = clock
    s.extra_root = extra
    s.potential = potential
    _setup(s, sched, sched_cost, upper)
    return s, why


def _engine_meta(s: Any) -> dict[str, Any]:
    """Engine name, states and cells of either engine (and the pop
    counters of the compiled one)."""
    if isinstance(s, _Search):
        return {"engine": "python", "states": len(s.info),
                "cells": len(s.grid.cells)}
    return {"engine": "compiled", "states": s.n_states,
            "cells": s.n_cells, "pops": s.pops, "rekeyed": s.rekeyed}


def _safe_run(s: _Search) -> tuple[bool, float]:
    try:
        return s.run()
    except MemoryError:
        s.stop_reason = "memory"
        return False, min(getattr(s, "root_bound", 0.0), s.UB)


def root_potential(instance: Instance, cost: CostModel,
                   time_limit: float | None) -> Any:
    """The flow-LP potential of the start, or ``None`` (declined,
    unsolved within ``time_limit``, or the bounds package missing or
    failing); also the potential rows of ``cpsat`` / ``ilp``."""
    try:
        from lower_bounds.flow_lp import TIME_LIMIT, flow_lp_potential
    except ImportError:
        return None
    lim = TIME_LIMIT if time_limit is None else min(TIME_LIMIT, time_limit)
    if lim <= 0:
        return None
    try:
        return flow_lp_potential(instance, cost=cost, time_limit=lim)
    except Exception:  # a broken bound must not stop A*
        return None


def _path_potentials(instance: Instance, cost: CostModel, root: Any,
                     sched: Schedule, count: int,
                     time_limit: float | None) -> Any:
    """``root`` and the flow-LP potentials of ``count`` states spread
    evenly over ``sched``'s states between trips (after each drop, the
    goal excluded), as a :class:`lower_bounds.flow_lp.PotentialSet`."""
    try:
        from lower_bounds.flow_lp import TIME_LIMIT, flow_lp_potentials
        from lower_bounds.state import State
    except ImportError:
        return root
    tiles, r, states = set(instance.start), instance.robot, []
    for op in sched.operations:
        if op.kind == MOVE:
            r = op.cell
        elif op.kind == PICKUP:
            tiles.discard(op.cell)
        else:
            tiles.add(op.cell)
            states.append(State(frozenset(tiles), r, False))
    states = states[:-1]
    if not states:
        return root
    step = len(states) / count
    picks = sorted({int(k * step + step / 2) for k in range(count)})
    picks = [states[k] for k in picks]  # (count−1)·step + step/2 < len
    lim = TIME_LIMIT if time_limit is None else time_limit
    try:
        return flow_lp_potentials(instance, picks, cost, lim, first=root)
    except Exception:  # a broken bound must not stop A*
        return root


#: ``root_bounds`` defaults on from this many tiles (``bench_astar``
#: frontier: n <= 6 proved in at most 0.3 s CPU, 1.4 s at n = 4).
ROOT_BOUNDS_MIN_N = 7


def astar_window(instance: Instance, cost: CostModel, time_limit: float,
                 initial: Schedule, clock: str) -> Result:
    """The window solver of :func:`solvers.windows.improve`: exact A* from
    ``initial`` (its upper bound) without a warm start or root bounds."""
    return astar(instance, cost=cost, time_limit=time_limit,
                 initial=initial, use_glc=False, warm=0.0,
                 root_bounds=False, clock=clock)


def astar(instance: Instance, *, cost: CostModel | None = None,
          time_limit: float | None = None, seed: int = 0,
          max_states: int | None = None, upper: float | None = None,
          initial: Schedule | None = None, weight: float = 1.0,
          decay: float = 0.5, use_glc: bool = True, region: bool = True,
          clock: str = "wall", root_bounds: bool | None = None,
          known_bound: float | None = None,
          root_share: float = 0.2,
          warm: float = 0.1, warm_weight: float = 2.0,
          warm_lns: float = 0.5,
          moment: bool = True, engine: str = "auto",
          lp_potential: bool | None = None,
          path_potentials: int = 0, path_share: float = 0.1,
          **params: Any) -> Result:
    """Exact (``weight = 1``) or bounded-suboptimal A* scheduler.

    Parameters
    ----------
    instance : Instance
        Obstacles are supported (no drop on an obstacle).
    cost : CostModel
        Any non-negative weights; the heuristic is admissible for it.
    time_limit : float, optional
        Seconds of search (the GLC and CH2C seeds take 5 % each, at least 1 s).
    seed : int
        Unused (the search is deterministic); recorded.
    max_states : int, optional
        Stop (``timeout``, reason "state limit") above this many states;
        default :data:`MAX_STATES` of the engine that runs (12 M compiled,
        about 2.5 GB; 4 M Python).
    upper : float, optional
        A known upper bound on the optimum (prunes ``f > upper``).
    initial : Schedule, optional
        A known schedule: the incumbent and a proven region.
    weight : float
        ``f = g + weight·h``; ``1`` is exact A*, ``> 1`` gives every
        incumbent within ``weight·OPT`` (anytime with ``decay``).
    decay : float
        After each improvement with ``weight > 1``: ``w ← 1 + decay·(w−1)``.
    use_glc : bool
        Seed the incumbent with the cheaper of GLC's and CH2C's schedules
        (each given 5 % of the time limit, at least 1 s).
    region : bool
        Restrict drops to the proven region when an upper bound is known.
    warm : float
        With ``weight = 1`` and a time limit: spend this fraction of it on
        a weighted run (``warm_weight``) first, for a better incumbent;
        its schedule is only a seed, the proof comes from the exact run.
    warm_weight : float
        Weight of the warm-start run.
    warm_lns : float
        Share of the warm-start time given to large-neighbourhood search
        (:func:`solvers.windows.improve`: exact A* on windows of consecutive
        trips) on the weighted run's schedule, after that run. It only
        improves the incumbent (a verified schedule, never the proof); on
        n = 12 separated and two-bisector instances 3 s of it cut the
        weighted run's cost by 10–15 %. Also used after an exact run that
        stopped early on its state limit.
    root_bounds : bool, optional
        Also take ``lower_bounds.best_lower_bound`` (when importable) as a
        bound at the root; it can only raise the reported lower bound.
        Default: from :data:`ROOT_BOUNDS_MIN_N` tiles on (below, the
        search proves every instance in well under a second, faster than
        the flow LP it would wait for).
    known_bound : float, optional
        A proven lower bound the caller has already computed (e.g. that
        same ``best_lower_bound``): taken at the root instead of
        computing the library's bounds again (``root_bounds`` is then
        ignored).
    root_share : float
        Share of ``time_limit`` the library's expensive root bounds
        (``flow_lp``, ``marginal``) may take (default a fifth).
    moment : bool
        Also use :func:`lower_bounds.moment.moment_bound` in the heuristic
        (admissible; the search re-opens states, so optimality holds).
    clock : str
        ``"wall"`` (default) or ``"process"``: which clock ``time_limit``
        counts (process time makes benchmarks fair on a shared CPU).
    engine : str
        ``"auto"`` / ``"compiled"``: the numba core
        (:mod:`solvers.astar_core`) when numba is available and a finite
        upper bound gives a proven region it supports, else the Python
        search; ``"python"`` forces the reference. ``meta["engine"]``
        records which one ran (the exact run's).
    lp_potential : bool, optional
        Add the flow-LP potential of the start
        (:func:`lower_bounds.flow_lp.flow_lp_potential`: the root LP's
        duals, a linear bound valid for every state) to the heuristic's
        maximum; default: with ``root_bounds``. It takes one LP solve
        (shared with the ``flow_lp`` root bound, within ``root_share`` of
        the time limit; alone, a tenth) and about a microsecond per
        state. ``meta["potential"]`` says whether it ran.
    path_potentials, path_share : int, float
        With the potential and an incumbent schedule after the warm start:
        also solve the flow LPs of up to ``path_potentials`` states spread
        evenly over the incumbent's states between trips (at most
        ``path_share`` of the time limit) and take the maximum of all the
        potentials (:class:`lower_bounds.flow_lp.PotentialSet`; each one
        is valid for every state, and tight near its own state, so the
        set is tight along a near-optimal path). Default ``0`` (the root
        potential only): at n = 11 (8 instances, 60 s CPU) six potentials
        proved no more instances and ended with lower bounds on 4 of the 6
        timed-out ones (the LPs' time and the k-fold potential per state
        cost more search than the higher h saves), although at n = 7 they
        cut the Python engine's expansions by 1–67 %.
        ``meta["potentials"]`` counts them.

    Returns
    -------
    Result
        ``optimal`` with a schedule on proof; ``timeout`` with the best
        schedule known (or none) and ``lower_bound`` the best proven bound;
        ``infeasible`` when the reachable state space was exhausted
        without an upper bound; ``failed`` when ``upper`` was too small.
    """
    cost = cost or CostModel.unit()
    t0, p0 = time.perf_counter(), time.process_time()
    prm = dict(params, weight=weight, max_states=max_states, region=region,
               clock=clock, warm=warm, warm_lns=warm_lns, moment=moment,
               engine=engine)
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}")
    name = instance.name
    if instance.start == instance.target:
        return Result("astar", name, Status.OPTIMAL,
                      Schedule(instance.robot, ()), lower_bound=0.0,
                      params=prm)
    if weight < 1:
        raise ValueError("weight must be >= 1")
    seed_sched, seed_src = _seed_schedule(instance, cost, initial, use_glc,
                                          time_limit)
    if clock not in ("wall", "process"):
        raise ValueError("clock must be 'wall' or 'process'")
    now = time.process_time if clock == "process" else time.perf_counter
    deadline = None if time_limit is None else (
        (t0 if clock == "wall" else p0) + time_limit)
    if root_bounds is None:
        root_bounds = instance.n >= ROOT_BOUNDS_MIN_N
    want_potential = lp_potential or (lp_potential is None and root_bounds)
    library = known_bound is None and root_bounds
    # the expensive root bounds (LPs) may take root_share of the time; the
    # potential's LP is the flow_lp bound's, solved once for both (alone,
    # it may take a tenth)
    share = root_share if library else 0.1
    b_end = (None if time_limit is None
             else time.perf_counter() + share * time_limit)
    potential = None
    held: dict[str, float] = {}
    if want_potential:
        potential = root_potential(
            instance, cost,
            None if b_end is None else b_end - time.perf_counter())
        if potential is not None and library:
            from lower_bounds.flow_lp import lp_value_bound

            held["flow_lp"] = lp_value_bound(potential.root, cost)
    if known_bound is not None:
        extra, extra_src = float(known_bound), "caller"
    elif root_bounds:
        from solvers.certify import library_bound

        got, extra_src = library_bound(
            instance, cost,
            None if b_end is None else max(0.0, b_end - time.perf_counter()),
            held)
        if got is None:  # the bounds raised: the heuristic's root stands
            extra, extra_src = 0.0, None
        else:
            extra = got
    else:
        extra, extra_src = 0.0, None
    seed_cost = math.inf
    if seed_sched is not None:
        seed_cost = verify(instance, seed_sched, cost).cost
    warm_cost = None
    polish_meta: dict[str, Any] = {}
    wproved = False
    why = ""
    if (weight == 1 and warm > 0 and time_limit is not None
            and time_limit > 0):
        # Warm start: a short weighted run for a better incumbent (which
        # also tightens the proven region and the f >= UB pruning).
        w_start = now()
        w_end = w_start + warm * time_limit * (1.0 - min(warm_lns, 1.0))
        ws, _why = _new_search(engine, instance, cost, warm_weight, 1.0,
                               max_states, w_end,
                               region, moment, now, extra, seed_sched,
                               seed_cost, upper, potential)
        wproved, _ = _safe_run(ws)
        if ws.inc_key is not None:
            wsched = ws.schedule_of(ws.inc_key)
            wcost = verify(instance, wsched, cost).cost
            warm_cost = wcost
            if wcost < seed_cost:
                seed_sched, seed_cost = wsched, wcost
                seed_src = f"warm w={warm_weight:g}"
        if not wproved and warm_lns > 0 and seed_sched is not None:
            ws = None  # free the weighted run's tables first
            psched, pstats = _polish(instance, cost, seed_sched,
                                     w_start + warm * time_limit, now)
            polish_meta = {"polish_windows": pstats.get("windows", 0),
                           "polish_cost": pstats.get("final_cost")}
            pcost = verify(instance, psched, cost).cost
            if pcost < seed_cost:
                seed_sched, seed_cost = psched, pcost
                seed_src += " + lns windows"
    if (potential is not None and not wproved and path_potentials > 0
            and seed_sched is not None):
        potential = _path_potentials(
            instance, cost, potential, seed_sched, path_potentials,
            None if time_limit is None else path_share * time_limit)
    if wproved:
        # The weighted run exhausted everything below its incumbent (with
        # re-opening): that is a proof as well.
        s, (proved, lb) = ws, (True, ws.UB)
    else:
        ws = None  # free the warm run's tables before the exact run
        s, why = _new_search(engine, instance, cost, weight, decay,
                             max_states, deadline, region, moment, now,
                             extra, seed_sched, seed_cost, upper, potential)
        proved, lb = _safe_run(s)
    sched = s.inc_sched  # the seed schedule, if any
    if s.inc_key is not None:
        sched = s.schedule_of(s.inc_key)
    meta: dict[str, Any] = {
        **_engine_meta(s),
        "expanded": s.expanded, "generated": s.generated,
        "reopened": s.reopened, "dominated": s.dominated,
        "root_bound": getattr(s, "root_bound", None),
        "root_bound_source": extra_src if extra_src and extra >= getattr(
            s, "root_bound", 0.0) - _EPS else "heuristic",
        "final_weight": s.w,
        "potential": potential is not None,
        "potentials": (0 if potential is None
                       else len(getattr(potential, "members", (0,)))),
        "seed_source": seed_src or None,
        "seed_cost": None if seed_cost == math.inf else seed_cost,
        "warm_cost": warm_cost,
        "region_slack": (None if s.region_slack == math.inf
                         else s.region_slack),
        **polish_meta,
    }
    if why:
        meta["engine_fallback"] = why
    if proved:
        if sched is not None and (s.UB_has_sched or s.inc_key is not None):
            meta["bound_source"] = "search"
            return Result("astar", name, Status.OPTIMAL, sched,
                          lower_bound=s.UB, params=prm, meta=meta)
        if math.isfinite(s.UB):
            meta["reason"] = f"no schedule of cost <= upper = {s.UB:g}"
            return Result("astar", name, Status.FAILED, None,
                          lower_bound=s.UB, params=prm, meta=meta)
        meta["reason"] = "reachable state space exhausted"
        return Result("astar", name, Status.INFEASIBLE, None,
                      params=prm, meta=meta)
    meta["reason"] = s.stop_reason
    meta["bound_source"] = ("search" if lb > getattr(s, "root_bound", 0.0)
                            + _EPS else meta["root_bound_source"])
    if all(float(q).is_integer() for q in (
            cost.move_empty, cost.move_loaded, cost.pickup, cost.dropoff)):
        # every schedule costs an integer (the potential's f-values are
        # not integers)
        lb = float(math.ceil(lb - 1e-6))
    if (sched is not None and warm > 0 and warm_lns > 0
            and weight == 1 and deadline is not None
            and deadline - now() > 1.0):
        # Stopped early (state limit): the time left polishes the schedule
        # (not in LNS windows, which call A* with warm = 0).
        psched, pstats = _polish(instance, cost, sched, deadline, now)
        if verify(instance, psched, cost).cost < verify(
                instance, sched, cost).cost:
            sched = psched
        meta["late_polish_windows"] = pstats.get("windows", 0)
    if sched is not None:
        c = verify(instance, sched, cost).cost
        meta["certified_ratio"] = c / lb if lb > 0 else None
    return Result("astar", name, Status.TIMEOUT, sched, lower_bound=lb,
                  params=prm, meta=meta)
