"""Compiled search core of the exact macro-trip A* (numba).

The same search as :class:`solvers.astar._Search` (``run``, ``expand``
and ``static``; read the module docstring of :mod:`solvers.astar` for the
state space, the heuristic and the guarantees), with the Python data
structures replaced by arrays:

* **Cell universe.** Fixed before the search: the cells of the proven
  region (``excess(v) <= UB − M(S)``, see ``_Search.is_allowed``) that
  are connected to ``S ∪ T`` through region cells, obstacles excluded,
  and (when ``mm = min(me, ml) > 0``) within ``⌊UB / mm⌋ + 1`` of the
  robot's start (a plan of cost ``≤ UB`` makes at most ``UB / mm``
  moves and drops next to the robot; this bounds the region when
  ``pk + dp`` is small, e.g. the λ-model). Every tile of a plan of cost
  ``≤ UB`` stays on these cells (a drop cell touches a tile), so nothing
  that can improve the incumbent is lost. When ``UB`` improves the
  region only shrinks: drops test ``excess[q] <= slack``. Neighbour
  table ``nb[cell, 4]`` in the order ``+x, +y, −x, −y`` (−1 outside).
  Without a finite ``UB`` (no seed schedule, no ``upper``) or above
  :data:`MAX_CELLS` cells, :func:`solvers.astar.astar` runs the Python
  engine instead.
* **Masks.** ``C`` is stored as the sorted row of its ``n`` cell indices
  (``n = |S|`` is constant), hashed by Zobrist keys (XOR of one random
  64-bit key per cell, so the hash of ``C − p + q`` is two XORs), in an
  open-addressing table; ``M(C)`` is cached per mask.
* **States.** ``(mask id, r)`` in a second open-addressing table with
  ``g``, the parent state and the picked cell ``p``.
* **Open list.** A binary heap in arrays ordered by ``(f, −g, −state)``
  (the newest state first among ties: in the weighted mode, where ties
  are frequent, first-in-first-out ties spent the time re-keying whole
  layers), with the ``exact`` flag of the lazy keys.

Per expansion the tiles get local indices; the walking BFS runs on a
local ``n × 4`` adjacency; the robot-independent part (cut tiles, loaded
distances, drop frontier, key bounds) is recomputed instead of cached.
The cached ``M(C')`` of a child mask enters its key only for drops that
pass the ``UB`` test without it (the mask lookup is needed then anyway).

Lazy keys are re-keyed on pop in two stages: first ``max(M, CF)`` (M
cached per mask), re-queued if the key rose; the moment term (the most
expensive kernel, about 8 µs at n = 10) only when that did not raise
the key. The full ``h`` is cached per state, so a re-opened state is
pushed with its exact key. A state is expanded only when its full ``h``
does not raise its key, as in the Python engine.
The heuristic calls :func:`solvers.astar_kernels.matching`,
:func:`~solvers.astar_kernels.far_moves`,
:func:`~solvers.astar_kernels.travel` and
:func:`~solvers.astar_kernels.moment` on decoded coordinates, as
:func:`~solvers.astar_kernels.state_bounds` does.

numba cannot read the clock: :class:`CoreSearch` runs the search in
chunks of pops and checks the deadline and the state limit in between;
it grows the tables when an expansion might overflow them. The schedule
is rebuilt in Python from the chain of ``(parent, p)``.

Differences from the Python engine that do not change the optimum: the
cell indices (hence the order of ties in the heap and the tie-break of
the dominance rule) differ, so the expansion counts differ slightly.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from typing import Any

import numpy as np

from instances.cost import CostModel
from instances.geometry import Cell, neighbours
from instances.instance import Instance
from instances.jit import HAVE_NUMBA, njit
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule
from lower_bounds.flow_lp import POTENTIAL_TOL
from lower_bounds.moment import GRID_MAX
from solvers import astar_kernels as _k

_EPS = 1e-9
MAX_CELLS = 200_000  # universe size above which the Python engine runs
CHUNK = 1024         # pops per compiled call
INIT_CAP = 1 << 14   # first table size (tables double when needed)

# int state slots
_NM, _NS, _NH, _EXP, _GEN, _REO, _DOM, _INC, _HAS, _POP, _REK = range(11)
# float state slots
_UB, _SLACK, _W, _MS = range(4)


# ---------------------------------------------------------------- tables
@njit(cache=True)
def _rehash(hv: np.ndarray, n: int, hcap: int) -> np.ndarray:
    """Open-addressing table (linear probing) of the entries ``0..n-1``
    with hashes ``hv``; ``hcap`` a power of two."""
    tab = np.full(hcap, -1, dtype=np.int32)
    m = hcap - 1
    for i in range(n):
        s = hv[i] & m
        while tab[s] != -1:
            s = (s + 1) & m
        tab[s] = i
    return tab


@njit(cache=True)
def _state_hash(mid: int, r: int) -> int:
    h = np.int64(mid) * np.int64(-7046029254386353131)
    h ^= np.int64(r) * np.int64(-4658895280553007687)
    return h ^ (h >> np.int64(29))


@njit(cache=True)
def _state_find(tab, st_m, st_r, mid, r, h):
    m = tab.shape[0] - 1
    s = h & m
    while True:
        i = tab[s]
        if i == -1:
            return -1, s
        if st_m[i] == mid and st_r[i] == r:
            return i, s
        s = (s + 1) & m


@njit(cache=True)
def _mask_find(tab, mk_c, mk_h, h, row, inC, stamp, pc, q):
    """The mask ``row − pc + q`` (``inC[c] == stamp`` marks ``row``):
    ``(id or −1, free slot)``."""
    m = tab.shape[0] - 1
    s = h & m
    n = row.shape[0]
    while True:
        i = tab[s]
        if i == -1:
            return -1, s
        if mk_h[i] == h:
            same = True
            for j in range(n):
                c = mk_c[i, j]
                if c == q:
                    continue
                if c == pc or inC[c] != stamp:
                    same = False
                    break
            if same:
                return i, s
        s = (s + 1) & m


@njit(cache=True)
def _less(hf, hg, hs, i, j):
    if hf[i] != hf[j]:
        return hf[i] < hf[j]
    if hg[i] != hg[j]:
        return hg[i] > hg[j]
    return hs[i] > hs[j]  # newest state first among ties


@njit(cache=True)
def _swap(hf, hg, hs, hx, i, j):
    hf[i], hf[j] = hf[j], hf[i]
    hg[i], hg[j] = hg[j], hg[i]
    hs[i], hs[j] = hs[j], hs[i]
    hx[i], hx[j] = hx[j], hx[i]


@njit(cache=True)
def _sift_down(hf, hg, hs, hx, i, n):
    while True:
        c = 2 * i + 1
        if c >= n:
            return
        if c + 1 < n and _less(hf, hg, hs, c + 1, c):
            c += 1
        if _less(hf, hg, hs, c, i):
            _swap(hf, hg, hs, hx, i, c)
            i = c
        else:
            return


@njit(cache=True)
def _push(hf, hg, hs, hx, n, f, g, s, x):
    hf[n] = f
    hg[n] = g
    hs[n] = s
    hx[n] = x
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if _less(hf, hg, hs, i, p):
            _swap(hf, hg, hs, hx, i, p)
            i = p
        else:
            break
    return n + 1


@njit(cache=True)
def _pop(hf, hg, hs, hx, n):
    n -= 1
    if n > 0:
        _swap(hf, hg, hs, hx, 0, n)
        _sift_down(hf, hg, hs, hx, 0, n)
    return n


# ------------------------------------------------------------- heuristic
@njit(cache=True)
def _potential(row, r, inT, inC, stamp, pot):
    """The flow-LP potential (the maximum over the members of a
    :class:`lower_bounds.flow_lp.PotentialSet`, or one
    :class:`lower_bounds.flow_lp.FlowPotential`) of the tiles ``row`` and
    robot ``r`` from its universe tables ``pot = (pv, pt, pr, kw, km, kr,
    kptr, kidx, kpp)``: ``pv[0]`` 1 when switched on, per member j
    ``pv[1 + j]`` the constant (tolerance included), ``pt[j]``/``pr[j]``
    the tile and robot terms per cell, its cuts ``kpp[j]..kpp[j+1]``
    (weight, premise cell, robot cells, and via ``kptr`` the cells that
    must be empty)."""
    pv, pt, pr, kw, km, kr, kptr, kidx, kpp = pot
    best = -np.inf
    for j in range(pt.shape[0]):
        v = pv[1 + j] + pr[j, r]
        for i in range(row.shape[0]):
            v += pt[j, row[i]]
        for k in range(kpp[j], kpp[j + 1]):
            if not kr[k, r]:
                continue
            m = km[k]
            if (inC[m] == stamp) == inT[m]:
                continue
            ok = True
            for q in range(kptr[k], kptr[k + 1]):
                if inC[kidx[q]] == stamp:
                    ok = False
                    break
            if ok:
                v += kw[k]
        if v > best:
            best = v
    return best


@njit(cache=True)
def _bounds(row, r, xy, inT, tcells, inC, stamp, m_known, fp, ip, mom,
            pot):
    """``(M(C), h(C, r))`` for the tiles ``row`` (``inC[c] == stamp``):
    :func:`solvers.astar_kernels.bounds_xy` plus the count part of
    count_far; the moment term and the flow-LP potential (when
    ``pot[0][0] != 0``) only when ``mom``."""
    me, ml, pk, dp = fp[0], fp[1], fp[2], fp[3]
    n = row.shape[0]
    k = 0
    for j in range(n):
        if not inT[row[j]]:
            k += 1
    o = np.empty((k, 2), dtype=np.int64)
    i = np.empty((k, 2), dtype=np.int64)
    a = 0
    for j in range(n):
        c = row[j]
        if not inT[c]:
            o[a, 0] = xy[c, 0]
            o[a, 1] = xy[c, 1]
            a += 1
    a = 0
    for j in range(tcells.shape[0]):
        c = tcells[j]
        if inC[c] != stamp:
            i[a, 0] = xy[c, 0]
            i[a, 1] = xy[c, 1]
            a += 1
    m, far, mv = _k.bounds_xy(o, i, xy[r, 0], xy[r, 1], m_known, pk, dp,
                              ml, me, ip[0], ip[1], ip[2], ip[3],
                              mom and ip[4] != 0 and k > 0, ip[6])
    h = m
    cf = pk * k + dp * k + min(me, ml) * far
    if cf > h:
        h = cf
    if mv > h:
        h = mv
    if mom and pot[0][0] != 0:
        pv = _potential(row, r, inT, inC, stamp, pot)
        if pv > h:
            h = pv
    return m, h


@njit(cache=True)
def _local_bfs(adj, n, src, skip, dist, queue):
    """Walking distances over the local adjacency ``adj`` from ``src``
    avoiding ``skip``; returns the number of cells reached."""
    for j in range(n):
        dist[j] = -1
    dist[src] = 0
    queue[0] = src
    head = 0
    tail = 1
    while head < tail:
        c = queue[head]
        head += 1
        d = dist[c] + 1
        for t in range(4):
            x = adj[c, t]
            if x >= 0 and x != skip and dist[x] < 0:
                dist[x] = d
                queue[tail] = x
                tail += 1
    return tail


# ---------------------------------------------------------------- search
@njit(cache=True)
def _root(xy, inT, tcells, zob, fp, ip, fs, ist, srow, r0, pot,
          mk_c, mk_M, mk_h, mk_tab, st_m, st_r, st_g, st_par, st_p, st_h,
          st_v, st_tab, hf, hg, hs, hx):
    """Insert the start mask and state; push the root; ``(M(S), h0)``."""
    ncell = xy.shape[0]
    inC = np.zeros(ncell, dtype=np.int64)
    for c in srow:
        inC[c] = 1
    h = np.int64(0)
    for c in srow:
        h ^= zob[c]
    mk_c[0, :] = srow
    mk_h[0] = h
    m, h0 = _bounds(srow, r0, xy, inT, tcells, inC, 1, -1.0, fp, ip,
                    True, pot)
    mk_M[0] = m
    mk_tab[h & (mk_tab.shape[0] - 1)] = 0
    sh = _state_hash(0, r0)
    st_m[0] = 0
    st_r[0] = r0
    st_g[0] = 0.0
    st_par[0] = -1
    st_p[0] = -1
    st_h[0] = sh
    st_v[0] = h0
    st_tab[sh & (st_tab.shape[0] - 1)] = 0
    ist[_NM] = 1
    ist[_NS] = 1
    ist[_NH] = _push(hf, hg, hs, hx, 0, fs[_W] * h0, 0.0, 0, 2)
    return m, h0


@njit(cache=True)
def _run_chunk(xy, nb, exc, inT, tcells, zob, fp, ip, fs, ist, budget,
               pot, mk_c, mk_M, mk_h, mk_tab, st_m, st_r, st_g, st_par, st_p,
               st_h, st_v, st_tab, hf, hg, hs, hx):
    """Pop up to ``budget`` states. Returns 0 (budget used), 1 (proved:
    the open minimum reached the incumbent), 2 (open list exhausted),
    3 (a table needs to grow), 4 (state limit)."""
    me, ml, pk, dp, decay = fp[0], fp[1], fp[2], fp[3], fp[4]
    pkdp = pk + dp
    reloc = ip[5] != 0
    max_states = ip[7]
    n = mk_c.shape[1]
    ncell = xy.shape[0]
    inC = np.zeros(ncell, dtype=np.int64)
    loc = np.zeros(ncell, dtype=np.int64)
    fstamp = np.zeros(ncell, dtype=np.int64)
    fidx = np.zeros(ncell, dtype=np.int64)
    stamp = 0
    adj = np.empty((n, 4), dtype=np.int64)
    dr = np.empty(n, dtype=np.int64)
    queue = np.empty(n, dtype=np.int64)
    da = np.empty((4, n), dtype=np.int64)
    alist = np.empty(4, dtype=np.int64)
    costu = np.empty(n)
    nfmax = 4 * n + 1
    fq = np.empty(nfmax, dtype=np.int64)
    fus = np.empty((nfmax, 4), dtype=np.int64)
    fnu = np.empty(nfmax, dtype=np.int64)
    dhq = np.empty(nfmax)
    dmid = np.empty(nfmax, dtype=np.int64)
    lus = np.empty(4, dtype=np.int64)
    lco = np.empty(4)
    newrow = np.empty(n, dtype=np.int32)
    # an expansion creates at most n·(4n + 1) masks and 4× that states
    need_m = n * nfmax + 1
    need_s = 4 * need_m + 1
    while budget > 0:
        nh = ist[_NH]
        if nh == 0:
            return 2
        if ist[_NS] > max_states:
            return 4
        if (ist[_NM] + need_m > mk_c.shape[0]
                or 2 * (ist[_NM] + need_m) > mk_tab.shape[0]
                or ist[_NS] + need_s > st_m.shape[0]
                or 2 * (ist[_NS] + need_s) > st_tab.shape[0]
                or nh + need_s + 1 > hf.shape[0]):
            return 3
        f = hf[0]
        g = hg[0]
        sid = hs[0]
        ex = hx[0]
        w = fs[_W]
        has = ist[_HAS] != 0
        if w == 1.0 and f >= fs[_UB] - _EPS and has:
            return 1
        ist[_NH] = _pop(hf, hg, hs, hx, nh)
        ist[_POP] += 1
        budget -= 1
        if st_g[sid] < g - _EPS:
            continue  # stale
        if g + (f - g) / w >= fs[_UB] - _EPS and has:
            continue  # cannot improve on the incumbent
        mid = st_m[sid]
        r = st_r[sid]
        row = mk_c[mid]
        stamp += 1
        for j in range(n):
            inC[row[j]] = stamp
            loc[row[j]] = j
        if ex < 2:
            # The key was a cheap bound from the parent. Stage 1: M and
            # count_far (M cached per mask); stage 2: the moment term.
            # Re-queue as soon as the key rises; a state is expanded only
            # once its full h (cached per state) does not raise its key.
            if st_v[sid] >= 0:
                f2 = g + w * st_v[sid]
                if f2 > f + _EPS:
                    ist[_NH] = _push(hf, hg, hs, hx, ist[_NH], f2, g, sid,
                                     2)
                    ist[_REK] += 1
                    continue
            elif ex == 0 and ip[4] != 0:
                m, hx_ = _bounds(row, r, xy, inT, tcells, inC, stamp,
                                 mk_M[mid], fp, ip, False, pot)
                mk_M[mid] = m
                f2 = g + w * hx_
                if f2 > f + _EPS:
                    ist[_NH] = _push(hf, hg, hs, hx, ist[_NH], f2, g, sid,
                                     1)
                    ist[_REK] += 1
                    continue
            if st_v[sid] < 0:
                m, hx_ = _bounds(row, r, xy, inT, tcells, inC, stamp,
                                 mk_M[mid], fp, ip, True, pot)
                mk_M[mid] = m
                st_v[sid] = hx_
            f2 = g + w * st_v[sid]
            if f2 > f + _EPS:
                ist[_NH] = _push(hf, hg, hs, hx, ist[_NH], f2, g, sid, 2)
                ist[_REK] += 1
                continue
        ist[_EXP] += 1
        # ------------------------------------------------ expand(sid, g)
        Mc = mk_M[mid]
        if Mc < 0:
            Mc, _h = _bounds(row, r, xy, inT, tcells, inC, stamp, -1.0,
                             fp, ip, False, pot)
            mk_M[mid] = Mc
        UB = fs[_UB]
        thresh = UB - _EPS if has else UB + _EPS
        for j in range(n):
            for t in range(4):
                c = nb[row[j], t]
                adj[j, t] = loc[c] if c >= 0 and inC[c] == stamp else -1
        rl = loc[r]
        _local_bfs(adj, n, rl, -1, dr, queue)
        dominated = False
        for j in range(n):
            if j == rl or dr[j] < 0:
                continue
            c = row[j]
            s2, _slot = _state_find(st_tab, st_m, st_r, mid, c,
                                    _state_hash(mid, c))
            if s2 >= 0:
                g2 = st_g[s2]
                if g2 + me * dr[j] <= g + _EPS and (g2 < g - _EPS or c < r):
                    dominated = True
                    break
        if dominated:
            ist[_DOM] += 1
            continue
        # drop frontier: empty allowed cells next to C, with their tiles
        slack = fs[_SLACK]
        nf = 0
        nout = 0
        for j in range(n):
            c = row[j]
            if not inT[c]:
                nout += 1
            for t in range(4):
                q = nb[c, t]
                if q < 0 or inC[q] == stamp or exc[q] > slack + _EPS:
                    continue
                if fstamp[q] != stamp:
                    fstamp[q] = stamp
                    fidx[q] = nf
                    fq[nf] = q
                    fnu[nf] = 0
                    nf += 1
                e = fidx[q]
                fus[e, fnu[e]] = j
                fnu[e] += 1
        cnt = pk * nout + dp * nout
        hmask = np.int64(0)
        for j in range(n):
            hmask ^= zob[row[j]]
        for pi in range(n):
            pc = row[pi]
            na = 0
            cut = False
            for t in range(4):
                a = adj[pi, t]
                if a < 0:
                    continue
                if _local_bfs(adj, n, a, pi, da[na], queue) < n - 1:
                    cut = True
                    break
                alist[na] = a
                na += 1
            if cut or na == 0:
                continue
            px = xy[pc, 0]
            py = xy[pc, 1]
            p_in_t = inT[pc]
            cnt_p = cnt + (dp if p_in_t else -pk)
            hmin = np.inf
            for e in range(nf):
                q = fq[e]
                nu = 0
                for t in range(fnu[e]):
                    if fus[e, t] != pi:
                        nu += 1
                if nu == 0:
                    dhq[e] = np.inf
                    continue
                d = abs(px - xy[q, 0]) + abs(py - xy[q, 1])
                hq = Mc - _k.trip_L(d, pkdp, ml)
                c2 = cnt_p + (-dp if inT[q] else pk)
                if c2 > hq:
                    hq = c2
                dmid[e] = -2  # mask not looked up yet
                dhq[e] = hq
                if hq < hmin:
                    hmin = hq
            if reloc:
                hr = Mc if Mc > cnt else cnt
                if hr < hmin:
                    hmin = hr
            base = np.inf
            for t in range(na):
                v = me * dr[alist[t]]
                if v < base:
                    base = v
            if g + base + pkdp + hmin > thresh:
                continue
            for j in range(n):
                if j == pi:
                    continue
                best = np.inf
                for t in range(na):
                    v = me * dr[alist[t]] + ml * da[t, j]
                    if v < best:
                        best = v
                costu[j] = best
            for e in range(nf + (1 if reloc else 0)):
                if e < nf:
                    hq = dhq[e]
                    if hq == np.inf:
                        continue
                    q = fq[e]
                    nu = 0
                    for t in range(fnu[e]):
                        u = fus[e, t]
                        if u != pi:
                            lus[nu] = u
                            nu += 1
                else:
                    q = pc
                    hq = Mc if Mc > cnt else cnt
                    nu = 0
                    for t in range(4):
                        u = adj[pi, t]
                        if u >= 0:
                            lus[nu] = u
                            nu += 1
                # sort the standing tiles by (cost, cell index)
                for t in range(nu):
                    lco[t] = costu[lus[t]]
                for t in range(1, nu):
                    cu = lco[t]
                    uu = lus[t]
                    s = t - 1
                    while s >= 0 and (lco[s] > cu or (
                            lco[s] == cu and row[lus[s]] > row[uu])):
                        lco[s + 1] = lco[s]
                        lus[s + 1] = lus[s]
                        s -= 1
                    lco[s + 1] = cu
                    lus[s + 1] = uu
                lo = lco[0] + 2 * me - _EPS if nu > 1 else np.inf
                bmin = lco[0]
                if g + bmin + pkdp + hq > thresh:
                    continue
                if e < nf:
                    m2 = dmid[e]
                    if m2 == -2:
                        # the cached M(C') can raise the key (looked up
                        # only for drops that pass the bound without it)
                        m2, _slot = _mask_find(
                            mk_tab, mk_c, mk_h, hmask ^ zob[pc] ^ zob[q],
                            row, inC, stamp, pc, q)
                        dmid[e] = m2
                        if m2 >= 0 and mk_M[m2] > hq:
                            hq = mk_M[m2]
                            if g + bmin + pkdp + hq > thresh:
                                continue
                    goal = nout - (0 if p_in_t else 1) + (
                        0 if inT[q] else 1) == 0
                else:
                    m2 = mid
                    goal = False
                for t in range(nu):
                    bu = lco[t]
                    if bu > bmin and bu >= lo:
                        break  # a sibling is 2 empty moves away
                    g2 = g + bu + pkdp
                    if g2 + hq > thresh:
                        break
                    if m2 < 0:
                        # insert the mask row − pc + q (sorted)
                        a = 0
                        placed = False
                        for j in range(n):
                            c = row[j]
                            if c == pc:
                                continue
                            if not placed and q < c:
                                newrow[a] = q
                                a += 1
                                placed = True
                            newrow[a] = c
                            a += 1
                        if not placed:
                            newrow[a] = q
                        h2 = hmask ^ zob[pc] ^ zob[q]
                        _m, slot = _mask_find(mk_tab, mk_c, mk_h, h2, row,
                                              inC, stamp, pc, q)
                        m2 = ist[_NM]
                        ist[_NM] += 1
                        mk_c[m2, :] = newrow
                        mk_h[m2] = h2
                        mk_M[m2] = -1.0
                        mk_tab[slot] = m2
                        dmid[e] = m2
                    uc = row[lus[t]]
                    sh = _state_hash(m2, uc)
                    s2, slot = _state_find(st_tab, st_m, st_r, m2, uc, sh)
                    if s2 >= 0:
                        if st_g[s2] <= g2 + _EPS:
                            continue
                        ist[_REO] += 1
                    else:
                        s2 = ist[_NS]
                        ist[_NS] += 1
                        st_m[s2] = m2
                        st_r[s2] = uc
                        st_h[s2] = sh
                        st_v[s2] = -1.0
                        st_tab[slot] = s2
                    st_g[s2] = g2
                    st_par[s2] = sid
                    st_p[s2] = pc
                    ist[_GEN] += 1
                    if goal:
                        # new incumbent
                        fs[_UB] = g2
                        ist[_HAS] = 1
                        has = True
                        ist[_INC] = s2
                        sl = g2 - fs[_MS]
                        if sl < fs[_SLACK]:
                            fs[_SLACK] = sl
                        w0 = fs[_W]
                        if w0 > 1 and decay < 1:
                            w1 = max(1.0, 1 + (w0 - 1) * decay)
                            if w1 != w0:
                                fs[_W] = w1
                                k = 0
                                for j in range(ist[_NH]):
                                    gg = hg[j]
                                    hl = (hf[j] - gg) / w0
                                    if gg + hl < g2 - _EPS:
                                        hf[k] = gg + w1 * hl
                                        hg[k] = gg
                                        hs[k] = hs[j]
                                        hx[k] = hx[j]
                                        k += 1
                                ist[_NH] = k
                                for j in range(k // 2 - 1, -1, -1):
                                    _sift_down(hf, hg, hs, hx, j, k)
                        thresh = g2 - _EPS
                        continue
                    hv = st_v[s2]
                    if hv >= 0:  # a re-opened state: its h is known
                        ist[_NH] = _push(hf, hg, hs, hx, ist[_NH],
                                         g2 + fs[_W] * max(hv, hq), g2, s2,
                                         2)
                    else:
                        ist[_NH] = _push(hf, hg, hs, hx, ist[_NH],
                                         g2 + fs[_W] * hq, g2, s2, 0)
    return 0


# ---------------------------------------------------------------- Python
def _lvec(d: np.ndarray, pd: float, ml: float) -> np.ndarray:
    """The trip metric ``L`` elementwise (the formula of ``trip_L``)."""
    d = np.asarray(d, dtype=np.int64)
    odd = d % 2
    k = np.maximum(1, d // 2)
    a = pd + ml * np.maximum(d - 2, odd)
    b = k * pd + ml * np.maximum(d - 2 * k, odd)
    return np.where(d == 0, 0.0, np.minimum(a, b))


def _pot_tables(pot: Any, cells: list[Cell], index: dict[Cell, int],
                inT: np.ndarray) -> tuple:
    """:func:`_potential`'s tables of a FlowPotential or PotentialSet over
    the cell universe (one all-zero member, switched off, for ``None``).
    A cut whose premise cell lies outside the universe never holds (no
    tile reaches it and it is not a target) and is left out."""
    ncell = len(cells)
    members = ([] if pot is None
               else list(getattr(pot, "members", None) or [pot]))
    K = max(len(members), 1)
    pv = np.zeros(1 + K)
    pv[0] = 1.0 if members else 0.0
    pt = np.zeros((K, ncell))
    pr = np.zeros((K, ncell))
    kw, km, kr, kidx, kptr, kpp = [], [], [], [], [0], [0]
    for j, p in enumerate(members):
        reg = np.array([p.index(c) for c in cells], dtype=np.int64)
        pv[1 + j] = p.const - POTENTIAL_TOL
        pt[j] = p.tile[reg]
        pr[j] = p.robot[reg]
        for k in range(len(p.cut_w)):
            m = index.get(p.cut_m[k])
            if m is None:
                continue
            split = np.zeros(p.w * p.h, dtype=bool)
            split[p.cut_split[k]] = True
            kw.append(p.cut_w[k])
            km.append(m)
            kr.append(p.cut_robot[k][reg])
            kidx.extend(np.nonzero(split[reg])[0].tolist())
            kptr.append(len(kidx))
        kpp.append(len(kw))
    if not members:
        kpp.append(0)
    return (pv, pt, pr, np.asarray(kw, dtype=np.float64),
            np.asarray(km, dtype=np.int64),
            np.asarray(kr, dtype=np.bool_).reshape(len(kw), ncell),
            np.asarray(kptr, dtype=np.int64),
            np.asarray(kidx, dtype=np.int64),
            np.asarray(kpp, dtype=np.int64))


def region_cells(instance: Instance, cost: CostModel, slack: float,
                 ub: float, max_cells: int, deadline: float | None = None,
                 clock: Any = None
                 ) -> tuple[list[Cell], np.ndarray] | None:
    """The cells with ``excess(v) <= slack`` connected to ``S ∪ T``
    through such cells (obstacles excluded), in flood order, with their
    excess; ``None`` above ``max_cells``.

    With ``mm = min(me, ml) > 0`` also only the cells within
    ``⌊ub / mm⌋ + 1`` of the robot: a plan of cost ``≤ ub`` makes at most
    ``ub / mm`` moves and drops next to the robot (this bounds the region
    when ``pk + dp`` is small and the excess test is weak). Also ``None``
    once ``clock()`` passes ``deadline`` (checked per layer above 2,000
    cells: a layer costs |layer|·|S|·|T|, not small at n ≈ 100 either;
    smaller regions are finished, so a search out of time still reports
    its own engine's timeout)."""
    pd, ml = cost.pickup + cost.dropoff, cost.move_loaded
    mm = min(cost.move_empty, cost.move_loaded)
    rad = math.floor(ub / mm + _EPS) + 1 if mm > 0 else None
    rx, ry = instance.robot
    sxy = np.asarray(sorted(instance.start), dtype=np.int64)
    txy = np.asarray(sorted(instance.target), dtype=np.int64)
    lst = _lvec(np.abs(sxy[:, None, :] - txy[None, :, :]).sum(axis=2),
                pd, ml)
    obst = frozenset(instance.obstacles)
    cells: list[Cell] = sorted(instance.start | instance.target)
    seen = set(cells)
    excess = [0.0] * len(cells)
    layer = list(cells)
    while layer:
        if (deadline is not None and clock is not None
                and len(cells) > 2_000 and clock() > deadline):
            return None
        cand = []
        for c in layer:
            for x in neighbours(c):
                if x not in seen and x not in obst:
                    seen.add(x)
                    cand.append(x)
        if not cand:
            break
        if rad is not None:
            cand = [c for c in cand
                    if abs(c[0] - rx) + abs(c[1] - ry) <= rad]
            if not cand:
                break
        v = np.asarray(cand, dtype=np.int64)
        lsv = _lvec(np.abs(v[:, None, :] - sxy[None]).sum(axis=2), pd, ml)
        lvt = _lvec(np.abs(v[:, None, :] - txy[None]).sum(axis=2), pd, ml)
        ex = (lsv[:, :, None] + lvt[:, None, :]
              - lst[None]).min(axis=(1, 2))
        layer = [c for c, e in zip(cand, ex, strict=True)
                 if e <= slack + _EPS]
        cells.extend(layer)
        excess.extend(float(e) for e in ex if e <= slack + _EPS)
        if len(cells) > max_cells:
            return None
    return cells, np.asarray(excess, dtype=np.float64)


def _walk(tiles: frozenset[Cell], src: Cell) -> dict[Cell, Cell | None]:
    """BFS parents of the walk from ``src`` over ``tiles``."""
    par: dict[Cell, Cell | None] = {src: None}
    queue = deque((src,))
    while queue:
        c = queue.popleft()
        for x in neighbours(c):
            if x in tiles and x not in par:
                par[x] = c
                queue.append(x)
    return par


def _path(par: dict[Cell, Cell | None], dst: Cell) -> list[Cell]:
    out = [dst]
    while par[out[-1]] is not None:
        out.append(par[out[-1]])  # type: ignore[arg-type]
    out.reverse()
    return out


def _depth(par: dict[Cell, Cell | None]) -> dict[Cell, int]:
    d: dict[Cell, int] = {}
    for c in par:  # BFS order: parents first
        p = par[c]
        d[c] = 0 if p is None else d[p] + 1
    return d


class CoreSearch:
    """One compiled A* run with the interface of
    :class:`solvers.astar._Search` used by :func:`solvers.astar.astar`
    (``UB``, ``UB_has_sched``, ``inc_sched``, ``inc_key``,
    ``extra_root``, ``clock``, ``run``, ``schedule_of`` and the
    counters). Call :meth:`prepare` after setting the incumbent; it
    returns False when the instance does not fit (no finite ``UB``, no
    region, or too many cells)."""

    engine = "compiled"

    def __init__(self, instance: Instance, cost: CostModel, weight: float,
                 decay: float, max_states: int, deadline: float | None,
                 use_region: bool, use_moment: bool = True,
                 max_cells: int = MAX_CELLS):
        self.inst = instance
        self.cost = cost
        self.w = weight
        self.decay = decay
        self.max_states = max_states
        self.deadline = deadline
        self.use_region = use_region
        self.use_moment = use_moment
        self.max_cells = max_cells
        self.clock = None
        self.UB = math.inf
        self.UB_has_sched = False
        self.inc_sched: Schedule | None = None
        self.inc_key: int | None = None
        self.extra_root = 0.0
        self.potential = None   # a lower_bounds.flow_lp.FlowPotential
        self.region_slack = math.inf
        self.expanded = self.generated = self.reopened = 0
        self.dominated = 0
        self.n_states = 0
        self.n_cells = 0
        self.pops = self.rekeyed = 0
        self.stop_reason = ""
        self.fit_reason = ""

    # ----------------------------------------------------------- set-up
    def prepare(self) -> bool:
        """Build the cell universe and the tables; False if unfit."""
        inst, c = self.inst, self.cost
        if not HAVE_NUMBA:
            self.fit_reason = "numba missing"
            return False
        if not (self.use_region and math.isfinite(self.UB)):
            self.fit_reason = "no finite upper bound"
            return False
        if inst.obstacles & (inst.start | inst.target):
            self.fit_reason = "tile on an obstacle"
            return False
        out = np.asarray(sorted(inst.start - inst.target), dtype=np.int64)
        inn = np.asarray(sorted(inst.target - inst.start), dtype=np.int64)
        ms = float(_k.matching(out.reshape(-1, 2), inn.reshape(-1, 2),
                               c.pickup + c.dropoff, c.move_loaded))
        slack = self.UB - ms
        clock = getattr(self, "clock", None)
        reg = region_cells(inst, c, slack, self.UB, self.max_cells,
                           self.deadline, clock)
        if reg is None:
            late = (self.deadline is not None and clock is not None
                    and clock() > self.deadline)
            self.fit_reason = ("time limit while building the region"
                               if late else "region too large")
            return False
        cells, exc = reg
        if inst.robot not in inst.start:
            self.fit_reason = "robot not on a tile"
            return False
        self.region_slack = slack
        self.cells = cells
        index = {x: i for i, x in enumerate(cells)}
        self.index = index
        ncell = len(cells)
        self.n_cells = ncell
        self.xy = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        nbt = np.full((ncell, 4), -1, dtype=np.int64)
        for i, x in enumerate(cells):
            for t, y in enumerate(neighbours(x)):
                nbt[i, t] = index.get(y, -1)
        self.nb = nbt
        self.exc = exc
        self.inT = np.zeros(ncell, dtype=np.bool_)
        tl = sorted(index[x] for x in inst.target)
        self.inT[tl] = True
        self.tcells = np.asarray(tl, dtype=np.int64)
        rng = np.random.default_rng(12345)
        self.zob = rng.integers(-(1 << 62), 1 << 62, size=ncell,
                                dtype=np.int64)
        tx = [x for x, _ in inst.target]
        ty = [y for _, y in inst.target]
        self.fp = np.array([c.move_empty, c.move_loaded, c.pickup,
                            c.dropoff, self.decay], dtype=np.float64)
        self.ip = np.array([min(tx), max(tx), min(ty), max(ty),
                            int(self.use_moment),
                            int(c.move_loaded < c.move_empty), GRID_MAX,
                            self.max_states], dtype=np.int64)
        self.fs = np.array([self.UB, slack, self.w, ms], dtype=np.float64)
        self.pot = _pot_tables(self.potential, cells, index, self.inT)
        self.ist = np.zeros(11, dtype=np.int64)
        self.ist[_INC] = -1
        self.ist[_HAS] = int(self.UB_has_sched)
        n = len(inst.start)
        self.n = n
        cap = INIT_CAP
        self.mk_c = np.zeros((cap, n), dtype=np.int32)
        self.mk_M = np.full(cap, -1.0)
        self.mk_h = np.zeros(cap, dtype=np.int64)
        self.mk_tab = np.full(2 * cap, -1, dtype=np.int32)
        self.st_m = np.zeros(cap, dtype=np.int32)
        self.st_r = np.zeros(cap, dtype=np.int32)
        self.st_g = np.zeros(cap)
        self.st_par = np.zeros(cap, dtype=np.int32)
        self.st_p = np.zeros(cap, dtype=np.int32)
        self.st_h = np.zeros(cap, dtype=np.int64)
        self.st_v = np.zeros(cap)
        self.st_tab = np.full(2 * cap, -1, dtype=np.int32)
        self.hf = np.zeros(cap)
        self.hg = np.zeros(cap)
        self.hs = np.zeros(cap, dtype=np.int32)
        self.hx = np.zeros(cap, dtype=np.int8)
        self._grow()  # size for the first expansion
        return True

    def _grow(self) -> None:
        """Double every table that an expansion might overflow."""
        n = self.n
        need_m = n * (4 * n + 1) + 1
        need_s = 4 * need_m + 1
        nm, ns, nh = (int(self.ist[_NM]), int(self.ist[_NS]),
                      int(self.ist[_NH]))

        def size(cur: int, want: int) -> int:
            while cur < want:
                cur *= 2
            return cur

        cm = size(len(self.mk_M), nm + need_m)
        if cm != len(self.mk_M):
            old = len(self.mk_M)
            self.mk_c = np.concatenate(
                [self.mk_c, np.zeros((cm - old, n), dtype=np.int32)])
            self.mk_M = np.concatenate([self.mk_M, np.full(cm - old, -1.0)])
            self.mk_h = np.concatenate(
                [self.mk_h, np.zeros(cm - old, dtype=np.int64)])
        hm = size(len(self.mk_tab), 2 * (nm + need_m))
        if hm != len(self.mk_tab):
            self.mk_tab = _rehash(self.mk_h, nm, hm)
        cs = size(len(self.st_g), ns + need_s)
        if cs != len(self.st_g):
            k = cs - len(self.st_g)
            for name, dt in (("st_m", np.int32), ("st_r", np.int32),
                             ("st_g", np.float64), ("st_par", np.int32),
                             ("st_p", np.int32), ("st_h", np.int64),
                             ("st_v", np.float64)):
                a = getattr(self, name)
                setattr(self, name,
                        np.concatenate([a, np.zeros(k, dtype=dt)]))
        hs = size(len(self.st_tab), 2 * (ns + need_s))
        if hs != len(self.st_tab):
            self.st_tab = _rehash(self.st_h, ns, hs)
        ch = size(len(self.hf), nh + need_s + 1)
        if ch != len(self.hf):
            k = ch - len(self.hf)
            self.hf = np.concatenate([self.hf, np.zeros(k)])
            self.hg = np.concatenate([self.hg, np.zeros(k)])
            self.hs = np.concatenate([self.hs,
                                      np.zeros(k, dtype=np.int32)])
            self.hx = np.concatenate([self.hx, np.zeros(k, dtype=np.int8)])

    # ----------------------------------------------------------- search
    def _sync(self) -> None:
        ist, fs = self.ist, self.fs
        self.UB = float(fs[_UB])
        self.UB_has_sched = bool(ist[_HAS])
        self.w = float(fs[_W])
        self.region_slack = float(fs[_SLACK])
        self.expanded = int(ist[_EXP])
        self.generated = int(ist[_GEN])
        self.reopened = int(ist[_REO])
        self.dominated = int(ist[_DOM])
        self.n_states = int(ist[_NS])
        self.pops = int(ist[_POP])
        self.rekeyed = int(ist[_REK])
        if ist[_INC] >= 0:
            self.inc_key = int(ist[_INC])

    def open_bound(self) -> float:
        """``min over open of g + h`` (valid lower bound on OPT)."""
        k = int(self.ist[_NH])
        if k == 0:
            return math.inf
        g = self.hg[:k]
        return float((g + (self.hf[:k] - g) / self.fs[_W]).min())

    def _tables(self) -> tuple:
        return (self.mk_c, self.mk_M, self.mk_h, self.mk_tab, self.st_m,
                self.st_r, self.st_g, self.st_par, self.st_p, self.st_h,
                self.st_v,
                self.st_tab, self.hf, self.hg, self.hs, self.hx)

    def run(self) -> tuple[bool, float]:
        """Search; returns ``(proved, lower_bound)``."""
        r0 = self.index[self.inst.robot]
        srow = np.asarray(sorted(self.index[x] for x in self.inst.start),
                          dtype=np.int32)
        _m, h0 = _root(self.xy, self.inT, self.tcells, self.zob, self.fp,
                       self.ip, self.fs, self.ist, srow, r0, self.pot,
                       *self._tables())
        self._sync()
        self.root_bound = max(float(h0), self.extra_root)
        if self.root_bound >= self.UB - _EPS and self.UB_has_sched:
            return True, self.UB
        clock = self.clock
        while True:
            if (self.deadline is not None and clock is not None
                    and clock() > self.deadline):
                self.stop_reason = "time limit"
                break
            code = _run_chunk(self.xy, self.nb, self.exc, self.inT,
                              self.tcells, self.zob, self.fp, self.ip,
                              self.fs, self.ist, CHUNK, self.pot,
                              *self._tables())
            if code == 3:
                self._grow()
                continue
            self._sync()
            if code in (1, 2):
                return True, self.UB
            if code == 4:
                self.stop_reason = "state limit"
                break
        self._sync()
        lb = max(self.open_bound(), self.root_bound)
        return False, min(lb, self.UB)

    # ----------------------------------------------------------- output
    def _state(self, sid: int) -> tuple[frozenset[Cell], Cell]:
        row = self.mk_c[self.st_m[sid]]
        return (frozenset(self.cells[i] for i in row),
                self.cells[self.st_r[sid]])

    def schedule_of(self, sid: int) -> Schedule:
        """Rebuild the operations of the plan ending in state ``sid``."""
        chain = []
        while sid != -1:
            chain.append(sid)
            sid = int(self.st_par[sid])
        chain.reverse()
        me, ml = self.cost.move_empty, self.cost.move_loaded
        ops: list[Op] = []
        for parent, child in itertools.pairwise(chain):
            C, r = self._state(parent)
            C2, u = self._state(child)
            p = self.cells[self.st_p[child]]
            cp = C - {p}
            qs = C2 - cp
            (q,) = qs
            pr = _walk(C, r)
            dr = _depth(pr)
            best: tuple[float, Cell, dict] | None = None
            for a in neighbours(p):
                if a not in cp:
                    continue
                pa = _walk(cp, a)
                if u not in pa:
                    continue
                v = me * dr[a] + ml * (len(_path(pa, u)) - 1)
                if best is None or v < best[0] - _EPS:
                    best = (v, a, pa)
            assert best is not None
            _v, a, pa = best
            ops.extend(Op(MOVE, *c) for c in _path(pr, a)[1:])
            ops.append(Op(PICKUP, *p))
            ops.extend(Op(MOVE, *c) for c in _path(pa, u)[1:])
            ops.append(Op(DROPOFF, *q))
        return Schedule(self.inst.robot, tuple(ops))

    def stats(self) -> dict[str, Any]:
        return {"states": self.n_states, "cells": self.n_cells}
