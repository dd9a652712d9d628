"""Walking distances on a tile occupancy array, compiled (numba).

:class:`Occupancy` mirrors a tile set as a 2-D array over a bounding box
that grows on demand; :meth:`Occupancy.carry_len` equals
:func:`heuristics.local.carry_len` (the same A*, compiled),
:meth:`Occupancy.cut_mask` is a compiled articulation-point pass and
:meth:`Occupancy.walk` is the walk of :func:`heuristics.local.walk_next_to`
(the same A*, compiled); both are tested against those references on
random shapes. They make GLC and MWPMexpand affordable on thousands of
tiles.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable

import numpy as np

from instances.geometry import Cell
from instances.jit import njit
from instances.schedule import Op, move_op


@njit(cache=True)
def _carry_astar(occ: np.ndarray, tx: int, ty: int, gx: int, gy: int,
                 limit: int, best: np.ndarray, touched: np.ndarray,
                 cur: np.ndarray, nxt: np.ndarray) -> int:
    """Walking distance on ``occ`` without cell (tx, ty) from its tile
    neighbours to a tile neighbour of (gx, gy); −1 when none is within
    ``limit`` (< 0: no limit). The distance of
    :func:`heuristics.local.carry_len`'s A*, with the heuristic
    ``h = d(·, g) − 1`` (consistent; −1 only on g itself, when g is a
    tile) and the heap replaced by two buckets: a step changes
    ``f = g + h`` by 0 or 2, so
    the levels ``f`` are taken in increasing order from a stack each
    (stale entries skipped); the first goal taken is at the shortest
    distance, and a level ``f > limit`` proves there is none within
    ``limit``. Only the distance is returned, so the order inside a level
    does not matter. ``best`` (all −1 on entry and on exit) and
    ``touched`` are scratch arrays of ``occ``'s size; ``cur`` and ``nxt``
    of twice that."""
    W, H = occ.shape
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    nt = 0
    nc = 0
    nn = 0
    level = W + H + 1 << 20
    for k in range(4):
        x = tx + dxs[k]
        y = ty + dys[k]
        if 0 <= x < W and 0 <= y < H and occ[x, y] and best[x, y] < 0:
            best[x, y] = 0
            touched[nt] = x * H + y
            nt += 1
            f = abs(x - gx) + abs(y - gy) - 1
            if f < level:
                level = f
    # seed the first level (sources may differ in f by 2)
    for i in range(nt):
        v = touched[i]
        x = v // H
        y = v % H
        if abs(x - gx) + abs(y - gy) - 1 == level:
            cur[nc] = v
            nc += 1
        else:
            nxt[nn] = v
            nn += 1
    found = -1
    while nc > 0 or nn > 0:
        if nc == 0:  # next level: swap the buckets
            cur, nxt = nxt, cur
            nc = nn
            nn = 0
            level += 2
        if limit >= 0 and level > limit:
            break
        nc -= 1
        v = cur[nc]
        x = v // H
        y = v % H
        g = best[x, y]
        h = abs(x - gx) + abs(y - gy) - 1
        if g + h != level:
            continue  # stale: reached again at a lower level
        if h == 0:
            found = g
            break
        g1 = g + 1
        for k in range(4):
            nx = x + dxs[k]
            ny = y + dys[k]
            if (not (0 <= nx < W and 0 <= ny < H) or not occ[nx, ny]
                    or (nx == tx and ny == ty)):
                continue
            old = best[nx, ny]
            if old < 0 or g1 < old:
                if old < 0:
                    touched[nt] = nx * H + ny
                    nt += 1
                best[nx, ny] = g1
                if g1 + abs(nx - gx) + abs(ny - gy) - 1 == level:
                    cur[nc] = nx * H + ny
                    nc += 1
                else:
                    nxt[nn] = nx * H + ny
                    nn += 1
    for i in range(nt):
        v = touched[i]
        best[v // H, v % H] = -1
    return found


@njit(cache=True)
def _walk_astar(occ2: np.ndarray, rx: int, ry: int, cx: int, cy: int,
                best2: np.ndarray, parent2: np.ndarray, touched: np.ndarray,
                off: int = 1) -> np.ndarray:
    """:func:`heuristics.local.walk_next_to`'s A* (same keys, same order,
    hence the same walk) from (rx, ry) to a tile next to (cx, cy) (to
    (cx, cy) itself with ``off = 0``): the cells after the start, encoded
    ``x·H + y``; ``[-1]`` when there is no walk. Heuristic
    ``max(d(·, c) − off, 0)``. ``best`` (all −1), ``parent`` and
    ``touched`` are scratch (``occ``, ``best``, ``parent`` C-contiguous).

    The queue pops in exactly the order of the reference's heap of
    ``(f, −g, x, y)`` tuples (:func:`_walk_astar_heapq`; stale entries
    included), with integer keys ``(G − g)·2^S + x·H + y`` (``G`` > every
    ``g``, ``2^S`` > W·H) whose order is that of ``(−g, x, y)``:
    - the heuristic is consistent and changes by at most 1 per step, so
      a node expanded at level ``f`` pushes its neighbours at ``f``,
      ``f + 1`` or ``f + 2`` and nothing is ever below the level being
      expanded: the levels are taken in increasing order, the entries of
      the next two levels kept unsorted and sorted when their level
      starts;
    - an entry pushed at the current level has ``g`` one more than the
      entry just popped, which had the largest ``g`` left in the level,
      so it is less than every entry left: such entries go on a stack
      (the cells of one expansion in decreasing index order, so that the
      top is the least), and the next entry is the lesser of the stack's
      top and the sorted level's head.
    Keys are distinct (a cell is pushed again only with a smaller ``g``),
    so the pop sequence is the reference's."""
    W, H = occ2.shape
    occ = occ2.ravel()
    best = best2.ravel()
    parent = parent2.ravel()
    WH = W * H
    S = 1
    while (1 << S) <= WH:
        S += 1
    mask = (1 << S) - 1
    G = WH + 1
    nt = 0
    s0 = rx * H + ry
    best[s0] = 0
    parent[s0] = -1
    touched[nt] = s0
    nt += 1
    hr = abs(rx - cx) + abs(ry - cy) - off
    level = hr if hr > 0 else 0
    arr = np.empty(1024, dtype=np.int64)  # the level's entries, sorted
    arr[0] = (G << S) | s0
    head = 0
    na = 1
    st = np.empty(1024, dtype=np.int64)  # pushed at the level; top least
    ns = 0
    f1 = np.empty(1024, dtype=np.int64)  # level + 1, unsorted
    n1 = 0
    f2 = np.empty(1024, dtype=np.int64)  # level + 2, unsorted
    n2 = 0
    end = -1
    dxs = (1, 0, 0, -1)  # neighbours in decreasing index: +x, +y, −y, −x
    dys = (0, 1, -1, 0)
    while True:
        if ns == 0 and head == na:
            if n1 == 0 and n2 == 0:
                break
            if n1 > 24:
                f1[:n1].sort()
            else:  # insertion sort: a level holds few entries
                for a in range(1, n1):
                    key = f1[a]
                    b = a - 1
                    while b >= 0 and f1[b] > key:
                        f1[b + 1] = f1[b]
                        b -= 1
                    f1[b + 1] = key
            spare = arr
            arr = f1
            head = 0
            na = n1
            f1 = f2
            n1 = n2
            f2 = spare
            n2 = 0
            level += 1
            continue
        if ns > 0 and (head == na or st[ns - 1] < arr[head]):
            ns -= 1
            key = st[ns]
        else:
            key = arr[head]
            head += 1
        v = key & mask
        g = G - (key >> S)
        if g > best[v]:
            continue  # stale
        x = v // H
        y = v - x * H
        if abs(x - cx) + abs(y - cy) == off:
            end = v
            break
        g1 = g + 1
        kbase = (G - g1) << S
        for k in range(4):
            nx = x + dxs[k]
            ny = y + dys[k]
            if not (0 <= nx < W and 0 <= ny < H):
                continue
            w = nx * H + ny
            if not occ[w]:
                continue
            old = best[w]
            if old < 0 or g1 < old:
                if old < 0:
                    touched[nt] = w
                    nt += 1
                best[w] = g1
                parent[w] = v
                h = abs(nx - cx) + abs(ny - cy) - off
                d = g1 + (h if h > 0 else 0) - level
                if d == 0:
                    if ns == st.shape[0]:
                        st = _grown(st)
                    st[ns] = kbase | w
                    ns += 1
                elif d == 1:
                    if n1 == f1.shape[0]:
                        f1 = _grown(f1)
                    f1[n1] = kbase | w
                    n1 += 1
                else:
                    if n2 == f2.shape[0]:
                        f2 = _grown(f2)
                    f2[n2] = kbase | w
                    n2 += 1
    if end < 0:
        out = np.full(1, -1, dtype=np.int64)
    else:
        k = 0
        v = end
        while parent[v] >= 0:
            k += 1
            v = parent[v]
        out = np.empty(k, dtype=np.int64)
        v = end
        for i in range(k - 1, -1, -1):
            out[i] = v
            v = parent[v]
    for i in range(nt):
        best[touched[i]] = -1
    return out


@njit(cache=True)
def _grown(a: np.ndarray) -> np.ndarray:
    """``a`` copied into an array twice as long."""
    b = np.empty(2 * a.shape[0], dtype=a.dtype)
    b[:a.shape[0]] = a
    return b


@njit(cache=True)
def _walk_astar_heapq(occ: np.ndarray, rx: int, ry: int, cx: int, cy: int,
                best: np.ndarray, parent: np.ndarray, touched: np.ndarray,
                off: int = 1) -> np.ndarray:
    """The reference for :func:`_walk_astar` (tests): :func:`heuristics.
    local.walk_next_to`'s A* with a heap of ``(f, −g, x, y)`` tuples (same
    keys, same order, hence the same walk), the previous kernel; same
    arguments and result."""
    W, H = occ.shape
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    nt = 0
    best[rx, ry] = 0
    parent[rx, ry] = -1
    touched[nt] = rx * H + ry
    nt += 1
    hr = abs(rx - cx) + abs(ry - cy) - off
    heap = [(hr if hr > 0 else 0, 0, rx, ry)]
    end = -1
    while len(heap) > 0:
        _f, ng, x, y = heapq.heappop(heap)
        g = -ng
        if g > best[x, y]:
            continue
        if abs(x - cx) + abs(y - cy) == off:
            end = x * H + y
            break
        g1 = g + 1
        for k in range(4):
            nx = x + dxs[k]
            ny = y + dys[k]
            if not (0 <= nx < W and 0 <= ny < H) or not occ[nx, ny]:
                continue
            old = best[nx, ny]
            if old < 0 or g1 < old:
                if old < 0:
                    touched[nt] = nx * H + ny
                    nt += 1
                best[nx, ny] = g1
                parent[nx, ny] = x * H + y
                h = abs(nx - cx) + abs(ny - cy) - off
                heapq.heappush(heap, (g1 + (h if h > 0 else 0), -g1, nx, ny))
    if end < 0:
        out = np.full(1, -1, dtype=np.int64)
    else:
        k = 0
        v = end
        while parent[v // H, v % H] >= 0:
            k += 1
            v = parent[v // H, v % H]
        out = np.empty(k, dtype=np.int64)
        v = end
        for i in range(k - 1, -1, -1):
            out[i] = v
            v = parent[v // H, v % H]
    for i in range(nt):
        v = touched[i]
        best[v // H, v % H] = -1
    return out


@njit(cache=True)
def _cut_mask(occ: np.ndarray, sx: int, sy: int, disc: np.ndarray,
              low: np.ndarray, stack: np.ndarray, visited: np.ndarray,
              cut: np.ndarray) -> int:
    """Articulation points of the tiles of ``occ`` connected to tile
    (sx, sy) (iterative Hopcroft–Tarjan, O(n)): sets ``cut[x, y] = 1`` on
    every cut tile and returns the number of tiles reached. ``disc`` (all
    −1 on entry and on exit), ``low``, ``stack`` (2 × cells) and
    ``visited`` are scratch; ``cut`` is all 0 on entry."""
    W, H = occ.shape
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    root = sx * H + sy
    disc[sx, sy] = 0
    low[sx, sy] = 0
    t = 1
    sp = 0
    stack[0] = root
    stack[1] = 0
    sp = 1
    visited[0] = root
    nv = 1
    root_children = 0
    while sp > 0:
        v = stack[2 * (sp - 1)]
        k = stack[2 * (sp - 1) + 1]
        x = v // H
        y = v % H
        par = stack[2 * (sp - 2)] if sp >= 2 else -1
        pushed = False
        while k < 4:
            nx = x + dxs[k]
            ny = y + dys[k]
            k += 1
            if not (0 <= nx < W and 0 <= ny < H) or not occ[nx, ny]:
                continue
            w = nx * H + ny
            if w == par:
                continue
            d = disc[nx, ny]
            if d >= 0:
                if d < low[x, y]:
                    low[x, y] = d
                continue
            stack[2 * (sp - 1) + 1] = k
            disc[nx, ny] = t
            low[nx, ny] = t
            t += 1
            stack[2 * sp] = w
            stack[2 * sp + 1] = 0
            sp += 1
            visited[nv] = w
            nv += 1
            pushed = True
            break
        if pushed:
            continue
        sp -= 1
        if sp >= 1:
            px = par // H
            py = par % H
            if low[x, y] < low[px, py]:
                low[px, py] = low[x, y]
            if sp == 1:
                root_children += 1
            elif low[x, y] >= disc[px, py]:
                cut[px, py] = 1
    if root_children >= 2:
        cut[sx, sy] = 1
    for i in range(nv):
        v = visited[i]
        disc[v // H, v % H] = -1
    return nv


@njit(cache=True)
def _compact_build(occ: np.ndarray, tid: np.ndarray, cells: np.ndarray,
                   nbr: np.ndarray) -> int:
    """Number the tiles of ``occ`` 0, 1, … (``tid``: the number per box
    cell, −1 elsewhere; ``cells``: box indices per number) and list their
    tile neighbours in the directions +x, +y, −x, −y (``nbr``, −1: none);
    returns the number of tiles. ``tid`` is all −1 on entry."""
    W, H = occ.shape
    n = 0
    for x in range(W):
        for y in range(H):
            if occ[x, y]:
                tid[x, y] = n
                cells[n, 0] = x
                cells[n, 1] = y
                n += 1
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    for i in range(n):
        x = cells[i, 0]
        y = cells[i, 1]
        for d in range(4):
            nx = x + dxs[d]
            ny = y + dys[d]
            nbr[i, d] = (tid[nx, ny] if 0 <= nx < W and 0 <= ny < H
                         else -1)
    return n


@njit(cache=True)
def _compact_add(tid: np.ndarray, cells: np.ndarray, nbr: np.ndarray,
                 nt: int, x: int, y: int) -> int:
    """Tile (x, y) added to the numbering of :func:`_compact_build` (as
    number ``nt``; ``cells``, ``nbr`` have room); returns the count."""
    if tid[x, y] >= 0:
        return nt
    W, H = tid.shape
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    tid[x, y] = nt
    cells[nt, 0] = x
    cells[nt, 1] = y
    for d in range(4):
        nx = x + dxs[d]
        ny = y + dys[d]
        j = tid[nx, ny] if 0 <= nx < W and 0 <= ny < H else -1
        nbr[nt, d] = j
        if j >= 0:
            nbr[j, (d + 2) % 4] = nt
    return nt + 1


@njit(cache=True)
def _compact_remove(tid: np.ndarray, cells: np.ndarray, nbr: np.ndarray,
                    nt: int, x: int, y: int) -> int:
    """Tile (x, y) removed from the numbering of :func:`_compact_build`
    (the last number takes its place); returns the count."""
    i = tid[x, y]
    if i < 0:
        return nt
    for d in range(4):
        j = nbr[i, d]
        if j >= 0:
            nbr[j, (d + 2) % 4] = -1
    tid[x, y] = -1
    last = nt - 1
    if i != last:
        cells[i, 0] = cells[last, 0]
        cells[i, 1] = cells[last, 1]
        tid[cells[i, 0], cells[i, 1]] = i
        for d in range(4):
            j = nbr[last, d]
            nbr[i, d] = j
            if j >= 0:
                nbr[j, (d + 2) % 4] = i
    return last


@njit(cache=True)
def _cut_compact(nbr: np.ndarray, cells: np.ndarray, nt: int,
                 cut: np.ndarray) -> int:
    """:func:`_cut_mask` on the numbering of :func:`_compact_build`: sets
    ``cut`` (over the box, all 0 on entry) to 1 on every cut tile of the
    tiles connected to tile 0
    (iterative Hopcroft–Tarjan; the tree edge to the parent may count in
    ``low``, harmless for articulation points, whose test is
    ``low[child] ≥ disc[parent]``) and returns the number of tiles
    reached. The arrays are per tile (``nt`` of them, not per box cell),
    so the pass stays in cache."""
    disc = np.full(nt, -1, dtype=np.int32)
    low = np.empty(nt, dtype=np.int32)
    sv = np.empty(nt, dtype=np.int32)
    sk = np.empty(nt, dtype=np.int32)
    disc[0] = 0
    low[0] = 0
    t = 1
    sv[0] = 0
    sk[0] = 0
    sp = 1
    root_children = 0
    while sp > 0:
        top = sp - 1
        v = sv[top]
        k = sk[top]
        if k < 4:
            sk[top] = k + 1
            w = nbr[v, k]
            if w < 0:
                continue
            d = disc[w]
            if d >= 0:
                if d < low[v]:
                    low[v] = d
                continue
            disc[w] = t
            low[w] = t
            t += 1
            sv[sp] = w
            sk[sp] = 0
            sp += 1
            continue
        sp -= 1
        if sp >= 1:
            p = sv[sp - 1]
            if low[v] < low[p]:
                low[p] = low[v]
            if sp == 1:
                root_children += 1
            elif low[v] >= disc[p]:
                cut[cells[p, 0], cells[p, 1]] = 1
    if root_children >= 2:
        cut[cells[0, 0], cells[0, 1]] = 1
    return t


@njit(cache=True)
def _lockstep(occ: np.ndarray, px: int, py: int, starts: np.ndarray,
              budget: int, own: np.ndarray) -> int:
    """:func:`instances.config.lockstep_split` on ``occ`` (the same
    searches in the same order, the same ``work`` count, hence the same
    verdict under the same budget): 1 (``p`` removable), 0 (cut), −1
    (budget exceeded). ``starts`` is a ``(k, 2)`` array of box indices;
    ``own`` (all −1 on entry and on exit) is scratch."""
    W, H = occ.shape
    k = starts.shape[0]
    if k <= 1:
        return 1
    dxs = (1, 0, -1, 0)
    dys = (0, 1, 0, -1)
    cap = 4 * budget + 8
    if cap > W * H:
        cap = W * H
    fr = np.empty((k, cap), dtype=np.int64)
    head = np.zeros(k, dtype=np.int64)
    tail = np.ones(k, dtype=np.int64)
    root = np.arange(k)
    live = np.ones(k, dtype=np.int64)
    for j in range(k):
        x = starts[j, 0]
        y = starts[j, 1]
        own[x, y] = j
        fr[j, 0] = x * H + y
    P = k  # p's mark: never entered
    own[px, py] = P
    classes = k
    res = 2
    work = 0
    while res == 2:
        for j in range(k):
            if head[j] == tail[j]:
                continue
            v = fr[j, head[j]]
            head[j] += 1
            work += 1
            if work > budget:
                res = -1
                break
            cx = v // H
            cy = v % H
            for q in range(4):
                nx = cx + dxs[q]
                ny = cy + dys[q]
                if not (0 <= nx < W and 0 <= ny < H) or not occ[nx, ny]:
                    continue
                o = own[nx, ny]
                if o < 0:
                    own[nx, ny] = j
                    fr[j, tail[j]] = nx * H + ny
                    tail[j] += 1
                elif o != P:
                    a = o
                    while root[a] != a:
                        a = root[a]
                    b = j
                    while root[b] != b:
                        b = root[b]
                    if a != b:
                        root[a] = b
                        live[b] += live[a]
                        classes -= 1
                        if classes == 1:
                            res = 1
                            break
            if res != 2:
                break
            if head[j] == tail[j]:
                b = j
                while root[b] != b:
                    b = root[b]
                live[b] -= 1
                if live[b] == 0:
                    res = 0
                    break
    for j in range(k):
        for i in range(tail[j]):
            v = fr[j, i]
            own[v // H, v % H] = -1
    own[px, py] = -1
    return res


def _ring_arc_array() -> np.ndarray:
    """:data:`instances.config.RING_ARCS` as a ``(256, 5)`` array: the
    number of arcs, then their edge-neighbour indices (0, 2, 4, 6)."""
    from instances.config import RING_ARCS
    a = np.zeros((256, 5), dtype=np.int64)
    for m, reps in enumerate(RING_ARCS):
        a[m, 0] = len(reps)
        a[m, 1:1 + len(reps)] = reps
    return a


_RING_ARCS = _ring_arc_array()


@njit(cache=True)
def _first_in_order(cut: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                    w: np.ndarray, use_cut: bool) -> int:
    """Index of the first of the cells ``(xs[i], ys[i])`` (box indices)
    in the order (−``w``, y, x), skipping those where ``cut`` is 1 when
    ``use_cut``; −1 if none."""
    best = -1
    for i in range(xs.shape[0]):
        if use_cut and cut[xs[i], ys[i]]:
            continue
        if (best < 0 or w[i] > w[best]
                or (w[i] == w[best] and (ys[i] < ys[best]
                                         or (ys[i] == ys[best]
                                             and xs[i] < xs[best])))):
            best = i
    return best


@njit(cache=True)
def _first_removable(occ: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                     w: np.ndarray, arcs: np.ndarray) -> int:
    """The first of the tiles ``(xs[i], ys[i])`` (box indices) in the
    order (−``w``, y, x) if the 3×3 ring test proves it removable (one
    neighbour group; ``arcs``: :data:`_RING_ARCS`), −2 if the test cannot
    tell (the caller needs the articulation pass), −1 when there are no
    tiles."""
    i = _first_in_order(occ, xs, ys, w, False)
    if i < 0:
        return -1
    W, H = occ.shape
    rdx = (1, 1, 0, -1, -1, -1, 0, 1)  # instances.config.RING
    rdy = (0, 1, 1, 1, 0, -1, -1, -1)
    x = xs[i]
    y = ys[i]
    mask = 0
    for b in range(8):
        nx = x + rdx[b]
        ny = y + rdy[b]
        if 0 <= nx < W and 0 <= ny < H and occ[nx, ny]:
            mask |= 1 << b
    return i if arcs[mask, 0] <= 1 else -2


class Occupancy:
    """A tile set as a ``uint8`` array over a box that grows on demand.

    ``box = (x0, y0, x1, y1)`` makes the first box cover those cells as
    well (a planner that knows where its tiles will go avoids the growth
    steps, each of which adds a quarter of the box's perimeter as margin
    on every side). ``version`` counts the changes (:meth:`add`,
    :meth:`remove`); :meth:`cut_mask` is cached per version.
    """

    def __init__(self, cells: Iterable[Cell], margin: int = 2,
                 box: tuple[int, int, int, int] | None = None):
        cells = list(cells)
        self.margin = margin
        xs = [c[0] for c in cells] or [0]
        ys = [c[1] for c in cells] or [0]
        if box is not None:  # cover the cells (x0, y0), (x1, y1) too
            xs += [box[0], box[2]]
            ys += [box[1], box[3]]
        self._alloc(min(xs), min(ys), max(xs), max(ys))
        for c in cells:
            self.occ[c[0] - self.x0, c[1] - self.y0] = 1
        self.n = int(self.occ.sum())
        self.version = 0
        self._cut: np.ndarray | None = None
        self._cut_version = -1
        # first_removable: [ring answers, articulation passes]
        self.select_stats = np.zeros(2, dtype=np.int64)

    def _alloc(self, x0: int, y0: int, x1: int, y1: int) -> None:
        m = self.margin
        self.x0, self.y0 = x0 - m, y0 - m
        w, h = x1 - x0 + 1 + 2 * m, y1 - y0 + 1 + 2 * m
        self.occ = np.zeros((w, h), dtype=np.uint8)
        self.dist = np.full((w, h), -1, dtype=np.int64)
        self.queue = np.empty(w * h, dtype=np.int64)
        self.parent = np.empty((w, h), dtype=np.int64)
        self._b1: np.ndarray | None = None
        self._b2: np.ndarray | None = None
        self._cut = None
        self._ops: np.ndarray | None = None  # move ops by box index
        # the tiles numbered for the articulation pass (built on first
        # use, then kept up to date by add/remove)
        self._tid: np.ndarray | None = None
        self._nt = 0

    def _fit(self, c: Cell) -> None:
        x, y = c[0] - self.x0, c[1] - self.y0
        W, H = self.occ.shape
        if 0 <= x < W and 0 <= y < H:
            return
        old, ox, oy = self.occ, self.x0, self.y0
        x0, y0 = min(ox, c[0]), min(oy, c[1])
        x1, y1 = max(ox + W - 1, c[0]), max(oy + H - 1, c[1])
        self.margin = max(self.margin, (x1 - x0 + y1 - y0) // 4)
        self._alloc(x0, y0, x1, y1)
        self.occ[ox - self.x0:ox - self.x0 + W,
                 oy - self.y0:oy - self.y0 + H] = old

    def add(self, c: Cell) -> None:
        self._fit(c)
        self.occ[c[0] - self.x0, c[1] - self.y0] = 1
        self.n += 1
        self.version += 1
        if self._tid is not None:
            if self._nt == len(self._cells):
                self._cells = np.concatenate([self._cells, self._cells])
                self._nbr = np.concatenate([self._nbr, self._nbr])
            self._nt = _compact_add(self._tid, self._cells, self._nbr,
                                    self._nt, c[0] - self.x0, c[1] - self.y0)

    def remove(self, c: Cell) -> None:
        self.occ[c[0] - self.x0, c[1] - self.y0] = 0
        self.n -= 1
        self.version += 1
        if self._tid is not None:
            self._nt = _compact_remove(self._tid, self._cells, self._nbr,
                                       self._nt, c[0] - self.x0,
                                       c[1] - self.y0)

    def cut_mask(self) -> np.ndarray:
        """``uint8`` array over the box (index ``(x − x0, y − y0)``): 1 on
        the cut tiles (articulation points) of the mirrored tiles, which
        must be connected; the same set as
        :func:`heuristics.local.cut_tiles` and :func:`_cut_mask`, by
        :func:`_cut_compact` on the tiles numbered once and then kept
        numbered through :meth:`add` and :meth:`remove` (cached until the
        next change; do not modify the returned array)."""
        if self._cut is not None and self._cut_version == self.version:
            return self._cut
        cut = np.zeros(self.occ.shape, dtype=np.uint8)
        if self.n > 2:
            if self._tid is None:
                self._tid = np.full(self.occ.shape, -1, dtype=np.int32)
                cap = 2 * self.n + 64
                self._cells = np.empty((cap, 2), dtype=np.int32)
                self._nbr = np.empty((cap, 4), dtype=np.int32)
                self._nt = _compact_build(self.occ, self._tid, self._cells,
                                          self._nbr)
            _cut_compact(self._nbr, self._cells, self._nt, cut)
        self._cut = cut
        self._cut_version = self.version
        return cut

    def cut_tiles(self) -> set[Cell]:
        """The cut tiles of :meth:`cut_mask` as a set of cells."""
        xs, ys = np.nonzero(self.cut_mask())
        return {(x + self.x0, y + self.y0)
                for x, y in zip(xs.tolist(), ys.tolist(), strict=True)}

    def is_cut(self, c: Cell) -> bool:
        """Is ``c`` (a mirrored tile) a cut tile?"""
        return bool(self.cut_mask()[c[0] - self.x0, c[1] - self.y0])

    def first_removable(self, cells: np.ndarray, w: np.ndarray) -> int:
        """Index of the first of ``cells`` (an ``(m, 2)`` array of
        mirrored tiles, which must be connected) in the order (−``w``,
        y, x) that is not a cut tile, −1 if none: the first one itself
        when the ring test proves it removable, else the first one that
        :meth:`cut_mask` leaves (the same answer; ``select_stats`` counts
        [ring answers, articulation passes])."""
        xs = np.ascontiguousarray(cells[:, 0] - self.x0)
        ys = np.ascontiguousarray(cells[:, 1] - self.y0)
        w = np.ascontiguousarray(w, dtype=np.float64)
        r = _first_removable(self.occ, xs, ys, w, _RING_ARCS)
        if r == -2:
            self.select_stats[1] += 1
            return int(_first_in_order(self.cut_mask(), xs, ys, w, True))
        self.select_stats[0] += r >= 0
        return int(r)

    def lockstep(self, p: Cell, starts: list[Cell], budget: int
                 ) -> bool | None:
        """``lockstep_split(tiles, p, starts, budget)[0]``, compiled."""
        x0, y0 = self.x0, self.y0
        sa = np.array([(c[0] - x0, c[1] - y0) for c in starts],
                      dtype=np.int64).reshape(-1, 2)
        r = _lockstep(self.occ, p[0] - x0, p[1] - y0, sa, budget,
                      self.dist)
        return None if r < 0 else r == 1

    def carry_len(self, t: Cell, g: Cell, limit: int | None = None
                  ) -> int | None:
        """:func:`heuristics.local.carry_len` of the mirrored tiles."""
        if limit is not None and limit < 0:
            return None
        self._fit(g)
        self._fit(t)
        if self._b1 is None or len(self._b1) < 2 * self.occ.size:
            self._b1 = np.empty(2 * self.occ.size, dtype=np.int64)
            self._b2 = np.empty(2 * self.occ.size, dtype=np.int64)
        d = _carry_astar(self.occ, t[0] - self.x0, t[1] - self.y0,
                         g[0] - self.x0, g[1] - self.y0,
                         -1 if limit is None else limit, self.dist,
                         self.queue, self._b1, self._b2)
        return None if d < 0 else int(d)

    def walk(self, r: Cell, c: Cell, beside: bool = True
             ) -> list[Cell] | None:
        """The walk of :func:`heuristics.local.walk_next_to` from ``r`` to
        a tile next to ``c`` (onto the tile ``c`` when not ``beside``;
        cells after ``r``), or None."""
        self._fit(c)
        out = _walk_astar(self.occ, r[0] - self.x0, r[1] - self.y0,
                          c[0] - self.x0, c[1] - self.y0, self.dist,
                          self.parent, self.queue, 1 if beside else 0)
        if len(out) and out[0] < 0:
            return None
        xs, ys = np.divmod(out, self.occ.shape[1])
        return list(zip((xs + self.x0).tolist(), (ys + self.y0).tolist(),
                        strict=True))

    def walk_ops(self, r: Cell, c: Cell) -> list[Op] | None:
        """The ``move`` operations of :meth:`walk` ``(r, c)`` (the shared
        :func:`instances.schedule.move_op` objects, kept per box cell so
        that a walk becomes a list by one indexing step), or None."""
        self._fit(c)
        out = _walk_astar(self.occ, r[0] - self.x0, r[1] - self.y0,
                          c[0] - self.x0, c[1] - self.y0, self.dist,
                          self.parent, self.queue, 1)
        if len(out) and out[0] < 0:
            return None
        if self._ops is None:
            self._ops = np.full(self.occ.size, None, dtype=object)
            self._have = np.zeros(self.occ.size, dtype=bool)
        grid = self._ops
        miss = out[~self._have[out]]
        if miss.size:
            H = self.occ.shape[1]
            for v in np.unique(miss).tolist():
                grid[v] = move_op((v // H + self.x0, v % H + self.y0))
            self._have[miss] = True
        return grid[out].tolist()
