"""MWPMexpand, after Garcia et al. (IROS 2022) as described in the seed's
Simulations section; ALGORITHMS.md §3.3.

Each round matches the current tiles ``C`` to ``T`` by a minimum-weight
perfect matching ``π`` (weights: BFS distance in the free grid, which is
the Manhattan distance without obstacles), takes the removable tile ``ℓ``
with the longest matched distance and moves it to the empty cell ``q``
next to ``C∖{ℓ}`` nearest to ``π(ℓ)``. The planner is incomplete; it
reports ``failed`` with a reason instead of an invalid schedule.

Choices (ALGORITHMS.md §9, question 6)
---------------------------------------
- *Matching.* Tiles of ``C ∩ T`` are matched to themselves and only
  ``Out = C∖T`` is matched to ``In = T∖C``. For a metric this loses
  nothing [P]: if ``s ∈ C∩T`` is matched to ``t' ≠ s`` while ``s' → s``,
  then ``s' → t', s → s`` costs no more (triangle inequality), so some
  minimum matching fixes ``C ∩ T``. The matching is re-optimised after
  every transfer (default) by one shortest augmenting path
  (:class:`heuristics.local.IncrementalAssignment`); any minimum matching
  is a valid ``π``, so this differs from a fresh SciPy solve only in ties.
  Without obstacles and above ``sparse_above`` tiles to match, the
  matching is :class:`heuristics.l1match.L1Assignment` instead (a grid
  min-cost flow, then the same augmenting paths without a k×k matrix).
- *Order.* Removable tiles by (−matched distance, ``(y, x)``). ``literal``
  tries only the first; ``scan`` tries them all in order.
- *Target cell.* ``q`` minimises (distance to ``π(ℓ)``, carry cost,
  ``(y, x)``) over empty non-obstacle cells adjacent to ``C∖{ℓ}``; carry
  cost (walking distance in ``C∖{ℓ}`` from ``N(ℓ)`` to ``N(q)``) is
  evaluated for the ``carry_candidates`` nearest cells only.
- *Progress guard.* A transfer is made only if ``q`` is strictly nearer to
  ``π(ℓ)`` than ``ℓ``. Then the matching cost ``M(C)`` strictly decreases
  [P] (the old matching with ``ℓ`` replaced by ``q`` is cheaper, and when
  ``q ∈ T`` the tile matched to ``q`` takes over ``π(ℓ)`` at no extra cost
  by the triangle inequality), so configurations never repeat and there
  are at most ``M(S)`` transfers. The ``cycle`` check (64-bit Zobrist
  hashes of visited configurations) is kept as a guard and never fires;
  ``max_transfers`` (default ``M(S)``) gives ``iteration_limit``.

Removability comes from :class:`heuristics.local.RemovableOracle`
(``removal="tarjan"``: one articulation pass per transfer, same result);
in ``literal`` mode with the oracle, from
:meth:`heuristics.grid_kernels.Occupancy.first_removable` (the ring test
of the first row in order, else one compiled articulation pass; the same
row).

Failure reasons: ``no_movable_tile`` (every removable tile is on its
matched goal, e.g. the cup–cap fixture), ``no_progress`` (no candidate
moves strictly nearer), ``cycle``, ``iteration_limit``. With
``fallback="glc"`` a stuck run is finished by GLC from the current state
and ``meta["fallback"] = "glc"``.
"""

from __future__ import annotations

import time

import numpy as np

from heuristics.builder import Builder, PlanError
from heuristics.glc import GLCPlanner, Stuck, TimeUp, removable
from heuristics.grid_kernels import Occupancy
from heuristics.l1match import L1Assignment
from heuristics.local import (
    CellArray,
    IncrementalAssignment,
    RemovableOracle,
    Zobrist,
    field_box,
    free_field,
    schedule_stats,
    transfer,
    yx,
)
from instances.cost import CostModel
from instances.geometry import Cell, neighbours
from instances.instance import Instance
from instances.jit import njit
from instances.result import Result, Status

REASONS = ("no_movable_tile", "no_progress", "cycle", "iteration_limit",
           "matching_too_large")


class _Metric:
    """Free-grid distances to the target cells: Manhattan without
    obstacles, BFS fields (one per target cell) with obstacles."""

    def __init__(self, targets: list[Cell], obstacles: frozenset[Cell],
                 box: tuple[int, int, int, int]):
        self.targets = targets
        self.ta = np.asarray(targets, dtype=np.int64).reshape(-1, 2)
        self.fields: list[dict[Cell, int]] | None = None
        if obstacles:
            self.fields = [free_field([t], obstacles, box) for t in targets]

    def row(self, c: Cell) -> np.ndarray:
        """Distances from ``c`` to every target cell (inf: unreachable)."""
        if self.fields is None:
            return np.abs(self.ta - np.asarray(c)).sum(axis=1).astype(float)
        return np.array([f.get(c, np.inf) for f in self.fields])

    def to(self, j: int, cells: np.ndarray) -> np.ndarray:
        """Distances from each of ``cells`` (an ``(m, 2)`` array) to
        target cell ``j``."""
        if self.fields is None:
            return np.abs(cells - self.ta[j]).sum(axis=1).astype(float)
        f = self.fields[j]
        return np.array([f.get((x, y), np.inf) for x, y in cells.tolist()])


@njit(cache=True)
def _nearest_cells(qa: np.ndarray, cnt: np.ndarray, ex: int, ey: int,
                   tx: int, ty: int, w: float, kc: int) -> np.ndarray:
    """MWPMexpand's candidate scan without obstacles, compiled: among the
    border cells ``qa`` (``cnt``: their numbers of tile neighbours) other
    than ℓ = (ex, ey) with a tile neighbour besides ℓ, those at the least
    L1 distance to (tx, ty), in ``(y, x)`` order, at most ``kc`` of
    them; none unless that distance is below ``w``."""
    n = qa.shape[0]
    dmin = -1
    m = 0
    for i in range(n):
        x = qa[i, 0]
        y = qa[i, 1]
        dl = abs(x - ex) + abs(y - ey)
        if dl == 0 or (dl == 1 and cnt[i] == 1):
            continue
        d = abs(x - tx) + abs(y - ty)
        if dmin < 0 or d < dmin:
            dmin = d
            m = 1
        elif d == dmin:
            m += 1
    if dmin < 0 or not dmin < w:
        return np.empty((0, 2), dtype=np.int64)
    sel = np.empty((m, 2), dtype=np.int64)
    m = 0
    for i in range(n):
        x = qa[i, 0]
        y = qa[i, 1]
        dl = abs(x - ex) + abs(y - ey)
        if dl == 0 or (dl == 1 and cnt[i] == 1):
            continue
        if abs(x - tx) + abs(y - ty) == dmin:
            # insertion by (y, x): ties are few
            j = m
            while j > 0 and (sel[j - 1, 1] > y or (sel[j - 1, 1] == y
                                                   and sel[j - 1, 0] > x)):
                sel[j, 0] = sel[j - 1, 0]
                sel[j, 1] = sel[j - 1, 1]
                j -= 1
            sel[j, 0] = x
            sel[j, 1] = y
            m += 1
    return sel[:min(m, kc)]


class _Border(CellArray):
    """Empty cells next to the tiles with their numbers of tile
    neighbours, kept as arrays (``view()``, ``cnt``) for vectorised
    scans."""

    def __init__(self) -> None:
        super().__init__((), 64)
        self.cnt = np.zeros(len(self.arr), dtype=np.int64)

    def inc(self, c: Cell) -> None:
        i = self.pos.get(c)
        if i is None:
            self.set(c, 1)
        else:
            self.cnt[i] += 1

    def set(self, c: Cell, k: int) -> None:
        if c not in self.pos:
            self.add(c)
            if len(self.cnt) < len(self.arr):
                self.cnt = np.concatenate(
                    [self.cnt, np.zeros(len(self.arr) - len(self.cnt),
                                        dtype=np.int64)])
        self.cnt[self.pos[c]] = k

    def dec(self, c: Cell) -> None:
        i = self.pos[c]
        self.cnt[i] -= 1
        if self.cnt[i] == 0:
            self.discard(c)

    def discard(self, c: Cell) -> None:
        i = self.pos.get(c)
        if i is None:
            return
        self.cnt[i] = self.cnt[self.size - 1]
        self.remove(c)


def mwpm(instance: Instance, *, cost: CostModel,
         time_limit: float | None = None, seed: int = 0,
         mode: str = "literal", fallback: str | None = None,
         max_transfers: int | None = None,
         carry_candidates: int = 10, removal: str = "oracle",
         max_matching: int = 12_000, sparse_above: int = 5000,
         l1_flow: str = "dinic") -> Result:
    """MWPMexpand (deterministic; ``seed`` is unused).

    Parameters
    ----------
    instance : Instance
    cost : CostModel
        Only reported.
    time_limit : float, optional
        Seconds; on expiry the status is ``timeout`` without a schedule.
    mode : {"literal", "scan"}
        Try only the farthest removable tile, or all in order.
    fallback : {None, "glc"}
        Finish a stuck run with GLC from the current state.
    max_transfers : int, optional
        Iteration limit; default the initial matching cost ``M(S)``, which
        the progress guard can never exceed.
    carry_candidates : int
        Nearest cells ``q`` that get the carry-cost tie-break.
    removal : {"oracle", "tarjan"}
        Removability test (identical schedules; the oracle is faster).
    max_matching : int
        Largest ``|C∖T|`` matched by the dense k×k matrix (about 6·k²·8
        bytes at its peak while the duals are set up, 4.8 GB at
        k = 10,000): larger inputs that need it (with obstacles) fail at
        once with reason ``matching_too_large`` instead of exhausting
        memory.
    sparse_above : int
        Without obstacles and with more than this many tiles to match,
        the matching is :class:`heuristics.l1match.L1Assignment` (an
        exact min-cost flow on the grid for the initial matching, its
        optimality certified by duals, then the same augmenting paths
        with costs computed from coordinates: O(k) memory). Its matching
        costs are those of the dense path; where several minimum
        matchings exist it may choose another one, so schedules above the
        threshold can differ from the dense path's. ``meta["matching"]``
        says which was used.
    l1_flow : {"dinic", "dfs"}
        The initial flow of that matching
        (:class:`heuristics.l1match.L1Assignment`'s ``flow``): both exact
        and certified; ``"dfs"`` took 11.5 s instead of 19.2 s on the
        n = 10⁴ Snakey grid and 5.5 s instead of 3.2 s on Boxy's, and may
        pick another minimum matching (other transfers).

    Returns
    -------
    Result
        ``feasible`` with a schedule, or ``failed`` with ``meta["reason"]``
        in :data:`REASONS`, ``transfers_before_failure`` and
        ``tiles_placed``; ``infeasible`` when obstacles cut ``T`` off.
    """
    if mode not in ("literal", "scan"):
        raise ValueError("mode must be 'literal' or 'scan'")
    if removal not in ("oracle", "tarjan"):
        raise ValueError("removal must be 'oracle' or 'tarjan'")
    if fallback not in (None, "glc"):
        raise ValueError("fallback must be None or 'glc'")
    if l1_flow not in ("dinic", "dfs"):
        raise ValueError("l1_flow must be 'dinic' or 'dfs'")
    params = {"mode": mode, "fallback": fallback,
              "max_transfers": max_transfers,
              "carry_candidates": carry_candidates, "removal": removal,
              "max_matching": max_matching, "sparse_above": sparse_above,
              "l1_flow": l1_flow}
    name = instance.name
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    target = instance.target
    obstacles = instance.obstacles
    b = Builder(instance.start, instance.robot, obstacles)

    out_cells = sorted(b.tiles - target, key=yx)
    in_cells = sorted(target - b.tiles, key=yx)
    use_l1 = not obstacles and len(out_cells) > sparse_above
    if not use_l1 and len(out_cells) > max_matching:
        return Result("mwpm", name, Status.FAILED, None, params=params,
                      meta={"reason": "matching_too_large",
                            "detail": f"{len(out_cells)} tiles to match > "
                                      f"max_matching = {max_matching}"})
    box = field_box(instance.start, target, obstacles)
    metric = _Metric(in_cells, obstacles, box)
    match: IncrementalAssignment | L1Assignment
    if use_l1:
        match = L1Assignment(np.asarray(out_cells, dtype=np.int64),
                             np.asarray(in_cells, dtype=np.int64),
                             flow=l1_flow)
    else:
        cmat = (np.array([metric.row(c) for c in out_cells])
                if out_cells else np.zeros((0, 0)))
        if obstacles and cmat.size and not np.isfinite(cmat).all():
            return Result("mwpm", name, Status.INFEASIBLE, None,
                          params=params,
                          meta={"reason": "target_unreachable"})
        match = IncrementalAssignment(cmat)
    m0 = match.total()
    limit = int(m0) if max_transfers is None else max_transfers
    row_of: dict[Cell, int] = {c: i for i, c in enumerate(out_cells)}
    row_cell = np.asarray(out_cells, dtype=np.int64).reshape(-1, 2)
    # compiled carry costs, walks and cut tiles, over S ∪ T's box (the
    # box would otherwise grow by doubling margins as tiles reach T)
    occ = Occupancy(b.tiles, box=box)
    oracle = (RemovableOracle(b.tiles, occ=occ) if removal == "oracle"
              else None)
    col_of: dict[Cell, int] = {c: j for j, c in enumerate(in_cells)}

    # Empty cells next to C, with their number of tile neighbours.
    border = _Border()
    for c in b.tiles:
        for nb in neighbours(c):
            if nb not in b.tiles and nb not in obstacles:
                border.inc(nb)
    h = Zobrist.of(b.tiles)
    seen = {h}
    transfers = 0
    reason: str | None = None
    kc = max(1, carry_candidates)

    def candidate_cells(ell: Cell) -> np.ndarray:
        """Border cells other than ℓ with a tile neighbour besides ℓ."""
        qa = border.view()
        k = border.cnt[:len(qa)]
        dl = np.abs(qa - np.asarray(ell)).sum(axis=1)
        # dl == 0: ℓ itself; k == 1 next to ℓ: its only tile neighbour is ℓ
        return qa[(dl > 0) & ~((k == 1) & (dl == 1))]

    def try_move(ell: Cell) -> tuple[Cell, int] | None:
        """Best cell for ``ℓ`` if it is strictly nearer to π(ℓ)."""
        i = row_of[ell]
        j = match.partner(i)
        w = match.weight(i)
        if metric.fields is None:  # L1: one compiled scan
            qa = border.view()
            sel = _nearest_cells(qa, border.cnt[:len(qa)], ell[0], ell[1],
                                 int(metric.ta[j, 0]), int(metric.ta[j, 1]),
                                 w, kc)
            if not len(sel):
                return None
            best = [(int(x), int(y)) for x, y in sel.tolist()]
        else:
            qa = candidate_cells(ell)
            if not len(qa):
                return None
            d = metric.to(j, qa)
            dmin = d.min()
            if not dmin < w:
                return None
            cells = [(int(x), int(y)) for x, y in qa[d == dmin].tolist()]
            best = sorted(cells, key=yx)[:kc]
        if len(best) == 1:
            return best[0], j
        best_cc: int | None = None
        pick = best[0]
        for q in best:
            lim = None if best_cc is None else best_cc - 1
            cc = occ.carry_len(ell, q, lim)
            if cc is not None and (best_cc is None or cc < best_cc):
                best_cc, pick = cc, q
        return pick, j

    try:
        while row_of:
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeUp
            if transfers >= limit:
                reason = "iteration_limit"
                break
            if use_l1:
                rows, w = match.live_weights()
            else:
                rows = np.nonzero(match.row_alive)[0]
                w = match.weights(rows)
            rc = row_cell[rows]
            if oracle is not None and mode == "literal":
                # the first removable row of the (−w, y, x) order: ring
                # tests down that order, then one compiled articulation
                # pass if they do not decide (the same row either way)
                first = occ.first_removable(rc, w)
                order = np.arange(0) if first < 0 else np.array([first])

                def is_rem(_c: Cell) -> bool:
                    return True
            elif oracle is not None:
                # one compiled articulation pass, every row at once
                oracle.new_step()
                oracle.stats["tarjan"] += 1
                cut = occ.cut_mask()
                ok = np.nonzero(cut[rc[:, 0] - occ.x0,
                                    rc[:, 1] - occ.y0] == 0)[0]
                order = ok[np.lexsort((rc[ok, 0], rc[ok, 1], -w[ok]))]

                def is_rem(_c: Cell) -> bool:
                    return True
            else:
                order = np.lexsort((rc[:, 0], rc[:, 1], -w))
                is_rem = removable(b.tiles).__contains__
            any_removable = False
            chosen = None
            looped = False
            for idx in order.tolist():
                ell = (int(rc[idx, 0]), int(rc[idx, 1]))
                if not is_rem(ell):
                    continue
                any_removable = True
                mv = try_move(ell)
                if mv is not None:
                    q, _j = mv
                    hq = h ^ Zobrist.key(ell) ^ Zobrist.key(q)
                    if hq not in seen:
                        chosen = (ell, q, hq)
                        break
                    looped = True
                if mode == "literal":
                    break
            if not any_removable:
                reason = "no_movable_tile"
                break
            if chosen is None:
                reason = "cycle" if looped else "no_progress"
                break
            ell, q, h = chosen
            transfer(b, ell, q, oracle, occ)
            transfers += 1
            seen.add(h)
            # Update the border counts (ℓ left, q arrived).
            for nb in neighbours(ell):
                if nb in border:
                    border.dec(nb)
            border.discard(q)
            for nb in neighbours(q):
                if (nb != ell and nb not in b.tiles
                        and nb not in obstacles):
                    border.inc(nb)
            k_ell = sum(nb in b.tiles for nb in neighbours(ell))
            if k_ell:
                border.set(ell, k_ell)
            # Update the matching.
            i = row_of.pop(ell)
            if q in col_of:
                match.delete(i, col_of.pop(q))
            else:
                row_of[q] = i
                row_cell[i] = q
                if use_l1:
                    match.replace_row(i, q)
                else:
                    match.replace_row(i, metric.row(q))
    except TimeUp:
        return Result("mwpm", name, Status.TIMEOUT, None, params=params,
                      meta={"reason": "time_limit",
                            "transfers_before_timeout": transfers})
    except PlanError as e:
        return Result("mwpm", name, Status.FAILED, None, params=params,
                      meta={"reason": "plan_error", "detail": str(e)})

    meta: dict = {"initial_matching": m0, "transfers": transfers,
                  "augmentations": match.augmentations,
                  "matching": "l1_flow" if use_l1 else "dense"}
    if reason is not None:
        placed = len(b.tiles & target)
        meta.update({"reason": reason, "transfers_before_failure": transfers,
                     "tiles_placed": placed})
        if fallback != "glc":
            return Result("mwpm", name, Status.FAILED, None, params=params,
                          meta=meta)
        planner = GLCPlanner(b, target, obstacles, removal=removal)
        try:
            planner.run(deadline)
        except TimeUp:
            meta["reason"] = "time_limit"
            return Result("mwpm", name, Status.TIMEOUT, None, params=params,
                          meta=meta)
        except (Stuck, PlanError) as e:
            meta["fallback_error"] = str(e)
            return Result("mwpm", name, Status.FAILED, None, params=params,
                          meta=meta)
        meta["fallback"] = "glc"
        meta["mwpm_reason"] = meta.pop("reason")
        meta["fallback_transfers"] = planner.transfers
    sched = b.schedule()
    meta.update(schedule_stats(sched.operations))
    return Result("mwpm", name, Status.FEASIBLE, sched, params=params,
                  meta=meta)
