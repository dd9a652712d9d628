"""Convoy: tiles travel three at a time as a crawling worm along a lane.

The stored best-known schedules showed why local search stalls on the
separated sets (``benchmarks/bench_anatomy.py``): every trip carries its
tile far and the robot walks back as far (cost ≈ 1.75 × the carried
distance). A worm of three tiles crawls at cost equal to its carried
distance: the robot stands on the middle tile, lifts the rear one, steps
onto the front one and drops ahead — three operations move a tile three
cells and leave the robot on the new middle tile, so no step is empty.
Three tiles crawling ``d`` cells and the robot walking back once cost
about ``4d``, against ``6d`` for three separate trips.

The planner repeats *convoys* until every tile is on the target:

1. **Sources**: up to three removable tiles outside ``T`` taken from the
   rear — largest free-grid distance ``φ`` to the empty target cells,
   the second and third also close to the first (score ``φ − 1.5 d``).
2. **Goal**: the empty target cell next to the remaining tiles nearest
   the first source; when no empty target cell touches them (the shapes
   are apart), the free cell next to them with the smallest ``φ`` (the
   tip of a bridge; the tiles dropped there move on later).
3. **Lane**: a shortest path of free cells from near the sources to the
   goal, each cell touching (8-neighbourhood) the remaining tiles, so
   the worm stays attached.
4. **Pairs**: the sources onto the first three lane cells, then the
   crawl hops ``λ_a → λ_{a+3}``, then the two rear worm tiles onto empty
   target cells next to the goal (or, on a bridge, left in place). The
   longest valid prefix is kept (each pickup is checked removable, each
   dropoff attached); without a lane the first source is carried
   straight to the goal.

The result is a sequence of ``(pickup, dropoff)`` cells;
:func:`solvers.walk_plan.plan` then chooses the stands and the cheapest
walks for the cost model, and the schedule is verified. The robot walks
back once per convoy, so on far transport the cost tends to ``4/3`` of
the carried distance, the figure the moment bound's docstring gives for
far transport (:mod:`lower_bounds.moment`).

Guarantee: none beyond validity (a failed or timed-out run says so, it
never returns an invalid schedule: the registry verifies it). Not
complete: it stops with ``failed`` after ``max_convoys`` convoys
(default ``20 n + 100``) or when no tile outside ``T`` can be lifted.
Measured (unit cost, first instances of the bundled sets, one seed) it
is cheaper than the best of the paper's three algorithms on most
separated instances (bisector-0000: 1,588 against 1,839, below the 30 s
portfolio's 1,594); see ``benchmarks/bench_convoy.py``. The portfolio
runs it in phase 1 and polishes its schedule.
"""

from __future__ import annotations

import itertools
import random
import time
from collections.abc import Callable

import numpy as np
from scipy.ndimage import distance_transform_cdt

from heuristics.grid_kernels import Occupancy
from heuristics.local import free_field
from instances.config import ring_groups
from instances.cost import CostModel
from instances.geometry import Cell, manhattan
from instances.instance import Instance
from instances.jit import njit
from instances.result import Result, Status
from instances.schedule import Schedule
from solvers.walk_plan import plan

_N4 = ((1, 0), (-1, 0), (0, 1), (0, -1))
_N8 = tuple((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy)
_R2 = tuple((dx, dy) for dx in range(-2, 3) for dy in range(-2, 3)
            if 0 < abs(dx) + abs(dy) <= 2)
_FAR = 1 << 30
_DX = np.array([1, -1, 0, 0], dtype=np.int64)
_DY = np.array([0, 0, 1, -1], dtype=np.int64)


class _State:
    """The live tile set and the pairs planned so far."""

    def __init__(self, instance: Instance):
        self.tiles = set(instance.start)
        self.obst = set(instance.obstacles)
        self.pairs: list[tuple[Cell, Cell]] = []
        cells = self.tiles | set(instance.target)
        m = 3 + int(len(cells) ** 0.5)
        self.box = (min(c[0] for c in cells) - m, min(c[1] for c in cells) - m,
                    max(c[0] for c in cells) + m, max(c[1] for c in cells) + m)
        # a compiled mirror of the tiles for the articulation tests
        self.occ = Occupancy(self.tiles, box=self.box)
        self._free_mask: np.ndarray | None = None

    def removable(self, p: Cell) -> bool:
        """Is ``tiles − {p}`` connected? (the ring test, else one
        compiled articulation pass per change of the tiles)."""
        if len(ring_groups(self.tiles, p)) <= 1:
            return True
        return not self.occ.is_cut(p)

    def lift(self, p: Cell) -> None:
        self.tiles.discard(p)
        self.occ.remove(p)

    def put(self, q: Cell) -> None:
        self.tiles.add(q)
        self.occ.add(q)

    def inside(self, c: Cell) -> bool:
        x0, y0, x1, y1 = self.box
        return x0 <= c[0] <= x1 and y0 <= c[1] <= y1 and c not in self.obst

    def attached(self, tiles: set[Cell], q: Cell) -> bool:
        return (q not in tiles and self.inside(q)
                and any((q[0] + dx, q[1] + dy) in tiles for dx, dy in _N4))

    def prefix(self, seq: list[tuple[Cell, Cell]]) -> int:
        """Carry out the longest valid prefix of ``seq``; its length."""
        tiles = self.tiles
        k = 0
        for p, q in seq:
            if p not in tiles or q in tiles or p == q:
                break
            if not self.removable(p):
                break
            tiles.discard(p)
            if not self.attached(tiles, q):
                tiles.add(p)
                break
            self.occ.remove(p)
            self.put(q)
            self.pairs.append((p, q))
            k += 1
        return k

    def _free(self) -> np.ndarray:
        """1 on the cells of the box that are not obstacles, on the
        mirror's grid (rebuilt if the mirror grew)."""
        o = self.occ
        if self._free_mask is None or self._free_mask.shape != o.occ.shape:
            f = np.zeros(o.occ.shape, dtype=np.uint8)
            x0, y0, x1, y1 = self.box
            f[x0 - o.x0:x1 - o.x0 + 1, y0 - o.y0:y1 - o.y0 + 1] = 1
            for x, y in self.obst:
                if 0 <= x - o.x0 < f.shape[0] and 0 <= y - o.y0 < f.shape[1]:
                    f[x - o.x0, y - o.y0] = 0
            self._free_mask = f
        return self._free_mask

    def field(self, holes: set[Cell]) -> _Field:
        """Free-grid distance to the nearest cell of ``holes`` (taxicab
        distance transform; a search around the obstacles)."""
        o = self.occ
        grid = np.ones(o.occ.shape, dtype=np.uint8)
        hx, hy = _xy(holes, o.x0, o.y0)
        grid[hx, hy] = 0
        if not self.obst:
            return _Field(distance_transform_cdt(grid, metric="taxicab"),
                          o.x0, o.y0)
        dist = np.full(grid.shape, -1, dtype=np.int64)
        for (x, y), d in free_field(holes, self.obst, self.box).items():
            dist[x - o.x0, y - o.y0] = d
        return _Field(dist, o.x0, o.y0)

    def struct_grid(self, srcs: list[Cell]) -> np.ndarray:
        """The tiles without the sources, on the mirror's grid."""
        o = self.occ
        g = o.occ.copy()
        for x, y in srcs:
            g[x - o.x0, y - o.y0] = 0
        return g

    def edge(self, struct: np.ndarray, exclude: list[Cell]) -> np.ndarray:
        """1 on the free cells of the box next to ``struct`` by a side,
        except ``exclude``."""
        o = self.occ
        n4 = _dilate(struct, diag=False) & (struct == 0) & self._free()
        for x, y in exclude:
            n4[x - o.x0, y - o.y0] = 0
        return n4

    def on(self, mask: np.ndarray, cells: list[Cell]) -> list[Cell]:
        """The cells of ``cells`` (on the box) where ``mask`` is 1."""
        if not cells:
            return []
        o = self.occ
        cx, cy = _xy(cells, o.x0, o.y0)
        keep = mask[cx, cy].astype(bool)
        return [c for c, k in zip(cells, keep.tolist(), strict=True) if k]

    def cells(self, mask: np.ndarray) -> list[Cell]:
        """Every cell where ``mask`` is 1."""
        o = self.occ
        xs, ys = np.nonzero(mask)
        return list(zip((xs + o.x0).tolist(), (ys + o.y0).tolist(),
                        strict=True))

    def lane(self, struct: np.ndarray, srcs: list[Cell], goal: Cell
             ) -> list[Cell] | None:
        """Shortest path of free cells touching ``struct`` (8-neighbour)
        to ``goal``. When the sources lie in a row (a 4-path ``a, b, c``)
        the worm is already formed: the lane is ``a, b, c`` and a path on
        from a free side of ``c`` (or of ``a``, reversed). Otherwise it
        starts on a free cell within two of a source that touches
        ``struct`` by a side (the sources are dropped onto its first
        cells). A compiled search from the goal back to the nearest
        start cell."""
        o = self.occ
        ok = _dilate(struct, diag=True) & (struct == 0) & self._free()
        for x, y in srcs:
            ok[x - o.x0, y - o.y0] = 0
        W, H = ok.shape
        start = np.zeros(ok.shape, dtype=np.uint8)
        chain = _row(srcs)
        heads: list[tuple[Cell, ...]] = []
        if chain is not None:
            heads = [chain, chain[::-1]]
            for k, ch in enumerate(heads):
                x, y = ch[-1][0] - o.x0, ch[-1][1] - o.y0
                for dx, dy in _N4:
                    if ok[x + dx, y + dy] and not start[x + dx, y + dy]:
                        start[x + dx, y + dy] = k + 1
        else:
            n4 = _dilate(struct, diag=False)
            for sx, sy in srcs:
                for dx, dy in _R2:
                    x, y = sx - o.x0 + dx, sy - o.y0 + dy
                    if 0 <= x < W and 0 <= y < H and ok[x, y] and n4[x, y]:
                        start[x, y] = 1
        gx, gy = goal[0] - o.x0, goal[1] - o.y0
        if not ok[gx, gy]:
            return None
        parent = np.empty(ok.size, dtype=np.int64)
        queue = np.empty(ok.size, dtype=np.int64)
        seen = np.zeros(ok.shape, dtype=np.uint8)
        v = _lane_bfs(ok, start, gx, gy, seen, parent, queue)
        if v < 0:
            return None
        path: list[Cell] = []
        k = int(start[v // H, v % H])
        while True:
            path.append((v // H + o.x0, v % H + o.y0))
            if v == gx * H + gy:
                break
            v = int(parent[v])
        return [*(heads[k - 1] if heads else ()), *path]


class _Field:
    """Distances on the planner's box; ``get`` like a dict's (cells off
    the box or not reached: the default)."""

    def __init__(self, arr: np.ndarray, x0: int, y0: int):
        self.arr, self.x0, self.y0 = arr, x0, y0

    def at(self, cells: np.ndarray) -> np.ndarray:
        """Distances of an ``(m, 2)`` array of cells on the box (0 where
        not reached)."""
        v = self.arr[cells[:, 0] - self.x0, cells[:, 1] - self.y0]
        return np.maximum(v, 0)

    def get(self, c: Cell, default: int = 0) -> int:
        x, y = c[0] - self.x0, c[1] - self.y0
        if 0 <= x < self.arr.shape[0] and 0 <= y < self.arr.shape[1]:
            v = int(self.arr[x, y])
            if v >= 0:
                return v
        return default


def _xy(cells, x0: int, y0: int) -> tuple[np.ndarray, np.ndarray]:
    if not cells:
        e = np.zeros(0, dtype=np.int64)
        return e, e
    a = np.array(list(cells), dtype=np.int64).reshape(-1, 2)
    return a[:, 0] - x0, a[:, 1] - y0


def _dilate(a: np.ndarray, diag: bool) -> np.ndarray:
    """``a`` (0/1) grown by one cell to the 4 (or 8) neighbours."""
    out = a.copy()
    out[1:, :] |= a[:-1, :]
    out[:-1, :] |= a[1:, :]
    out[:, 1:] |= a[:, :-1]
    out[:, :-1] |= a[:, 1:]
    if diag:
        out[1:, 1:] |= a[:-1, :-1]
        out[:-1, :-1] |= a[1:, 1:]
        out[1:, :-1] |= a[:-1, 1:]
        out[:-1, 1:] |= a[1:, :-1]
    return out


@njit(cache=True)
def _lane_bfs(ok, start, gx, gy, seen, parent, queue):
    """BFS over the cells with ``ok`` from (gx, gy) to the first cell
    with ``start``; its index ``x·H + y`` (−1 if none). ``parent[v]`` is
    the next cell towards the goal."""
    W, H = ok.shape
    seen[gx, gy] = 1
    queue[0] = gx * H + gy
    head, tail = 0, 1
    while head < tail:
        v = queue[head]
        head += 1
        x = v // H
        y = v % H
        if start[x, y]:
            return v
        for k in range(4):
            nx = x + _DX[k]
            ny = y + _DY[k]
            if (0 <= nx < W and 0 <= ny < H and ok[nx, ny]
                    and not seen[nx, ny]):
                seen[nx, ny] = 1
                parent[nx * H + ny] = v
                queue[tail] = nx * H + ny
                tail += 1
    return -1


def _row(cells: list[Cell]) -> tuple[Cell, ...] | None:
    """The cells as a 4-path (in some order), or None."""
    for pr in itertools.permutations(cells):
        if all(manhattan(a, b) == 1 for a, b in itertools.pairwise(pr)):
            return pr
    return None


def convoy_pairs(instance: Instance, *, size: int = 3, seed: int = 0,
                 spread: float = 1.5,
                 deadline: float = float("inf"),
                 clock: Callable[[], float] = time.perf_counter,
                 max_convoys: int | None = None
                 ) -> tuple[list[tuple[Cell, Cell]] | None, dict[str, int]]:
    """The pickup/dropoff cells of the convoy plan (module docstring),
    or None (with the reason in the stats under ``"failed"``)."""
    rng = random.Random(seed)
    nrng = np.random.default_rng(seed)
    st = _State(instance)
    target = set(instance.target)
    stats = {"convoys": 0, "hops": 0, "bridge": 0, "direct": 0,
             "partial": 0}
    limit = max_convoys if max_convoys is not None else 20 * instance.n + 100
    tiles = st.tiles
    for _ in range(limit):
        surplus = [c for c in tiles if c not in target]
        if not surplus:
            return st.pairs, stats
        if clock() > deadline:
            stats["failed"] = 1  # time
            return None, stats
        holes = target - tiles
        phi = st.field(holes)
        # 1. sources from the rear (lifted from the live state while
        # the next one is chosen, put back after)
        srcs: list[Cell] = []
        sur = np.array(surplus, dtype=np.int64).reshape(-1, 2)
        ph = phi.at(sur).astype(float)
        taken = np.zeros(len(surplus), dtype=bool)
        for _k in range(size):
            if taken.all():
                break
            key = ph + 0.1 * nrng.random(len(surplus))
            if srcs:
                s0 = srcs[0]
                key -= spread * (np.abs(sur[:, 0] - s0[0])
                                 + np.abs(sur[:, 1] - s0[1]))
            key[taken] = -np.inf
            order = np.argsort(-key, kind="stable")
            # the best 20, all of them for the first source if need be
            found = False
            for i in (order if not srcs else order[:20]).tolist():
                if taken[i]:  # (they sort last: every other one tried)
                    break
                c = surplus[i]
                if st.removable(c):
                    srcs.append(c)
                    taken[i] = found = True
                    st.lift(c)
                    break
            if not found:
                break
        for s in srcs:
            st.put(s)
        if not srcs:
            stats["failed"] = 2  # nothing removable outside T
            return None, stats
        struct = st.struct_grid(srcs)  # the tiles without the sources
        # 2. goal
        s0 = srcs[0]
        edge = st.edge(struct, srcs)  # free cells a drop can attach to
        open_holes = st.on(edge, list(holes))
        bridge = not open_holes
        if open_holes:
            goal = min(open_holes,
                       key=lambda h: (manhattan(h, s0), rng.random()))
        else:
            front_l = st.cells(edge)
            if not front_l:
                stats["failed"] = 3
                return None, stats
            goal = min(front_l, key=lambda c: (
                phi.get(c, _FAR), manhattan(c, s0), rng.random()))
            stats["bridge"] += 1
        # 3. lane and 4. pairs
        ln = st.lane(struct, srcs, goal) if len(srcs) == size else None
        moved = 0
        if ln is not None and len(ln) > size:
            if ln[0] in srcs:  # formed in a row already
                seq = []
            else:
                first = min(itertools.permutations(srcs),
                            key=lambda pr: sum(manhattan(a, b) for a, b in
                                               zip(pr, ln, strict=False)))
                seq = list(zip(first, ln[:size], strict=True))
            seq += [(ln[a], ln[a + size]) for a in range(len(ln) - size)]
            if bridge:  # the worm goes on past the tip: the bridge grows
                # in length, not in width
                ahead = [goal]
                for _k in range(size - 1):
                    c = ahead[-1]
                    nxt = [n for n in ((c[0] + dx, c[1] + dy)
                                       for dx, dy in _N4)
                           if n not in tiles and n not in ln
                           and st.inside(n) and n not in ahead]
                    if not nxt:
                        break
                    ahead.append(min(nxt, key=lambda n: phi.get(n, _FAR)))
                seq += [(ln[len(ln) - size + k], c)
                        for k, c in enumerate(ahead[1:])]
            moved = st.prefix(seq)
            if moved == len(seq):
                stats["convoys"] += 1
                stats["hops"] += len(ln) - size
                if not bridge:
                    for w in ln[len(ln) - size:-1]:  # rear worm tiles
                        _settle(st, target, w, goal)
            elif moved:
                stats["partial"] += 1
        if not moved:
            stats["direct"] += 1
            if st.prefix([(s0, goal)]) == 0:
                stats["failed"] = 4
                return None, stats
            if not bridge:
                for s in srcs[1:]:
                    _settle(st, target, s, goal)
    stats["failed"] = 5  # too many convoys
    return None, stats


def _settle(st: _State, target: set[Cell], w: Cell, near: Cell) -> None:
    """Carry tile ``w`` onto the empty target cell nearest ``near`` that
    stays attached, when ``w`` can be lifted."""
    tiles = st.tiles
    if w not in tiles or w in target or not st.removable(w):
        return
    tiles.discard(w)
    cand = [h for h in target - tiles if st.attached(tiles, h)]
    tiles.add(w)
    if cand:
        q = min(cand, key=lambda h: (manhattan(h, near), manhattan(h, w)))
        st.prefix([(w, q)])


def convoy(instance: Instance, *, cost: CostModel | None = None,
           time_limit: float | None = None, seed: int = 0, size: int = 3,
           restarts: int = 1, spread: float = 1.5) -> Result:
    """Convoy planner (module docstring): the cheapest of ``restarts``
    seeded plans (seeds ``seed, seed + 1, …``) within ``time_limit``.

    Returns ``feasible`` with the schedule, or ``failed``/``timeout``
    with the reason in ``meta``."""
    cost = cost or CostModel.unit()
    t0 = time.perf_counter()
    deadline = t0 + (float("inf") if time_limit is None else time_limit)
    best: Schedule | None = None
    best_c = float("inf")
    meta: dict = {"runs": []}
    for k in range(max(1, restarts)):
        if k and time.perf_counter() > deadline:
            break
        pairs, stats = convoy_pairs(instance, size=size, seed=seed + k,
                                    spread=spread, deadline=deadline)
        meta["runs"].append(stats)
        if pairs is None:
            continue
        wp = plan(instance.start, instance.robot, pairs,
                  w_empty=cost.move_empty, w_loaded=cost.move_loaded,
                  obstacles=instance.obstacles)
        if wp is None:
            stats["failed"] = 6  # no walk
            continue
        c = wp.walk_cost + (cost.pickup + cost.dropoff) * len(pairs)
        if c < best_c:
            best, best_c = Schedule(instance.robot, tuple(wp.ops())), c
    params = {"size": size, "restarts": restarts, "seed": seed,
              "time_limit": time_limit}
    if best is None:
        timed_out = any(r.get("failed") == 1 for r in meta["runs"])
        meta["reason"] = ("time limit reached before a plan was complete"
                          if timed_out else "no convoy plan found "
                          f"(codes {[r.get('failed') for r in meta['runs']]})")
        return Result("convoy", instance.name,
                      Status.TIMEOUT if timed_out else Status.FAILED,
                      params=params, meta=meta)
    return Result("convoy", instance.name, Status.FEASIBLE, best,
                  params=params, meta=meta)


__all__ = ["convoy", "convoy_pairs"]
