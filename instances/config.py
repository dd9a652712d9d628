"""Configurations (polyominoes): connectivity, cut tiles and shape tests.

All functions take any iterable/set of cells; none mutates its input.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Collection, Iterable, Sequence

from instances.geometry import Cell, neighbours

#: The 8 cells around a cell, cyclic: E, NE, N, NW, W, SW, S, SE.
RING: tuple[Cell, ...] = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0),
                          (-1, -1), (0, -1), (1, -1))


def _ring_arc_table() -> tuple[tuple[int, ...], ...]:
    """Per 8-bit occupancy mask of :data:`RING` (bit i = ring cell i): one
    edge-neighbour index (0, 2, 4, 6) per maximal occupied arc that holds
    an edge neighbour. Consecutive ring cells are 4-adjacent, so the edge
    neighbours of one arc are joined without the centre: removing the
    centre is *locally safe* when the entry has at most one index."""
    table = []
    for mask in range(256):
        occ = [(mask >> i) & 1 for i in range(8)]
        if all(occ):
            table.append((0,))
            continue
        start = next(i for i in range(8) if not occ[i])
        reps: list[int] = []
        rep = None
        for s in range(1, 9):
            i = (start + s) % 8
            if occ[i]:
                if rep is None and i % 2 == 0:
                    rep = i
            else:
                if rep is not None:
                    reps.append(rep)
                rep = None
        table.append(tuple(reps))
    return tuple(table)


#: :func:`_ring_arc_table`, computed once (shared by the verifier and the
#: planners' local cut-tile tests).
RING_ARCS: tuple[tuple[int, ...], ...] = _ring_arc_table()


def ring_groups(tiles: Collection[Cell], p: Cell) -> list[Cell]:
    """One occupied 4-neighbour of ``p`` per group that the 3×3 ring
    around p does not join (:data:`RING_ARCS`): one entry means ``p`` is
    removable; several are the start cells for :func:`lockstep_split`."""
    x, y = p
    mask = 0
    for i, (dx, dy) in enumerate(RING):
        if (x + dx, y + dy) in tiles:
            mask |= 1 << i
    return [(x + RING[i][0], y + RING[i][1]) for i in RING_ARCS[mask]]


def lockstep_split(tiles: Collection[Cell], p: Cell,
                   starts: Sequence[Cell], budget: int,
                   witness: bool = False
                   ) -> tuple[bool | None, set[Cell] | None, int]:
    """Is ``p`` a cut tile? Lock-step searches over ``tiles − {p}``.

    ``starts`` holds one tile per locally separated neighbour group of p
    (from :data:`RING_ARCS`); ``tiles`` must be connected. The searches
    advance one cell each in turn; groups that touch merge (union–find).
    Returns ``(True, None, work)`` when all groups meet (p is removable),
    ``(False, W, work)`` when a class of groups is exhausted first — W
    (only with ``witness``) is its cells, a union of components of
    ``tiles − {p}``, so p is a cut tile — and ``(None, None, work)`` when
    more than ``budget`` cells were expanded. ``work`` counts expansions.
    The cost is about ``k·|smallest side|`` for k groups.
    """
    k = len(starts)
    if k <= 1:
        return True, None, 0
    if k == 2:
        return _lockstep2(tiles, p, starts[0], starts[1], budget, witness)
    owner: dict[Cell, int] = {c: j for j, c in enumerate(starts)}
    owner[p] = -1  # never enter p
    root = list(range(k))

    def find(j: int) -> int:
        while root[j] != j:
            root[j] = root[root[j]]
            j = root[j]
        return j

    fronts = [deque([c]) for c in starts]
    live = [1] * k  # non-empty frontiers per class root
    classes = k
    work = 0
    while True:
        for j in range(k):
            fr = fronts[j]
            if not fr:
                continue
            cx, cy = fr.popleft()
            work += 1
            if work > budget:
                return None, None, work
            for nb in ((cx + 1, cy), (cx, cy + 1), (cx - 1, cy),
                       (cx, cy - 1)):
                if nb not in tiles:
                    continue
                o = owner.get(nb)
                if o is None:
                    owner[nb] = j
                    fr.append(nb)
                elif o >= 0:
                    a, b = find(o), find(j)
                    if a != b:
                        root[a] = b
                        live[b] += live[a]
                        classes -= 1
                        if classes == 1:
                            return True, None, work
            if not fr:
                rj = find(j)
                live[rj] -= 1
                if live[rj] == 0:
                    w = None
                    if witness:
                        w = {c for c, o in owner.items()
                             if o >= 0 and find(o) == rj}
                    return False, w, work


def _lockstep2(tiles: Collection[Cell], p: Cell, a: Cell, c: Cell,
               budget: int, witness: bool
               ) -> tuple[bool | None, set[Cell] | None, int]:
    """:func:`lockstep_split` for two groups (the common case), without
    the union–find."""
    owner = {p: -1, a: 0, c: 1}
    fronts = (deque([a]), deque([c]))
    work = 0
    while True:
        for j in (0, 1):
            fr = fronts[j]
            cx, cy = fr.popleft()
            work += 1
            if work > budget:
                return None, None, work
            for nb in ((cx + 1, cy), (cx, cy + 1), (cx - 1, cy),
                       (cx, cy - 1)):
                if nb in tiles:
                    o = owner.get(nb)
                    if o is None:
                        owner[nb] = j
                        fr.append(nb)
                    elif o == 1 - j:
                        return True, None, work
            if not fr:
                w = ({q for q, o in owner.items() if o == j}
                     if witness else None)
                return False, w, work


def components(cells: Iterable[Cell]) -> list[set[Cell]]:
    """Connected components (4-adjacency), largest first, ties by (y, x)."""
    todo = set(cells)
    comps: list[set[Cell]] = []
    while todo:
        seed = todo.pop()
        comp = {seed}
        queue = deque([seed])
        while queue:
            c = queue.popleft()
            for nb in neighbours(c):
                if nb in todo:
                    todo.remove(nb)
                    comp.add(nb)
                    queue.append(nb)
        comps.append(comp)
    comps.sort(key=lambda k: (-len(k), min((c[1], c[0]) for c in k)))
    return comps


def is_connected(cells: Collection[Cell]) -> bool:
    """True when the cell set is non-empty and 4-connected."""
    cells = cells if isinstance(cells, (set, frozenset)) else set(cells)
    if not cells:
        return False
    seed = next(iter(cells))
    seen = {seed}
    stack = [seed]
    while stack:
        c = stack.pop()
        for nb in neighbours(c):
            if nb in cells and nb not in seen:
                seen.add(nb)
                stack.append(nb)
    return len(seen) == len(cells)


def articulation_points(cells: Collection[Cell]) -> set[Cell]:
    """Cut tiles of a connected configuration (iterative Hopcroft–Tarjan).

    A tile is a cut tile when removing it disconnects the rest. Runs in
    O(n); checked against :func:`networkx.articulation_points` in tests.
    """
    cells = cells if isinstance(cells, (set, frozenset)) else set(cells)
    if len(cells) <= 2:
        return set()
    root = min(cells)
    disc: dict[Cell, int] = {root: 0}
    low: dict[Cell, int] = {root: 0}
    cut: set[Cell] = set()
    root_children = 0
    # Stack entries: (cell, parent, iterator over neighbours).
    stack = [(root, None, iter(neighbours(root)))]
    t = 1
    while stack:
        c, parent, it = stack[-1]
        advanced = False
        for nb in it:
            if nb not in cells or nb == parent:
                continue
            if nb in disc:
                if disc[nb] < low[c]:
                    low[c] = disc[nb]
            else:
                disc[nb] = low[nb] = t
                t += 1
                stack.append((nb, c, iter(neighbours(nb))))
                advanced = True
                break
        if advanced:
            continue
        stack.pop()
        if parent is not None:
            if low[c] < low[parent]:
                low[parent] = low[c]
            if parent == root:
                root_children += 1
            elif low[c] >= disc[parent]:
                cut.add(parent)
    if root_children >= 2:
        cut.add(root)
    return cut


def removable_tiles(cells: Collection[Cell]) -> set[Cell]:
    """Tiles whose removal leaves the configuration connected (non-cut)."""
    cells = cells if isinstance(cells, (set, frozenset)) else set(cells)
    if len(cells) == 1:
        return set()
    return set(cells) - articulation_points(cells)


def is_two_scaled(cells: Collection[Cell]) -> bool:
    """True when the set is a union of 2×2 blocks on one aligned lattice
    ``{2i+ox, 2i+ox+1} × {2j+oy, 2j+oy+1}`` for some ``(ox, oy) ∈ {0,1}²``."""
    cells = set(cells)
    if not cells or len(cells) % 4:
        return False
    for ox in (0, 1):
        for oy in (0, 1):
            ok = True
            for x, y in cells:
                bx = x - ((x - ox) % 2)
                by = y - ((y - oy) % 2)
                block = ((bx, by), (bx + 1, by), (bx, by + 1),
                         (bx + 1, by + 1))
                if not all(b in cells for b in block):
                    ok = False
                    break
            if ok:
                return True
    return False


def scale_cells(cells: Iterable[Cell], k: int = 2) -> set[Cell]:
    """Replace each cell by a k×k block (the k-scaled copy)."""
    return {
        (k * x + i, k * y + j)
        for x, y in cells
        for i in range(k)
        for j in range(k)
    }
