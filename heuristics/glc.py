"""GLC (Grow Largest Component), after Garcia et al. (IROS 2022) as
described in the seed's Simulations section; ALGORITHMS.md §3.2.

Bridge phase (while ``C ∩ T = ∅``): take the tile ``s*`` nearest to ``T``
and the cell ``p`` next to it one step nearer; move the removable tile
``t ≠ s*`` nearest to ``p`` there, so the gap shrinks by exactly one.
Growth phase: ``K`` = largest component of ``G[C ∩ T]``, ``N`` = empty
target cells next to ``K``, ``L`` = removable tiles outside ``K``; move the
pair ``(t, g) ∈ L × N`` of smallest Manhattan distance.

Choices (ALGORITHMS.md §9, question 5)
---------------------------------------
- *Distance.* "Closest" is the Manhattan distance ``d``; among the pairs
  of minimal ``d`` (at most ``carry_candidates = 10`` of them, taken in
  ``(y, x)`` order of ``g`` then ``t``) the smallest *carry cost* wins:
  the walking distance in ``C∖{t}`` from ``N(t)`` to ``N(g)``. Remaining
  ties: smallest ``(y, x)`` of ``g``, then of ``t``. The robot's position
  is not part of the choice (the seed's rule is tile-based).
- *Gap.* The bridge phase measures the gap with the BFS distance to ``T``
  over the free grid (with no obstacles this is the Manhattan distance to
  ``T``): ``s*`` minimises (distance, ``(y, x)``), ``p`` is the neighbour
  of ``s*`` one step nearer with smallest ``(y, x)``, and ``t`` minimises
  (``d(t, p)``, carry cost, ``(y, x)``).
- *Largest component ties*: nearest to the robot (walking distance in
  ``C``), then smallest ``(y, x)`` cell. After the first growth step the
  largest component is unique and only grows, so ``K`` and ``N`` are
  maintained incrementally.

Guarantees [P] (ALGORITHMS.md §3.2): every instance with ``n ≥ 2`` and no
obstacles is solved, in at most ``d₀ + n − 1`` transfers when ``S`` and
``T`` are disjoint at gap ``d₀`` (``d₀`` bridge transfers, the last of
which creates the first overlap) and ``n − |K₀|`` otherwise. With
obstacles the same argument holds (drops go only to cells of the
free-grid BFS field or to ``T``, never to obstacles) whenever ``T`` is
reachable from ``S`` in the free grid; otherwise no schedule
exists (the tiles always lie in one free component) and the result is
``infeasible``.

Cost per transfer: one compiled articulation pass over an occupancy
mirror of the tiles (:meth:`heuristics.grid_kernels.Occupancy.cut_mask`;
``removal="tarjan"`` uses an interpreted Tarjan pass and yields the same
schedule), the distances from ``C∖K`` to ``N`` kept as lower bounds that
are made exact only where they reach the minimum, compiled carry-cost
and walk searches. The bridge phase (``d₀`` transfers) uses one Tarjan
pass per transfer.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np
from scipy.spatial import cKDTree

from heuristics.builder import Builder, PlanError, bfs_distances
from heuristics.grid_kernels import Occupancy
from heuristics.local import (
    CellArray,
    RemovableOracle,
    cut_tiles,
    field_box,
    free_field,
    schedule_stats,
    transfer,
    yx,
)
from instances.config import components
from instances.cost import CostModel
from instances.geometry import Cell, neighbours
from instances.instance import Instance
from instances.result import Result, Status

_BROADCAST_MAX = 40_000  # |L|·|N| up to which plain numpy beats a KD-tree


class Stuck(RuntimeError):
    """The planner cannot continue; ``reason`` is a short code."""

    def __init__(self, reason: str, detail: str = ""):
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason
        self.detail = detail


class TimeUp(RuntimeError):
    """The deadline passed."""


def removable(tiles: set[Cell]) -> set[Cell]:
    """Non-cut tiles of a connected configuration with ≥ 2 tiles."""
    if len(tiles) <= 1:
        return set()
    return tiles - cut_tiles(tiles)


def _pairs_min_d(ls: list[Cell], gs: list[Cell]) -> list[tuple[Cell, Cell]]:
    """All pairs of ``ls × gs`` at the minimal Manhattan distance."""
    la = np.asarray(ls, dtype=np.int64)
    ga = np.asarray(gs, dtype=np.int64)
    if len(ls) * len(gs) <= _BROADCAST_MAX:
        d = np.abs(la[:, None, :] - ga[None, :, :]).sum(axis=2)
        dmin = d.min()
        ii, jj = np.nonzero(d == dmin)
        return [(ls[i], gs[j]) for i, j in zip(ii.tolist(), jj.tolist(),
                                                strict=True)]
    tree = cKDTree(ga)
    dd, _ = tree.query(la, k=1, p=1)
    dmin = dd.min()
    out = []
    for i in np.nonzero(dd == dmin)[0].tolist():
        for j in tree.query_ball_point(la[i], dmin + 0.5, p=1):
            out.append((ls[i], gs[j]))
    return out


def _nearest_dist(ra: np.ndarray, ga: np.ndarray) -> np.ndarray:
    """Manhattan distance from each row of ``ra`` to the nearest of
    ``ga`` (numpy broadcast when small, a KD-tree otherwise)."""
    if len(ra) * len(ga) <= _BROADCAST_MAX:
        return np.abs(ra[:, None, :] - ga[None, :, :]).sum(axis=2).min(
            axis=1)
    d, _ = cKDTree(ga).query(ra, k=1, p=1)
    return d


class GLCPlanner:
    """GLC as a stepper over a :class:`Builder` (used by MWPMexpand's
    fallback and by RRT*'s steering).

    Parameters
    ----------
    b : Builder
        Current state; its tiles must be connected and it must not carry.
    target : frozenset of cells
        Connected, ``|target| = |b.tiles|``.
    obstacles : cells no tile may occupy.
    carry_candidates : int
        How many minimal-distance pairs get the carry-cost tie-break.
    removal : {"oracle", "tarjan"}
        How removability is decided (same answers, hence the same
        schedule): one compiled articulation pass on the planner's
        occupancy mirror per transfer (``"oracle"``), or one interpreted
        Tarjan pass. The planner must own ``b`` while it runs (its
        mirror tracks every pickup and drop).
    """

    def __init__(self, b: Builder, target: frozenset[Cell],
                 obstacles: frozenset[Cell] = frozenset(),
                 carry_candidates: int = 10, removal: str = "oracle"):
        if b.carrying is not None:
            raise ValueError("GLC starts from a state without a load")
        if len(target) != len(b.tiles):
            raise ValueError("target size differs from the tile count")
        self.b = b
        self.target = frozenset(target)
        self.obstacles = frozenset(obstacles)
        self.kc = max(1, carry_candidates)
        self.transfers = 0
        self.bridge_transfers = 0
        self._field: dict[Cell, int] | None = None
        self.K: set[Cell] | None = None
        self.N: set[Cell] = set()
        self.rest: CellArray | None = None
        if removal not in ("oracle", "tarjan"):
            raise ValueError("removal must be 'oracle' or 'tarjan'")
        self.occ = Occupancy(b.tiles)  # compiled walks, carry costs, cuts
        self.oracle = (RemovableOracle(b.tiles, occ=self.occ)
                       if removal == "oracle" else None)

    # ------------------------------------------------------------ state
    def done(self) -> bool:
        b = self.b
        if self.K is not None:
            return len(self.K) == len(self.target)
        return b.tiles == self.target

    def _start_growth(self) -> None:
        b = self.b
        comps = components(b.tiles & self.target)
        best = comps[0]
        ties = [k for k in comps if len(k) == len(best)]
        if len(ties) > 1:
            dist = bfs_distances(b.robot, b.tiles)
            best = min(ties, key=lambda k: (
                min(dist.get(c, 1 << 60) for c in k),
                min(yx(c) for c in k)))
        self.K = set(best)
        self.N = {nb for c in self.K for nb in neighbours(c)
                  if nb in self.target and nb not in b.tiles}
        self.rest = CellArray(sorted(b.tiles - self.K, key=yx),
                              len(b.tiles))
        # dd[i]: Manhattan distance from rest's i-th cell to the nearest
        # cell of N — exact where stale[i] is False, else a lower bound
        # (N lost that tile's nearest cell), made exact when needed.
        self.dd = np.full(len(self.rest.arr), np.inf)
        self.stale = np.zeros(len(self.rest.arr), dtype=bool)
        if len(self.rest) and self.N:
            self.dd[:len(self.rest)] = _nearest_dist(
                self.rest.view(), np.asarray(sorted(self.N), dtype=np.int64))

    # ------------------------------------------------------------ steps
    def step(self) -> bool:
        """Do one transfer; False when ``C = T`` already."""
        if self.done():
            return False
        b = self.b
        if self.K is None:
            if b.tiles.isdisjoint(self.target):
                self._bridge_step()
                return True
            self._start_growth()
            if self.done():
                return False
        self._growth_step()
        return True

    def run(self, deadline: float | None = None) -> None:
        while self.step():
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeUp

    def _choose(self, pairs: list[tuple[Cell, Cell]]) -> tuple[Cell, Cell]:
        """Apply the carry-cost tie-break to minimal-distance pairs."""
        pairs.sort(key=lambda tg: (yx(tg[1]), yx(tg[0])))
        pairs = pairs[:self.kc]
        if len(pairs) == 1:
            return pairs[0]
        best_cc: int | None = None
        best = pairs[0]
        for t, g in pairs:
            limit = None if best_cc is None else best_cc - 1
            cc = self.occ.carry_len(t, g, limit)
            if cc is not None and (best_cc is None or cc < best_cc):
                best_cc, best = cc, (t, g)
        return best

    def _bridge_step(self) -> None:
        b = self.b
        if self._field is None:
            box = field_box(b.tiles, self.target, self.obstacles)
            self._field = free_field(self.target, self.obstacles, box)
        f = self._field
        big = 1 << 60
        s_star = min(b.tiles, key=lambda c: (f.get(c, big), c[1], c[0]))
        ds = f.get(s_star, big)
        if ds >= big:
            raise Stuck("target_unreachable",
                        "the target lies in another free component")
        ps = [nb for nb in neighbours(s_star) if f.get(nb, big) == ds - 1]
        p = min(ps, key=yx)
        rem = removable(b.tiles)
        rem.discard(s_star)
        if not rem:
            raise Stuck("no_removable_tile", "no removable tile besides s*")
        pairs = _pairs_min_d(sorted(rem, key=yx), [p])
        t, _ = self._choose(pairs)
        self._transfer(t, p)
        self.transfers += 1
        self.bridge_transfers += 1

    def _growth_step(self) -> None:
        b = self.b
        K = self.K
        assert K is not None and self.rest is not None
        if not self.N:
            raise Stuck("no_target_cell", "no empty target cell next to K")
        rest = self.rest
        if not len(rest):
            raise Stuck("no_removable_tile", "every tile is in K")
        gs = sorted(self.N, key=yx)
        ga = np.asarray(gs, dtype=np.int64)
        ra = rest.view()
        ts, level = self._removable_nearest(ra, ga)
        if not ts:
            raise Stuck("no_removable_tile", "every tile outside K is cut")
        # The pairs at distance `level` in (y, x) order of g, then t; only
        # the first carry_candidates of them are looked at.
        ts.sort(key=yx)
        ta = np.asarray(ts, dtype=np.int64)
        hit = np.abs(ga[:, None, :] - ta[None, :, :]).sum(axis=2) == level
        jj, ii = np.nonzero(hit)
        pairs = [(ts[i], gs[j]) for j, i in
                 zip(jj[:self.kc].tolist(), ii[:self.kc].tolist(),
                     strict=True)]
        t, g = self._choose(pairs)
        self._transfer(t, g)
        self._rest_remove(t)
        self.transfers += 1
        # K grows by g and every overlap component that g now touches.
        target = self.target
        tiles = b.tiles
        N = self.N
        K.add(g)
        N.discard(g)
        added = []
        queue = deque([g])
        while queue:
            c = queue.popleft()
            for nb in neighbours(c):
                if nb in target:
                    if nb in tiles:
                        if nb not in K:
                            K.add(nb)
                            self._rest_remove(nb)
                            queue.append(nb)
                    elif nb not in N:
                        N.add(nb)
                        added.append(nb)
        self._update_dd(g, added)

    def _rest_remove(self, c: Cell) -> None:
        rest = self.rest
        i, last = rest.pos[c], rest.size - 1
        self.dd[i] = self.dd[last]
        self.stale[i] = self.stale[last]
        rest.remove(c)

    def _update_dd(self, gone: Cell, added: list[Cell]) -> None:
        """Keep ``dd`` valid after N lost ``gone`` and gained ``added``:
        a distance can grow only where ``gone`` was a nearest cell (those
        become stale lower bounds), and shrinks to the new cells."""
        m = len(self.rest)
        if not m:
            return
        ra = self.rest.view()
        d = self.dd[:m]
        self.stale[:m] |= d == np.abs(ra - np.asarray(gone)).sum(axis=1)
        for c in added:
            np.minimum(d, np.abs(ra - np.asarray(c)).sum(axis=1), out=d)

    def _removable_nearest(self, ra: np.ndarray, ga: np.ndarray
                           ) -> tuple[list[Cell], float | None]:
        """The removable tiles of ``ra`` (= C∖K) nearest to ``ga`` (= N)
        and their distance. Removability: one compiled articulation pass
        (the oracle), or one Tarjan pass (``removal="tarjan"``); the
        distances: ``dd``, whose stale lower bounds are made exact only
        for the tiles that reach the minimum (exactly the minimum of the
        exact distances, as every bound is at most its distance)."""
        m = len(ra)
        if self.oracle is not None:
            occ = self.occ
            self.oracle.stats["tarjan"] += 1
            cut = occ.cut_mask()
            rem = cut[ra[:, 0] - occ.x0, ra[:, 1] - occ.y0] == 0
        else:
            ok = removable(self.b.tiles)
            rem = np.fromiter((c in ok for c in map(tuple, ra.tolist())),
                              dtype=bool, count=m)
        idx = np.nonzero(rem)[0]
        if not idx.size:
            return [], None
        dd, stale = self.dd, self.stale
        while True:
            dr = dd[idx]
            level = dr.min()
            at = idx[dr == level]
            st = at[stale[at]]
            if not st.size:
                break
            dd[st] = _nearest_dist(ra[st], ga)
            stale[st] = False
        ts = [(int(x), int(y)) for x, y in ra[at].tolist()]
        return ts, level

    def _transfer(self, t: Cell, g: Cell) -> None:
        transfer(self.b, t, g, self.oracle, self.occ)


def glc(instance: Instance, *, cost: CostModel,
        time_limit: float | None = None, seed: int = 0,
        carry_candidates: int = 10, removal: str = "oracle") -> Result:
    """Grow Largest Component (deterministic; ``seed`` is unused).

    Parameters
    ----------
    instance : Instance
    cost : CostModel
        Only reported; GLC's choices are tile-distance based.
    time_limit : float, optional
        Seconds; on expiry the status is ``timeout`` without a schedule.
    carry_candidates : int
        Minimal-distance pairs that get the carry-cost tie-break.
    removal : {"oracle", "tarjan"}
        Removability test (identical schedules; the oracle is faster).

    Returns
    -------
    Result
        ``feasible`` with a schedule; ``infeasible`` when obstacles cut
        ``T`` off from ``S``; ``failed``/``timeout`` otherwise (never an
        invalid schedule).
    """
    params = {"carry_candidates": carry_candidates, "removal": removal}
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    b = Builder(instance.start, instance.robot, instance.obstacles)
    planner = GLCPlanner(b, instance.target, instance.obstacles,
                         carry_candidates, removal)
    meta: dict = {}
    try:
        planner.run(deadline)
    except TimeUp:
        return Result("glc", instance.name, Status.TIMEOUT, None,
                      params=params,
                      meta={"reason": "time_limit",
                            "transfers_before_timeout": planner.transfers})
    except Stuck as e:
        status = (Status.INFEASIBLE if e.reason == "target_unreachable"
                  else Status.FAILED)
        return Result("glc", instance.name, status, None, params=params,
                      meta={"reason": e.reason, "detail": e.detail,
                            "transfers_before_failure": planner.transfers})
    except PlanError as e:
        return Result("glc", instance.name, Status.FAILED, None,
                      params=params,
                      meta={"reason": "plan_error", "detail": str(e)})
    sched = b.schedule()
    meta.update(schedule_stats(sched.operations))
    meta["transfers"] = planner.transfers
    meta["bridge_transfers"] = planner.bridge_transfers
    if planner.oracle is not None:
        meta["removal_queries"] = dict(planner.oracle.stats)
    return Result("glc", instance.name, Status.FEASIBLE, sched,
                  params=params, meta=meta)
