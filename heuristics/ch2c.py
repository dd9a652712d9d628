"""CH2C: Configuration → Histogram → Configuration (Becker et al.).

The reference implementation of the histogram-based approximation of
Becker, Fekete, Friemel et al. (CCCG 2025) as described by the seed paper
(Garcia et al., CASE 2025, "Approximation Algorithm") and reconstructed in
ALGORITHMS.md §2.

Pipeline (in a normalised frame σ where the target lies strictly below the
start, or, for intersecting boxes, with both histograms standing on
``β = min(ymin S, ymin T)``):

* **Phase I** turns the start into a histogram ``H_s`` standing on row β;
  exact path: free components are lowered by *segment shifts* (§2.5).
* **Phase II** turns ``H_s`` into the hanging histogram ``H_t`` produced by
  plan B (§2.6): a sideways shift (the seed's row shift, or the general
  *crawl*) until the two share a column, then transfers paired by the
  sorted 1-D transport (``pairing="flow"``) or by the seed's
  topmost-leftmost rule (``pairing="seed"``).
* **Phase III** is plan B = Phase I on the mirrored target, executed
  backwards (REVERSE, §2.4).

Any phase whose exact path meets an illegal step (``NotTwoScaled``) is
finished by the general *S-growth* fallback (§2.8) from its current
configuration, so every connected start and target with ``n >= 2`` gets a
valid schedule.

Guarantees
----------
* On the exact path with ``pairing="flow"`` and separated boxes, the total
  tile displacement equals the L1 matching lower bound
  ``M = y(C_s) − y(C_t) + Σ_k |P_s(k) − P_t(k)|`` (§2.9): carry-optimal in
  displacement. Becker et al. prove a constant-factor makespan for
  2-scaled inputs with disjoint boxes.
* The fallback (S-growth, crawl) and the overlapping-boxes adaptation
  (§2.10) are legal and complete but carry **no approximation guarantee**;
  ``meta["guarantee"]`` says which applies.

Implementation notes (choices the sources leave open)
-----------------------------------------------------
* Frames: the 8 grid symmetries (``instances.geometry.symmetry``) put the
  target below the start (indices 0, 6, 1, 3 for target below, above,
  left, right); the schedule is mapped back with the inverse.
* Two bisectors, ``bisector="auto"``: horizontal iff the vertical box gap
  is at most the horizontal one (the seed's rule). Overlapping boxes use
  the bottom side by default; ``bisector="best"`` tries all four.
* S-growth (:class:`_Growth`) prefers the seed's one-run shift wherever
  it is legal (local lowering), then own-column growth, then the
  farthest tile; the stalk takes the nearest removable tile (else the
  farthest).
* Phase II sideways shift: the seed's row shift when all row runs have
  length >= 2 (``shift="auto"``), else the crawl; both lower the
  remaining matching by exactly their displacement.
* Every step is checked while planning; :func:`solvers.registry.solve`
  verifies the final schedule independently (``self_check=True`` also
  verifies inside :func:`ch2c`).

References
----------
A. T. Becker, S. P. Fekete, J. Friemel, et al., "Efficient Reconfiguration
of Tile Arrangements by a Single Active Robot", CCCG 2025,
arXiv:2502.09299.
"""

from __future__ import annotations

import time
from bisect import bisect_left, insort
from collections import defaultdict, deque
from collections.abc import Callable, Iterable
from heapq import heappop, heappush
from typing import Any

from heuristics.builder import Builder, PlanError, bfs_distances, move_op
from heuristics.grid_kernels import Occupancy
from instances.config import lockstep_split, ring_groups
from instances.cost import CostModel
from instances.geometry import (
    Cell,
    bounding_box,
    inverse_symmetry,
    manhattan,
    neighbours,
    symmetry,
)
from instances.instance import Instance
from instances.result import Result, Status
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule
from instances.verify import verify

__all__ = ["NotTwoScaled", "ch2c", "l1_separated", "reverse_ops"]

STRATEGIES = ("one_by_one", "all_at_once")
SWEEPS = ("alternate", "same")
BISECTORS = ("auto", "horizontal", "vertical", "best")
BASES = ("target-top", "mid", "start-bottom")
PAIRINGS = ("flow", "seed")
SHIFTS = ("auto", "rows", "crawl")
EXACT = ("try", "never")

#: Symmetry indices (instances.geometry.symmetry) that put the target
#: below the start: T below, T above, T left, T right.
_SIG_BELOW, _SIG_ABOVE, _SIG_LEFT, _SIG_RIGHT = 0, 6, 1, 3

GUARANTEE_EXACT = ("exact path, separated boxes: tile displacement equals "
                   "the L1 matching bound (flow pairing); constant-factor "
                   "makespan for 2-scaled inputs (Becker et al.)")
GUARANTEE_NONE = ("general fallback (S-growth/crawl) or overlapping boxes: "
                  "valid schedule, no approximation guarantee")


class NotTwoScaled(Exception):
    """The exact (2-scaled) path met a step it cannot take legally."""


class _Timeout(Exception):
    pass


def _yx(c: Cell) -> tuple[int, int]:
    return (c[1], c[0])


# ------------------------------------------------------------ removability
def _arcs(tiles: set[Cell], p: Cell) -> int:
    """Number of locally separated neighbour groups of p (3×3 ring)."""
    return len(ring_groups(tiles, p))


def removable(tiles: set[Cell], p: Cell, budget: int = 4096,
              occ: Occupancy | None = None) -> bool:
    """True only if ``tiles − {p}`` is connected (``tiles`` connected).

    A local 3×3 test decides most cases; otherwise lock-step searches run
    from each locally separated neighbour group until all groups meet
    (True) or one is exhausted (False). If the searches exceed ``budget``
    expansions the answer is a conservative False. With ``occ`` (a
    mirror of ``tiles``) the searches run compiled, with the same answer.
    """
    starts = ring_groups(tiles, p)
    if len(starts) == 1:
        return True
    if not starts:
        return False
    if occ is not None:
        return bool(occ.lockstep(p, starts, budget))
    return bool(lockstep_split(tiles, p, starts, budget)[0])


#: Radius around a cycle-closing drop within which cached "cut" answers
#: of S-growth are forgotten.
_CYCLE_RADIUS = 3
#: Size of the BFS ball around the robot searched for the nearest local
#: move before the column scan.
_BALL = 64


# ------------------------------------------------------------ utilities
class _Clock:
    def __init__(self, time_limit: float | None):
        self.deadline = (None if time_limit is None
                         else time.perf_counter() + time_limit)
        self.calls = 0

    def check(self) -> None:
        self.calls += 1
        if (self.deadline is not None and self.calls % 64 == 0
                and time.perf_counter() > self.deadline):
            raise _Timeout


def _astar(src: Cell, goal: Cell, tiles: set[Cell],
           beside: bool) -> list[Cell]:
    """Shortest walk over ``tiles`` from ``src`` to ``goal`` (or, with
    ``beside``, to any tile adjacent to ``goal``). A* with the Manhattan
    heuristic, ties toward deeper nodes; deterministic."""
    gx, gy = goal
    off = 1 if beside else 0

    def done(c: Cell) -> bool:
        return abs(c[0] - gx) + abs(c[1] - gy) == off

    if done(src):
        return [src]
    parent: dict[Cell, Cell | None] = {src: None}
    gbest = {src: 0}
    h0 = abs(src[0] - gx) + abs(src[1] - gy) - off
    heap = [(h0, 0, src)]
    pop, push = heappop, heappush
    while heap:
        _f, ng, c = pop(heap)
        g = -ng
        if g > gbest[c]:
            continue
        x, y = c
        if abs(x - gx) + abs(y - gy) == off:
            path = [c]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])  # type: ignore[arg-type]
            path.reverse()
            return path
        g2 = g + 1
        for nb in ((x + 1, y), (x, y + 1), (x - 1, y), (x, y - 1)):
            if nb in tiles and g2 < gbest.get(nb, 1 << 60):
                gbest[nb] = g2
                parent[nb] = c
                push(heap, (g2 + abs(nb[0] - gx) + abs(nb[1] - gy) - off,
                            -g2, nb))
    raise PlanError(f"no walk from {src} to {goal}")


def _path(b: Builder, src: Cell, goal: Cell, beside: bool) -> list[Cell]:
    """:func:`_astar` over ``b.tiles``, compiled when ``b`` has a mirror
    (the same keys and expansion order, hence the same walk)."""
    occ = b.occ
    if occ is None:
        return _astar(src, goal, b.tiles, beside)
    walk = occ.walk(src, goal, beside)
    if walk is None:
        raise PlanError(f"no walk from {src} to {goal}")
    return [src, *walk]


def _emit_path(b: Builder, path: list[Cell]) -> None:
    """Append the moves of a walk (consecutive cells, all tiles)."""
    b.emit_walk(path[1:])


def _straight(a: Cell, c: Cell, tiles: set[Cell]) -> list[Cell] | None:
    """The L-shaped walk a → c (vertical first, then horizontal first) if
    all its cells are tiles; a shortest walk when it exists."""
    (xa, ya), (xc, yc) = a, c
    for vert_first in (True, False):
        if vert_first:
            path = [(xa, y) for y in _span(ya, yc)]
            path += [(x, yc) for x in _span(xa, xc)][1:]
        else:
            path = [(x, ya) for x in _span(xa, xc)]
            path += [(xc, y) for y in _span(ya, yc)][1:]
        if all(q in tiles for q in path):
            return path
        if xa == xc or ya == yc:
            return None
    return None


def _walk(b: Builder, goal: Cell) -> None:
    """Walk the robot onto the tile ``goal`` (straight if possible)."""
    if b.robot != goal:
        path = _straight(b.robot, goal, b.tiles)
        if path is None:
            path = _path(b, b.robot, goal, False)
        _emit_path(b, path)


def _transfer(b: Builder, u: Cell, v: Cell) -> None:
    """transfer(u → v) of §0: step off u, walk next to u, pick it up, carry
    it next to v within the remaining tiles, drop it at v."""
    tiles = b.tiles
    if b.robot == u:
        off = next((nb for nb in neighbours(u) if nb in tiles), None)
        if off is None:
            raise PlanError(f"robot stranded on {u}")
        b.move(off)
    _emit_path(b, _path(b, b.robot, u, True))
    b.pickup(u)
    _emit_path(b, _path(b, b.robot, v, True))
    b.dropoff(v)


def reverse_ops(start_robot: Cell, ops: Iterable[Op],
                mu: Callable[[Cell], Cell] = lambda c: c
                ) -> tuple[Cell, list[Op]]:
    """REVERSE of a planned schedule, mapped through ``mu`` (§2.4).

    Returns ``(first_robot, reversed_ops)``: the reversed schedule starts
    with the robot on ``mu(final robot cell of the plan)``. Operations run
    in reverse order; a pickup at q becomes a dropoff at q and vice versa
    (the robot cell is unchanged); a move r→c becomes the move c→r, using
    the robot cell recorded before each operation.

    Legality: a reverse pickup at q yields the forward configuration from
    before the forward drop at q, which was connected; reverse drops never
    disconnect; adjacency and emptiness are preserved; moves between a
    forward pickup and dropoff stay loaded. ``mu`` is a grid symmetry.
    """
    ops = list(ops)
    before: list[Cell] = []
    r = tuple(start_robot)
    for op in ops:
        before.append(r)
        if op.kind == MOVE:
            r = (op.x, op.y)
    out: list[Op] = []
    for op, rb in zip(reversed(ops), reversed(before), strict=True):
        if op.kind == MOVE:
            out.append(move_op(mu(rb)))
        else:
            c = mu((op.x, op.y))
            kind = DROPOFF if op.kind == PICKUP else PICKUP
            out.append(Op(kind, c[0], c[1]))
    return mu(r), out  # type: ignore[arg-type]


def _span(a: int, c: int) -> range:
    """a, a±1, ..., c inclusive."""
    return range(a, c + 1) if c >= a else range(a, c - 1, -1)


def _counters(ops: Iterable[Op]) -> dict[str, int]:
    me = ml = pk = dp = 0
    loaded = False
    for op in ops:
        if op.kind == MOVE:
            if loaded:
                ml += 1
            else:
                me += 1
        elif op.kind == PICKUP:
            pk += 1
            loaded = True
        else:
            dp += 1
            loaded = False
    return {"move_empty": me, "move_loaded": ml, "pickup": pk,
            "dropoff": dp}


def l1_separated(start: Iterable[Cell], target: Iterable[Cell]) -> int:
    """``M = y(S) − y(T) + Σ_k |P_S(k) − P_T(k)|`` (§2.9), the L1 minimum
    perfect matching when ``ymin(S) > ymax(T)``; ``P(k)`` counts tiles with
    ``x <= k``."""
    start, target = list(start), list(target)
    cs: dict[int, int] = {}
    ct: dict[int, int] = {}
    for x, _ in start:
        cs[x] = cs.get(x, 0) + 1
    for x, _ in target:
        ct[x] = ct.get(x, 0) + 1
    xs = sorted(set(cs) | set(ct))
    total = sum(y for _, y in start) - sum(y for _, y in target)
    ps = pt = 0
    for i, x in enumerate(xs):
        ps += cs.get(x, 0)
        pt += ct.get(x, 0)
        if i + 1 < len(xs):
            total += abs(ps - pt) * (xs[i + 1] - x)
    return total


# ------------------------------------------------------------ Phase I exact
def _grounded(tiles: set[Cell], beta: int) -> set[Cell]:
    g: set[Cell] = set()
    for x, y in tiles:
        if y == beta:
            yy = beta
            while (x, yy) in tiles:
                g.add((x, yy))
                yy += 1
    return g


def _comp(start: Iterable[Cell], cells: set[Cell]) -> set[Cell]:
    comp = set(start)
    queue = deque(comp)
    while queue:
        c = queue.popleft()
        for nb in neighbours(c):
            if nb in cells and nb not in comp:
                comp.add(nb)
                queue.append(nb)
    return comp


def _shift_down(b: Builder, K: set[Cell], d: int, beta: int,
                clock: _Clock) -> set[Cell]:
    """Translate K one row down by one segment shift per maximal vertical
    run (§2.3), columns in sweep direction ``d``, lower runs first."""
    bycol: dict[int, list[int]] = {}
    for x, y in K:
        bycol.setdefault(x, []).append(y)
    tiles = b.tiles
    for x in sorted(bycol, reverse=d < 0):
        ys = sorted(bycol[x])
        runs = []
        yb = prev = ys[0]
        for y in ys[1:]:
            if y != prev + 1:
                runs.append((yb, prev))
                yb = y
            prev = y
        runs.append((yb, prev))
        for yb, yt in runs:
            clock.check()
            if yt == yb:
                raise NotTwoScaled(f"run of length 1 at {(x, yb)}")
            if yb - 1 < beta or (x, yb - 1) in tiles:
                raise NotTwoScaled(f"no landing cell below {(x, yb)}")
            top = (x, yt)
            if not removable(tiles, top, occ=b.occ):
                raise NotTwoScaled(f"run top {top} is a cut tile")
            _walk(b, (x, yt - 1))
            b.pickup(top)
            for y in range(yt - 2, yb - 1, -1):
                b.move((x, y))
            b.dropoff((x, yb - 1))
    return {(x, y - 1) for x, y in K}


def _sweep_dir(b: Builder, cells: Iterable[Cell]) -> int:
    xs = [c[0] for c in cells]
    lo, hi = min(xs), max(xs)
    return 1 if b.robot[0] - lo <= hi - b.robot[0] else -1


def _phase1_exact(b: Builder, beta: int, strategy: str,
                  clock: _Clock, sweep: str = "alternate") -> None:
    """PHASE_I of §2.5 (segment shifts); raises NotTwoScaled.

    ``sweep="alternate"``: each shift visits the columns in the direction
    opposite to the previous one (the first from the end nearer the
    robot), so the robot never walks back across the shifted part.
    ``sweep="same"``: the seed's subroutine ("visits every column ...,
    moving the topmost tile of each column down") in one fixed direction,
    the first shift's, for every shift: the robot walks back across the
    shifted part before each further shift (the seed's account of why
    all-at-once costs more on a U-shaped start)."""
    tiles = b.tiles
    same = sweep == "same"
    d = _sweep_dir(b, tiles)
    d0 = d
    while min(y for _, y in tiles) > beta:
        _shift_down(b, set(tiles), d, beta, clock)
        if not same:
            d = -d
    K: set[Cell] = set()
    while True:
        free = tiles - _grounded(tiles, beta)
        if not free:
            return
        if strategy == "all_at_once":
            K = free
        elif not K:
            K = _comp([_nearest_free(b, free)], free)
        d = d0 if same else _sweep_dir(b, K)
        K = _shift_down(b, K, d, beta, clock)
        K = _shift_down(b, K, d if same else -d, beta, clock)
        if strategy == "one_by_one":
            free = tiles - _grounded(tiles, beta)
            meet = K & free
            K = _comp(meet, free) if meet else set()


def _nearest_free(b: Builder, free: set[Cell]) -> Cell:
    """The free tile nearest the robot (BFS on the tiles), ties (y, x)."""
    dist = bfs_distances(b.robot, b.tiles)
    return min(free, key=lambda c: (dist.get(c, 1 << 60), c[1], c[0]))


# ------------------------------------------------------------ S-growth
class _Growth:
    """S-growth (§2.8): grow a histogram H on row β inside C until H = C.

    Works for any connected C with ``ymin(C) >= β`` and ``n >= 2``. First
    a stalk brings a tile down to β, then H starts as the grounded columns
    over the longest run on β, closed under absorption. Each step, in
    order of preference:

    1. *local lowering* (the seed's shift, one free vertical run at a
       time): the run's top goes to the empty cell under the run, carried
       straight down the run (a run of length 1 needs a side pair); the
       run just lowered first, then the walking-nearest, then any column;
       when the cell under the run is H's frontier the run lands;
    2. *growth*: a column's topmost free tile onto its own column's
       frontier (or base extension);
    3. *far move*: the tile farthest (BFS) from H, which is never a cut
       tile, onto the frontier cell minimising ``(|Δx|, d)``.

    Steps 1–2 are taken only after :func:`removable` says yes (an exact
    "yes"); negative answers are cached, which can only skip moves. Step
    1 strictly lowers Σy and steps 2–3 grow H, so the loop terminates;
    step 3 always exists, so it never gets stuck. Only vertical moves
    within a column keep the profile (and the displacement optimal);
    there is no approximation guarantee.
    """

    def __init__(self, b: Builder, beta: int, clock: _Clock,
                 info: dict[str, Any]):
        self.b = b
        self.tiles = b.tiles
        self.beta = beta
        self.clock = clock
        self.info = info

    # ---------------------------------------------------- stalk
    def _stalk(self) -> None:
        tiles, beta, b = self.tiles, self.beta, self.b
        low = min(tiles, key=_yx)
        if low[1] < beta:
            raise PlanError("tile below the base row")
        while low[1] > beta:
            self.clock.check()
            v = (low[0], low[1] - 1)
            u = None
            dist = bfs_distances(low, tiles)
            # Nearest removable tile first (a few), else the farthest.
            order = sorted(dist, key=lambda c: (dist[c], -c[1], c[0]))
            for c in order[1:65]:
                if removable(tiles, c, 256, self.b.occ):
                    u = c
                    break
            if u is None:
                u = order[-1]
                self.info["far_moves"] = self.info.get("far_moves", 0) + 1
            _transfer(b, u, v)
            self.info["stalk_moves"] = self.info.get("stalk_moves", 0) + 1
            low = v

    # ---------------------------------------------------- H bookkeeping
    def _init(self) -> None:
        tiles, beta = self.tiles, self.beta
        row = sorted(x for x, y in tiles if y == beta)
        best = (0, 0, 0)
        i = 0
        while i < len(row):
            j = i
            while j + 1 < len(row) and row[j + 1] == row[j] + 1:
                j += 1
            if j - i + 1 > best[0]:
                best = (j - i + 1, row[i], row[j])
            i = j + 1
        self.L, self.R = best[1], best[2]
        self.H: set[Cell] = set()
        self.hcol: dict[int, int] = {}
        for x in range(self.L, self.R + 1):
            self.hcol[x] = 0
            self._absorb_col(x, fresh=True)
        self.free: dict[int, list[int]] = {}
        for x, y in tiles:
            if (x, y) not in self.H:
                self.free.setdefault(x, []).append(y)
        for ys in self.free.values():
            ys.sort()
        self.nfree = len(tiles) - len(self.H)

    def _remove_free(self, x: int, y: int) -> None:
        ys = self.free[x]
        i = bisect_left(ys, y)
        del ys[i]
        if not ys:
            del self.free[x]
        self.nfree -= 1

    def _absorb_col(self, x: int, fresh: bool = False) -> None:
        tiles, H = self.tiles, self.H
        y = self.beta + self.hcol[x]
        while (x, y) in tiles:
            H.add((x, y))
            self.hcol[x] += 1
            if not fresh:
                self._remove_free(x, y)
            y += 1

    def _extend(self, x: int, dropped: bool) -> None:
        """Add the base cell (x, β) (dropped now, or a free tile) to H and
        keep absorbing outward."""
        beta, tiles = self.beta, self.tiles
        step = -1 if x < self.L else 1
        while True:
            self.H.add((x, beta))
            self.hcol[x] = 1
            if not dropped:
                self._remove_free(x, beta)
            dropped = False
            if step < 0:
                self.L = x
            else:
                self.R = x
            self._absorb_col(x)
            x += step
            if (x, beta) not in tiles:
                return

    def _frontier(self, x: int) -> Cell | None:
        if self.L <= x <= self.R:
            return (x, self.beta + self.hcol[x])
        if x == self.L - 1 or x == self.R + 1:
            return (x, self.beta)
        return None

    def _do(self, u: Cell, v: Cell) -> None:
        _transfer(self.b, u, v)
        if hasattr(self, "cutc"):
            self._touched(u, v)
        self._remove_free(u[0], u[1])
        x = v[0]
        if self.L <= x <= self.R:
            self.H.add(v)
            self.hcol[x] += 1
            self._absorb_col(x)
        else:
            self._extend(x, dropped=True)

    # ---------------------------------------------------- steps
    def _try_column(self, x: int) -> bool:
        v = self._frontier(x)
        ys = self.free.get(x)
        if v is None or not ys:
            return False
        for y in reversed(ys[-2:]):
            u = (x, y)
            if removable(self.tiles, u, 256, self.b.occ):
                self._do(u, v)
                return True
        return False

    def _column_step(self) -> bool:
        """Drain the current column, else sweep the active columns in the
        current direction and then back."""
        if self._try_column(self.pos):
            return True
        lo, hi = self.L - 1, self.R + 1
        cols = sorted(x for x in self.free if lo <= x <= hi)
        pos = self.pos
        if self.dir > 0:
            ahead = [x for x in cols if x > pos]
            back = [x for x in reversed(cols) if x < pos]
        else:
            ahead = [x for x in reversed(cols) if x < pos]
            back = [x for x in cols if x > pos]
        for seq, flip in ((ahead, False), (back, True)):
            for x in seq:
                if self._try_column(x):
                    if flip:
                        self.dir = -self.dir
                    self.pos = x
                    return True
        return False

    def _far_step(self) -> None:
        """Move the tile farthest from H (BFS in C), which is never a cut
        tile, to the frontier cell minimising ``(|Δx|, d)``. The BFS order
        is reused while its next tile passes :func:`removable`; it is
        recomputed otherwise, so the first pick after a BFS needs no
        check."""
        tiles, H = self.tiles, self.H
        u = None
        order = self.far_order
        while order:
            c = order.pop()
            if c in tiles and c not in H:
                if removable(tiles, c, 256, self.b.occ):
                    u = c
                break
        if u is None:
            dist = {c: 0 for c in H}
            queue = deque(H)
            seen = []
            while queue:
                c = queue.popleft()
                seen.append(c)
                dc = dist[c] + 1
                for nb in neighbours(c):
                    if nb in tiles and nb not in dist:
                        dist[nb] = dc
                        queue.append(nb)
            # ascending, so pop() yields the farthest, topmost, leftmost
            order = sorted((c for c in seen if dist[c]),
                           key=lambda c: (dist[c], c[1], -c[0]))
            u = order.pop()
            self.far_order = order
        best = None
        for x in range(self.L - 1, self.R + 2):
            v = self._frontier(x)
            key = (abs(u[0] - x), manhattan(u, v), x)
            if best is None or key < best[0]:
                best = (key, v)
        self.info["far_moves"] = self.info.get("far_moves", 0) + 1
        self._do(u, best[1])
        self.pos = best[1][0]

    # ---------------------------------------------------- local lowering
    def _local_at(self, c: Cell) -> tuple[Cell, Cell, list[Cell]] | None:
        """The local move whose robot cell is c, if any: ``(u, w, carry)``.

        The seed's shift, one run at a time: the top u of a free vertical
        run goes to the empty cell w below the run (stand below u, carry
        down the run). A run of length 1 uses a side pair (stand beside u,
        one loaded move down, drop under u). If w is the column's
        frontier, the whole run lands in H.
        """
        tiles, H, beta = self.tiles, self.H, self.beta
        if c not in tiles:
            return None
        x, y = c
        if c not in H:
            u = (x, y + 1)
            if (u in tiles and (x, y + 2) not in tiles
                    and u not in H):
                yb = y
                while (x, yb - 1) in tiles:
                    yb -= 1
                if yb - 1 >= beta and (x, yb) not in H \
                        and self._removable(u):
                    return (u, (x, yb - 1),
                            [(x, yy) for yy in range(y - 1, yb - 1, -1)])
        if (x, y - 1) not in tiles or y - 1 < beta:
            return None
        for ux in (x - 1, x + 1):
            u = (ux, y)
            if (u in tiles and u not in H and (ux, y + 1) not in tiles
                    and (ux, y - 1) not in tiles and self._removable(u)):
                return (u, (ux, y - 1), [(x, y - 1)])
        return None

    def _removable(self, u: Cell) -> bool:
        """removable() with a cache of negative answers. A stale "no" only
        skips a move, so the cache can never cause an illegal step."""
        if self.cutc.get(u) == self.epoch:
            return False
        if removable(self.tiles, u, self.budget, self.b.occ):
            return True
        self.cutc[u] = self.epoch
        return False

    def _touched(self, u: Cell, w: Cell) -> None:
        """Forget cached answers near the changed cells; after a drop that
        may close a cycle, also within a radius (far ones expire with the
        epoch; stale "no" answers are safe)."""
        cutc = self.cutc
        for cx, cy in (u, w):
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    cutc.pop((cx + dx, cy + dy), None)
        self.moves += 1
        if self.moves % 1024 == 0:
            self.epoch += 1
        elif cutc and _arcs(self.tiles, w) >= 2:
            wx, wy = w
            r = _CYCLE_RADIUS
            if len(cutc) < 4 * r * r:
                for c in [c for c in cutc
                          if abs(c[0] - wx) + abs(c[1] - wy) <= r]:
                    del cutc[c]
            else:
                for dx in range(-r, r + 1):
                    k = r - abs(dx)
                    for dy in range(-k, k + 1):
                        cutc.pop((wx + dx, wy + dy), None)

    def _local_step(self, use_cache: bool) -> bool:
        """Find and do a local move: first the run just lowered (drain),
        then the walking-nearest one within a small BFS ball, then any
        column, outward from the robot's column."""
        tiles, b = self.tiles, self.b
        if self.last is not None:
            mv = self._local_at(self.last)
            if mv is not None:
                path = _straight(b.robot, self.last, tiles)
                if path is not None:
                    self._exec_local(path, *mv)
                    return True
        r = b.robot
        parent: dict[Cell, Cell | None] = {r: None}
        queue = deque([r])
        while queue and len(parent) < _BALL:
            c = queue.popleft()
            mv = self._local_at(c)
            if mv is not None:
                path = [c]
                while parent[path[-1]] is not None:
                    path.append(parent[path[-1]])  # type: ignore[arg-type]
                path.reverse()
                self._exec_local(path, *mv)
                return True
            x, y = c
            for nb in ((x + 1, y), (x, y + 1), (x - 1, y), (x, y - 1)):
                if nb in tiles and nb not in parent:
                    parent[nb] = c
                    queue.append(nb)
        free, stamp, stuck = self.free, self.stamp, self.stuck
        rx = r[0]
        lo, hi = min(free), max(free)
        for dx in range(max(rx - lo, hi - rx) + 1):
            for x in ((rx + dx, rx - dx) if dx else (rx,)):
                if x not in free:
                    continue
                key = (stamp[x - 1], stamp[x], stamp[x + 1])
                if use_cache and stuck.get(x) == key:
                    continue
                for c in self._stands(x):
                    mv = self._local_at(c)
                    if mv is not None:
                        path = _straight(r, c, tiles) or _path(
                            b, r, c, False)
                        self._exec_local(path, *mv)
                        return True
                stuck[x] = key
        return False

    def _stands(self, x: int) -> list[Cell]:
        """Robot cells of the local moves of column x's free runs, lower
        runs first."""
        ys = self.free[x]
        out: list[Cell] = []
        i = 0
        while i < len(ys):
            j = i
            while j + 1 < len(ys) and ys[j + 1] == ys[j] + 1:
                j += 1
            if j > i:
                out.append((x, ys[j] - 1))
            else:
                out += [(x - 1, ys[j]), (x + 1, ys[j])]
            i = j + 1
        return [c for c in out if c in self.tiles]

    def _exec_local(self, path: list[Cell], u: Cell, w: Cell,
                    carry: list[Cell]) -> None:
        b, beta = self.b, self.beta
        _emit_path(b, path)
        b.pickup(u)
        _emit_path(b, [path[-1], *carry])
        b.dropoff(w)
        self._touched(u, w)
        self._remove_free(u[0], u[1])
        self.info["local_moves"] = self.info.get("local_moves", 0) + 1
        x = w[0]
        for dx in (-1, 0, 1):
            self.stamp[x + dx] += 1
        # the lowered run's next robot cell (if it is still a run)
        self.last = (x, u[1] - 2) if path[-1][0] == x else None
        if self.L <= x <= self.R and w[1] == beta + self.hcol[x]:
            self.H.add(w)
            self.hcol[x] += 1
            self._absorb_col(x)
        elif (x == self.L - 1 or x == self.R + 1) and w[1] == beta:
            self._extend(x, dropped=True)
        else:
            insort(self.free.setdefault(x, []), w[1])
            self.nfree += 1

    def run(self) -> None:
        self._stalk()
        self._init()
        self.pos = self.b.robot[0]
        self.dir = 1
        self.cutc: dict[Cell, int] = {}
        self.stuck: dict[int, tuple[int, int, int]] = {}
        self.stamp: defaultdict[int, int] = defaultdict(int)
        self.last: Cell | None = None
        self.far_order: list[Cell] = []
        self.budget = 12
        self.epoch = 0
        self.moves = 0
        guard = 0
        n = len(self.tiles)
        limit = n * (2 + max(y for _, y in self.tiles) - self.beta) \
            + n * n + 100
        while self.nfree:
            self.clock.check()
            guard += 1
            if guard > limit:
                raise PlanError("S-growth made no progress")
            if self._local_step(True):
                continue
            self.epoch += 1
            if self._local_step(False):
                continue
            self.last = None
            if not self._column_step():
                self._far_step()
            self.stamp.clear()
            self.stuck.clear()


def _phase1(b: Builder, beta: int, strategy: str, exact: str,
            clock: _Clock, info: dict[str, Any],
            sweep: str = "alternate") -> str:
    """Phase I on the builder's tiles onto row β; returns the path."""
    if exact == "try":
        mark = len(b.ops)
        try:
            _phase1_exact(b, beta, strategy, clock, sweep)
            return "exact"
        except NotTwoScaled as e:
            info["fallback_reason"] = str(e)
            info["exact_ops_before_fallback"] = len(b.ops) - mark
    else:
        info["fallback_reason"] = "exact path disabled"
    _Growth(b, beta, clock, info).run()
    return "fallback"


# ------------------------------------------------------------ Phase II

def _profile(cells, beta: int, what: str
             ) -> tuple[int, int, dict[int, int], dict[int, int]]:
    """Base-row ends and per-column counts above / below row ``beta`` of a
    histogram on ``beta``; PlanError if the base row is not contiguous."""
    row = sorted(x for x, y in cells if y == beta)
    if not row or row[-1] - row[0] + 1 != len(row):
        raise PlanError(f"Phase II {what} is not a histogram on β")
    up: dict[int, int] = {}
    down: dict[int, int] = {}
    for x, y in cells:
        if y > beta:
            up[x] = up.get(x, 0) + 1
        elif y < beta:
            down[x] = down.get(x, 0) + 1
    return row[0], row[-1], up, down

class _Phase2:
    """Phase II between histograms sharing row β (§2.6, §2.10).

    The current configuration is always one contiguous base run
    ``[bl, br]`` on β with contiguous columns above (``up``) and below
    (``down``). The target ``Ht`` is hanging (separated case) or standing
    (overlapping boxes). Sources are column tops and, outside the target's
    base, base-row ends; targets are the next cells of target columns and
    base extensions next to the row ends.
    """

    def __init__(self, b: Builder, beta: int, target: set[Cell],
                 clock: _Clock, info: dict[str, Any]):
        self.b, self.beta, self.clock, self.info = b, beta, clock, info
        self.target = target
        self.bl, self.br, self.up, self.down = _profile(b.tiles, beta,
                                                        "input")
        self.c1, self.c2, self.tup, self.tdown = _profile(target, beta,
                                                          "target")

    # ---------------------------------------------------- cells
    def _inb(self, x: int) -> bool:
        return self.bl <= x <= self.br

    def _int(self, x: int) -> bool:
        return self.c1 <= x <= self.c2

    def src_units(self, x: int) -> int:
        n = max(0, self.up.get(x, 0) - self.tup.get(x, 0))
        if self._inb(x) and not self._int(x):
            n += 1
        return n

    def tgt_units(self, x: int) -> int:
        n = max(0, self.tup.get(x, 0) - self.up.get(x, 0))
        n += max(0, self.tdown.get(x, 0) - self.down.get(x, 0))
        if self._int(x) and not self._inb(x):
            n += 1
        return n

    def src_cell(self, x: int) -> Cell | None:
        up = self.up.get(x, 0)
        if up > self.tup.get(x, 0):
            return (x, self.beta + up)
        if (self._inb(x) and not self._int(x) and up == 0
                and self.down.get(x, 0) == 0 and self.br > self.bl
                and x in (self.bl, self.br)):
            return (x, self.beta)
        return None

    def tgt_cell(self, x: int) -> Cell | None:
        if not self._inb(x):
            if self._int(x) and x in (self.bl - 1, self.br + 1):
                return (x, self.beta)
            return None
        down = self.down.get(x, 0)
        if down < self.tdown.get(x, 0):
            return (x, self.beta - down - 1)
        up = self.up.get(x, 0)
        if up < self.tup.get(x, 0):
            return (x, self.beta + up + 1)
        return None

    def _ok(self, p: Cell, q: Cell) -> bool:
        tiles = self.b.tiles
        return any(nb in tiles and nb != p for nb in neighbours(q))

    def _stand_src(self, p: Cell) -> Cell:
        x, y = p
        if y != self.beta:
            return (x, y - 1) if y > self.beta else (x, y + 1)
        return (x + 1, y) if x == self.bl else (x - 1, y)

    def _stand_tgt(self, q: Cell) -> Cell:
        x, y = q
        if y != self.beta:
            return (x, y - 1) if y > self.beta else (x, y + 1)
        return (x + 1, y) if x < self.bl else (x - 1, y)

    def _hpath(self, a: Cell, c: Cell) -> list[Cell]:
        """A shortest walk inside the current two-sided histogram: down
        (up) to the highest (lowest) row that spans both columns, across,
        and back; checked cell by cell, A* if the check fails."""
        beta = self.beta
        (xa, ya), (xc, yc) = a, c
        lo, hi = min(xa, xc), max(xa, xc)
        if ya >= beta and yc >= beta:
            ys = min(ya, yc, *(beta + self.up.get(x, 0)
                               for x in range(lo, hi + 1)))
        elif ya <= beta and yc <= beta:
            ys = max(ya, yc, *(beta - self.down.get(x, 0)
                               for x in range(lo, hi + 1)))
        else:
            ys = beta
        path = [(xa, y) for y in _span(ya, ys)]
        path += [(x, ys) for x in _span(xa, xc)][1:]
        path += [(xc, y) for y in _span(ys, yc)][1:]
        tiles = self.b.tiles
        if all(q in tiles for q in path):
            return path
        self.info["astar_walks"] = self.info.get("astar_walks", 0) + 1
        return _path(self.b, a, c, False)

    def _apply(self, p: Cell, q: Cell) -> None:
        self.clock.check()
        b = self.b
        sp = self._stand_src(p)
        if b.robot != sp:
            _emit_path(b, self._hpath(b.robot, sp))
        b.pickup(p)
        beta = self.beta
        x, y = p
        if y > beta:
            self.up[x] -= 1
        elif y < beta:
            self.down[x] -= 1
        elif x == self.bl:
            self.bl += 1
        else:
            self.br -= 1
        sq = self._stand_tgt(q)
        if b.robot != sq:
            _emit_path(b, self._hpath(b.robot, sq))
        b.dropoff(q)
        x, y = q
        if y > beta:
            self.up[x] = self.up.get(x, 0) + 1
        elif y < beta:
            self.down[x] = self.down.get(x, 0) + 1
        elif x < self.bl:
            self.bl = x
        else:
            self.br = x

    # ---------------------------------------------------- sideways shift
    def _rows_ok(self) -> bool:
        """Every row run of the (standing-only) histogram has length >= 2,
        which makes the seed's row shift legal."""
        if self.down and any(self.down.values()):
            return False
        if self.br - self.bl < 1:
            return False
        h = max(self.up.values(), default=0)
        for level in range(1, h + 1):
            run = 0
            for x in range(self.bl, self.br + 2):
                if self.up.get(x, 0) >= level:
                    run += 1
                else:
                    if run == 1:
                        return False
                    run = 0
        return True

    def _rows_pass(self, d: int) -> None:
        """Shift the whole histogram one column in direction d: every row
        run [u, v], top row first, moves its trailing cell to its front."""
        b, beta = self.b, self.beta
        h = max(self.up.values(), default=0)
        for level in range(h, -1, -1):
            y = beta + level
            xs = [x for x in range(self.bl, self.br + 1)
                  if level == 0 or self.up.get(x, 0) >= level]
            runs = []
            for x in xs:
                if runs and runs[-1][1] == x - 1:
                    runs[-1][1] = x
                else:
                    runs.append([x, x])
            if d < 0:
                runs.reverse()
            for u, v in runs:
                self.clock.check()
                tail, head = (u, v) if d > 0 else (v, u)
                _walk(b, (tail + d, y))
                b.pickup((tail, y))
                _walk(b, (head, y))
                b.dropoff((head + d, y))
        self.up = {x + d: k for x, k in self.up.items() if k}
        self.bl += d
        self.br += d

    def _crawl(self, d: int) -> None:
        """General sideways step: the top of the far-end column goes to the
        base extension on the near side."""
        xf = self.bl if d > 0 else self.br
        up = self.up.get(xf, 0)
        p = (xf, self.beta + up) if up else (xf, self.beta)
        q = ((self.br + 1) if d > 0 else (self.bl - 1), self.beta)
        self._apply(p, q)

    def shift(self, mode: str) -> str:
        """Shift sideways until the two base rows share a column."""
        used: list[str] = []
        need = self.br < self.c1 or self.bl > self.c2
        rows = need and mode != "crawl" and self._rows_ok()
        if need and mode == "rows" and not rows:
            self.info["rows_shift_illegal"] = True
        while self.br < self.c1 or self.bl > self.c2:
            d = 1 if self.br < self.c1 else -1
            if rows:
                self._rows_pass(d)
            else:
                self._crawl(d)
            kind = "rows" if rows else "crawl"
            if kind not in used:
                used.append(kind)
        return "+".join(used) or "none"

    # ---------------------------------------------------- pairing
    def _columns(self) -> list[int]:
        lo = min(self.bl, self.c1) - 1
        hi = max(self.br, self.c2) + 1
        return list(range(lo, hi + 1))

    def _triples(self) -> list[list[int]]:
        """Sorted rank pairing of source and target units as
        ``[xs, xd, count]`` runs (the 1-D earth mover solution)."""
        src = [[x, self.src_units(x)] for x in self._columns()]
        tgt = [[x, self.tgt_units(x)] for x in self._columns()]
        src = [s for s in src if s[1]]
        tgt = [t for t in tgt if t[1]]
        out: list[list[int]] = []
        i = j = 0
        while i < len(src) and j < len(tgt):
            k = min(src[i][1], tgt[j][1])
            out.append([src[i][0], tgt[j][0], k])
            src[i][1] -= k
            tgt[j][1] -= k
            if not src[i][1]:
                i += 1
            if not tgt[j][1]:
                j += 1
        if i < len(src) or j < len(tgt):
            raise PlanError("Phase II supply and demand differ")
        return out

    def _seed_move(self) -> bool:
        """Topmost-leftmost feasible source to topmost-leftmost feasible
        target (the seed's rule, restricted to feasible cells)."""
        cols = self._columns()
        srcs = [c for c in (self.src_cell(x) for x in cols
                            if self.src_units(x)) if c]
        tgts = [c for c in (self.tgt_cell(x) for x in cols
                            if self.tgt_units(x)) if c]
        srcs.sort(key=lambda c: (-c[1], c[0]))
        tgts.sort(key=lambda c: (-c[1], c[0]))
        for p in srcs:
            for q in tgts:
                if self._ok(p, q):
                    self._apply(p, q)
                    return True
        return False

    def _remaining(self) -> int:
        return sum(self.src_units(x) for x in self._columns())

    def run(self, pairing: str) -> None:
        left = self._remaining()
        guard = 2 * left + 10
        if pairing == "seed":
            while left:
                guard -= 1
                if guard < 0 or not self._seed_move():
                    raise PlanError("Phase II deadlock (seed pairing)")
                left -= 1
            return
        triples = self._triples()
        while left:
            guard -= 1
            if guard < 0:
                raise PlanError("Phase II made no progress")
            rx = self.b.robot[0]
            done = False
            for t in sorted((t for t in triples if t[2]),
                            key=lambda t: (abs(t[0] - rx), t[0], t[1])):
                p = self.src_cell(t[0])
                q = self.tgt_cell(t[1])
                if p is not None and q is not None and self._ok(p, q):
                    self._apply(p, q)
                    t[2] -= 1
                    done = True
                    break
            if not done:
                # Never observed; keeps the phase complete regardless.
                if not self._seed_move():
                    raise PlanError("Phase II deadlock")
                self.info["flow_repairs"] = (
                    self.info.get("flow_repairs", 0) + 1)
                triples = self._triples()
            left -= 1


# ------------------------------------------------------------ one plan
def _plan_frame(S: set[Cell], T: set[Cell], r0: Cell, *, overlap: bool,
                strategy: str, base: str, pairing: str, shift: str,
                exact: str, clock: _Clock, sweep: str = "alternate"
                ) -> tuple[Builder, dict]:
    """Plan in the normalised frame; returns the builder and meta."""
    info: dict[str, Any] = {}
    if overlap:
        beta = min(min(y for _, y in S), min(y for _, y in T))
        mu: Callable[[Cell], Cell] = lambda c: c  # noqa: E731
    else:
        ys_min = min(y for _, y in S)
        yt_max = max(y for _, y in T)
        if not ys_min > yt_max:
            raise PlanError("frame not normalised")
        beta = {"target-top": yt_max, "start-bottom": ys_min,
                "mid": (yt_max + ys_min) // 2}[base]
        mu = lambda c: (c[0], -c[1])  # noqa: E731
    info["beta"] = beta
    b = Builder(S, r0)
    b.mirror()  # compiled removability tests and walks
    info_a: dict[str, Any] = {}
    path_a = _phase1(b, beta, strategy, exact, clock, info_a, sweep)
    i1 = len(b.ops)
    # Plan B: Phase I on the (mirrored) target, planned only.
    mt = {mu(c) for c in T}
    rt = min(mt, key=_yx)
    bb = Builder(mt, rt)
    bb.mirror()
    info_b: dict[str, Any] = {}
    path_b = _phase1(bb, mu((0, beta))[1], strategy, exact, clock, info_b,
                     sweep)
    ht = {mu(c) for c in bb.tiles}
    p2: dict[str, Any] = {}
    ph2 = _Phase2(b, beta, ht, clock, p2)
    p2["shift"] = ph2.shift(shift)
    ph2.run(pairing)
    if b.tiles != ht:
        raise PlanError("Phase II did not reach H_t")
    i2 = len(b.ops)
    if bb.ops:
        first, rev = reverse_ops(bb.start_robot, bb.ops, mu)
        _walk(b, first)
        for op in rev:
            if op.kind == MOVE:
                b.move(op.cell)
            elif op.kind == PICKUP:
                b.pickup(op.cell)
            else:
                b.dropoff(op.cell)
    info.update(path_I=path_a, path_III=path_b, info_I=info_a,
                info_II=p2, info_III=info_b, bounds=(i1, i2))
    return b, info


def _case(S: frozenset[Cell], T: frozenset[Cell]
          ) -> tuple[str, list[tuple[str, int]], int, int]:
    """Separation case and the admissible (axis, symmetry) choices."""
    sx0, sy0, sx1, sy1 = bounding_box(S)
    tx0, ty0, tx1, ty1 = bounding_box(T)
    choices = []
    # empty rows / columns between the boxes (negative: they share some),
    # as instances.generators.box_gaps
    vgap = max(sy0 - ty1, ty0 - sy1) - 1
    hgap = max(sx0 - tx1, tx0 - sx1) - 1
    if ty1 < sy0:
        choices.append(("horizontal", _SIG_BELOW))
    elif sy1 < ty0:
        choices.append(("horizontal", _SIG_ABOVE))
    if tx1 < sx0:
        choices.append(("vertical", _SIG_LEFT))
    elif sx1 < tx0:
        choices.append(("vertical", _SIG_RIGHT))
    if len(choices) == 2:
        case = "bisectors"
    elif choices:
        case = choices[0][0]
    else:
        case = "overlap"
    return case, choices, vgap, hgap


def _run_one(instance: Instance, sig: int, overlap: bool,
             opts: dict[str, str], clock: _Clock
             ) -> tuple[Schedule, dict[str, Any]]:
    f = symmetry(sig)
    g = inverse_symmetry(sig)
    S = {f(c) for c in instance.start}
    T = {f(c) for c in instance.target}
    b, info = _plan_frame(S, T, f(instance.robot), overlap=overlap,
                          clock=clock, **opts)
    ops = b.ops
    n_ops = len(ops)
    while n_ops and ops[n_ops - 1].kind == MOVE:
        n_ops -= 1
    i1, i2 = info.pop("bounds")
    i1, i2 = min(i1, n_ops), min(i2, n_ops)
    if sig == 0:
        out = ops[:n_ops]
    else:
        # g is linear: read its matrix off the unit vectors.
        a, c = g((1, 0))
        bb, d = g((0, 1))
        memo: dict[Op, Op] = {}  # moves repeat cells: map each op once
        out = []
        append, get = out.append, memo.get
        for op in ops[:n_ops]:
            m = get(op)
            if m is None:
                k, x, y = op
                m = memo[op] = Op(k, a * x + bb * y, c * x + d * y)
            append(m)
    sched = Schedule(instance.robot, tuple(out))
    info["phases"] = {"I": _counters(ops[:i1]), "II": _counters(ops[i1:i2]),
                      "III": _counters(ops[i2:n_ops])}
    if not overlap:
        info["l1_matching"] = l1_separated(S, T)
    info["symmetry"] = sig
    return sched, info


# ------------------------------------------------------------ entry point
def ch2c(instance: Instance, *, cost: CostModel,
         time_limit: float | None = None, seed: int = 0,
         strategy: str = "one_by_one", bisector: str = "auto",
         base: str = "target-top", pairing: str = "flow",
         shift: str = "auto", exact: str = "try", self_check: bool = False,
         sweep: str = "alternate", **params: Any) -> Result:
    """CH2C (Configuration → Histogram → Configuration), Becker et al.

    Parameters
    ----------
    instance : Instance
        Any connected start and target with ``n >= 2``. With obstacles
        the plans of every orientation (axis and side) and base row are
        tried in order of preference; the first whose drops all avoid the
        obstacles is kept (under ``bisector="best"`` the cheapest of
        those); if there is none the result is ``failed`` with reason
        ``obstacle_in_histogram_area`` (``meta["blocked"]``: each plan
        and its first drop on an obstacle).
    cost : CostModel
        Used to compare candidates under ``bisector="best"`` and to report.
    time_limit : float, optional
        Seconds; exceeding it returns ``timeout`` without a schedule.
    seed : int
        Unused (CH2C is deterministic); recorded.
    strategy : {"one_by_one", "all_at_once"}
        Free components are lowered one by one (Becker et al.) or all
        together; only the empty moves should differ.
    sweep : {"alternate", "same"}
        Column order of the exact path's segment shifts: alternating
        direction (default), or the seed's one fixed direction (the robot
        walks back before each shift). S-growth is unaffected.
    bisector : {"auto", "horizontal", "vertical", "best"}
        Axis for two bisectors: ``auto`` takes the horizontal one when the
        vertical box gap is at most the horizontal one (the seed's rule);
        ``best`` plans both (for overlapping boxes: all four base sides)
        and keeps the cheaper by the verifier's cost. A forced axis that
        does not separate the boxes falls back to ``auto``.
    base : {"target-top", "mid", "start-bottom"}
        Base row β between the boxes (§2.11).
    pairing : {"flow", "seed"}
        Phase II pairing: sorted 1-D transport, or the seed's
        topmost-leftmost rule (for ablations; not carry-optimal).
    shift : {"auto", "rows", "crawl"}
        Sideways shift of Phase II: the seed's row shift when legal (all
        row runs >= 2), else the crawl; ``crawl`` forces the latter.
    exact : {"try", "never"}
        Run the exact path first (default) or go straight to S-growth.
    self_check : bool
        Also verify inside ch2c (off by default: every step is checked
        while planning — adjacency, occupancy and load by the Builder,
        connectivity by exact tests or by the proofs of §2 — and
        :func:`solvers.registry.solve` replays every schedule in the
        independent verifier). ``bisector="best"`` always verifies its
        candidates.

    Returns
    -------
    Result
        ``feasible`` with the schedule; ``meta`` holds ``ch2c_path``
        (``exact``/``fallback``), ``fallback_phases``, ``case``,
        ``bisector``, ``beta``, per-phase counters ``phases`` and
        ``guarantee``. The fallback carries no approximation guarantee.
    """
    opts = {"strategy": strategy, "base": base, "pairing": pairing,
            "shift": shift, "exact": exact, "sweep": sweep}
    for name, value, allowed in (
            ("strategy", strategy, STRATEGIES), ("sweep", sweep, SWEEPS),
            ("bisector", bisector, BISECTORS), ("base", base, BASES),
            ("pairing", pairing, PAIRINGS), ("shift", shift, SHIFTS),
            ("exact", exact, EXACT)):
        if value not in allowed:
            raise ValueError(f"{name} must be one of {allowed}, got "
                             f"{value!r}")
    if params:
        raise ValueError(f"unknown ch2c parameter(s) {sorted(params)}")
    all_params = dict(opts, bisector=bisector, seed=seed,
                      self_check=self_check)
    name = instance.name
    if instance.n < 2:
        return Result("ch2c", name, Status.FAILED, params=all_params,
                      meta={"reason": "ch2c needs n >= 2"})
    clock = _Clock(time_limit)
    case, choices, vgap, hgap = _case(instance.start, instance.target)
    forced_unavailable = False
    obstacles = instance.obstacles
    if case == "overlap":
        cands = [("overlap", s) for s in
                 ((_SIG_BELOW, _SIG_ABOVE, _SIG_LEFT, _SIG_RIGHT)
                  if bisector == "best" or obstacles else (_SIG_BELOW,))]
    elif bisector == "best":
        cands = choices
    else:
        want = bisector
        if want not in ("auto", *[c[0] for c in choices]):
            forced_unavailable = True
        if want not in [c[0] for c in choices]:
            want = "horizontal" if vgap <= hgap else "vertical"
            if want not in [c[0] for c in choices]:
                want = choices[0][0]
        cands = [c for c in choices if c[0] == want]
        if obstacles:  # the other axis too, after the preferred one
            cands += [c for c in choices if c[0] != want]
    # With obstacles: every orientation, then every base row, in order of
    # preference; a plan is kept only if no drop lands on an obstacle
    # (tiles sit only on cells dropped onto or on S, and S avoids O).
    bases = ([base] + [x for x in BASES if x != base]
             if obstacles and case != "overlap" else [base])
    plans = [(axis, sig, bs) for axis, sig in cands for bs in bases]
    compare = bisector == "best" and len(cands) > 1
    best = None
    tried = []
    blocked: list[list[Any]] = []
    try:
        for axis, sig, bs in plans:
            o = opts if bs == base else dict(opts, base=bs)
            sched, info = _run_one(instance, sig, case == "overlap", o,
                                   clock)
            if obstacles:
                hit = next((op.cell for op in sched.operations
                            if op.kind == DROPOFF and op.cell in obstacles),
                           None)
                if hit is not None:
                    blocked.append([axis, sig, bs, list(hit)])
                    continue
            c_val = None
            if self_check or compare:
                v = verify(instance, sched, cost)
                if not v.ok:
                    raise PlanError(f"internal: invalid schedule "
                                    f"(op {v.index}: {v.reason})")
                c_val = v.cost
            info["axis"] = axis
            info["base"] = bs
            tried.append([axis, sig, c_val])
            if best is None or (c_val is not None and c_val < best[0]):
                best = (c_val, sched, info)
            if obstacles and not compare:
                break
    except _Timeout:
        return Result("ch2c", name, Status.TIMEOUT, params=all_params,
                      meta={"reason": "time limit reached", "case": case})
    except PlanError as e:
        return Result("ch2c", name, Status.FAILED, params=all_params,
                      meta={"reason": f"planner error: {e}", "case": case})
    if best is None:
        return Result(
            "ch2c", name, Status.FAILED, params=all_params,
            meta={"reason": "obstacle_in_histogram_area",
                  "detail": "every orientation and base row of the "
                            "histograms puts a tile on an obstacle",
                  "case": case,
                  "blocked": blocked})
    _, sched, info = best
    fb = [ph for ph, key in (("I", "path_I"), ("III", "path_III"))
          if info[key] == "fallback"]
    exact_all = not fb and case != "overlap"
    meta = {
        "ch2c_path": "fallback" if fb else "exact",
        "fallback_phases": fb,
        "case": case,
        "bisector": None if case == "overlap" else info["axis"],
        "symmetry": info["symmetry"],
        "beta": info["beta"],
        "phases": info["phases"],
        "phase_info": {"I": info["info_I"], "II": info["info_II"],
                       "III": info["info_III"]},
        "guarantee": GUARANTEE_EXACT if exact_all else GUARANTEE_NONE,
        "box_gaps": {"vertical": vgap, "horizontal": hgap},
    }
    if len(tried) > 1:
        meta["tried"] = tried
    if obstacles:
        meta["obstacles"] = {"base": info["base"], "blocked": blocked}
    if forced_unavailable:
        meta["bisector_requested"] = bisector  # not a separating axis
    if "l1_matching" in info:
        meta["l1_matching"] = info["l1_matching"]
    return Result("ch2c", name, Status.FEASIBLE, sched, params=all_params,
                  meta=meta)
