"""Neighbourhoods on a schedule seen as a sequence of trips.

:class:`TripSchedule` holds the incumbent as trip records (empty walk,
pickup cell, loaded walk, dropoff cell). Every neighbourhood proposes new
``(p, q)`` trips for a segment ``[i, j)`` that leave the same
configuration ``C_j`` behind; :meth:`TripSchedule.try_segment` plans their
walks with :func:`solvers.walk_plan.plan` (cheapest stands, ending
on the stand of trip ``j``), keeps the change only when it is strictly
cheaper under the cost model **and** the segment, as the sub-instance
``C_i → C_j`` from ``r_i``, passes :func:`instances.verify.verify`
(connectivity after every pickup included). Replacing a verified segment
between identical states by another verified one keeps the whole schedule
valid; the portfolio still replays the whole schedule at the end.

Neighbourhoods (each returns whether it improved the incumbent):

- :func:`compact`: every walk re-planned (the whole schedule as one
  segment);
- :func:`relay`: a tile carried ``u → v`` and later ``v → w`` is carried
  ``u → w`` once, at the first, the second or a random time in between;
  ``w = u`` cancels both trips;
- :func:`reassign`: two trips swap their dropoff cells (or their pickup
  cells): the same tiles end in the same cells, matched differently;
- :func:`resequence`: a trip moved a few places earlier or later;
- :func:`split`: a tile carried ``u → w`` is dropped on a cell ``x`` next
  to its loaded walk (or to a later trip's walk) and carried ``x → w`` a
  few trips later (a relay introduced: the inverse of :func:`relay`; on
  the stored best-known schedules of n = 35–98 it alone found 0–7 % in
  8 s where the other moves found 0–1 %);
- :func:`repair`: a window ``C_i → C_j`` re-planned by GLC, MWPMexpand or
  CH2C from ``r_i`` (destroy and repair).
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from instances.cost import CostModel
from instances.geometry import Cell, neighbours
from instances.instance import Instance, InstanceError
from instances.schedule import DROPOFF, MOVE, PICKUP, Op, Schedule
from instances.verify import verify
from solvers.walk_plan import plan, plan_grid

_EPS = 1e-9


class Trip(NamedTuple):
    """One trip: the cells walked empty, the pickup cell, the cells
    walked loaded, the dropoff cell."""

    empty: tuple[Cell, ...]
    p: Cell
    loaded: tuple[Cell, ...]
    q: Cell


def to_trips(schedule: Schedule) -> list[Trip]:
    """The trips of a valid schedule (moves after the last dropoff are
    dropped: the robot's end cell is free)."""
    out: list[Trip] = []
    walk: list[Cell] = []
    p: Cell | None = None
    empty: tuple[Cell, ...] = ()
    for op in schedule.operations:
        if op.kind == MOVE:
            walk.append(op.cell)
        elif op.kind == PICKUP:
            empty, p, walk = tuple(walk), op.cell, []
        elif op.kind == DROPOFF:
            assert p is not None
            out.append(Trip(empty, p, tuple(walk), op.cell))
            walk, p = [], None
    return out


def trips_from_ops(ops: list[Op]) -> list[Trip]:
    return to_trips(Schedule((0, 0), tuple(ops)))


def to_ops(trips: list[Trip]) -> list[Op]:
    ops: list[Op] = []
    for t in trips:
        ops.extend(Op(MOVE, x, y) for x, y in t.empty)
        ops.append(Op(PICKUP, *t.p))
        ops.extend(Op(MOVE, x, y) for x, y in t.loaded)
        ops.append(Op(DROPOFF, *t.q))
    return ops


class TripSchedule:
    """The incumbent schedule of :mod:`solvers.portfolio` as trips."""

    def __init__(self, instance: Instance, schedule: Schedule,
                 cost: CostModel):
        self.inst = instance
        self.cost = cost
        self._ck: list[np.ndarray] = []  # occupancy before trip k·_K
        self.trips = to_trips(schedule)
        self.stats: dict[str, list[int]] = {}  # name -> [tries, wins]
        self.gain: dict[str, float] = {}
        self.stop = float("inf")  # loops in the moves end at this time
        self.now: Callable[[], float] = time.perf_counter
        #: accept a change that costs less than ``slack`` more (0: only
        #: strict improvements; threshold acceptance sets it higher)
        self.slack = 0.0

    def out_of_time(self) -> bool:
        return self.now() >= self.stop

    # ---------------------------------------------------------- costs
    def trip_cost(self, t: Trip) -> float:
        c = self.cost
        return (c.move_empty * len(t.empty) + c.move_loaded * len(t.loaded)
                + c.pickup + c.dropoff)

    def total(self) -> float:
        return sum(self.trip_cost(t) for t in self.trips)

    def schedule(self) -> Schedule:
        return Schedule(self.inst.robot, tuple(to_ops(self.trips)))

    # ---------------------------------------------------------- states
    #: stride of the stored states (tiles before every ``_K``-th trip)
    _K = 16

    @property
    def trips(self) -> list[Trip]:
        return self._trips

    @trips.setter
    def trips(self, trips: list[Trip]) -> None:
        self._trips = trips
        self._frame(())

    def _frame(self, extra) -> None:
        """The grid of the stored states: every cell of the instance, the
        trips and ``extra``, with a margin (grown when a proposal leaves
        it; the stored states are dropped then)."""
        cells = [*self.inst.start, *self.inst.target, self.inst.robot,
                 *extra]
        for t in self._trips:
            cells += (t.p, t.q)
        m = 4
        x0 = min(c[0] for c in cells) - m
        y0 = min(c[1] for c in cells) - m
        W = max(c[0] for c in cells) - x0 + m + 1
        H = max(c[1] for c in cells) - y0 + m + 1
        self._origin, self._size = (x0, y0), (W, H)
        self._blocked = np.zeros((W, H), dtype=np.uint8)
        for x, y in self.inst.obstacles:
            if 0 <= x - x0 < W and 0 <= y - y0 < H:
                self._blocked[x - x0, y - y0] = 1
        self._ck = []

    def _on_frame(self, cells) -> bool:
        (x0, y0), (W, H) = self._origin, self._size
        return all(0 <= x - x0 < W and 0 <= y - y0 < H for x, y in cells)

    def _changed(self, i: int) -> None:
        """Trips from ``i`` on were replaced: drop the stored states
        after ``i``."""
        del self._ck[i // self._K + 1:]

    def grid(self, i: int) -> np.ndarray:
        """A fresh occupancy grid (origin ``self._origin``) of the tiles
        before trip ``i``, from the nearest stored state at or before
        ``i``."""
        ck, K, trips = self._ck, self._K, self._trips
        x0, y0 = self._origin
        if not ck:
            g = np.zeros(self._size, dtype=np.uint8)
            xs, ys = zip(*self.inst.start, strict=True)
            g[np.array(xs) - x0, np.array(ys) - y0] = 1
            ck.append(g)
        k = min(i // K, len(ck) - 1)
        g = ck[k].copy()
        for a in range(k * K, i):
            t = trips[a]
            g[t.p[0] - x0, t.p[1] - y0] = 0
            g[t.q[0] - x0, t.q[1] - y0] = 1
            if (a + 1) % K == 0 and (a + 1) // K == len(ck):
                ck.append(g.copy())
        return g

    def _tiles(self, g: np.ndarray) -> set[Cell]:
        x0, y0 = self._origin
        xs, ys = np.nonzero(g)
        return set(zip((xs + x0).tolist(), (ys + y0).tolist(),
                       strict=True))

    def state(self, i: int) -> tuple[set[Cell], Cell]:
        """Tiles and robot cell before trip ``i``."""
        return self._tiles(self.grid(i)), self.robot_before(i)

    def robot_before(self, i: int) -> Cell:
        trips = self._trips
        for a in range(i - 1, -1, -1):  # (no copy of the prefix)
            t = trips[a]
            if t.loaded:
                return t.loaded[-1]
            if t.empty:
                return t.empty[-1]
        return self.inst.robot

    def stand(self, j: int) -> Cell:
        """Where the robot stands for the pickup of trip ``j``."""
        t = self.trips[j]
        return t.empty[-1] if t.empty else self.robot_before(j)

    # ---------------------------------------------------------- moves
    def try_segment(self, i: int, j: int, pairs: list[tuple[Cell, Cell]],
                    name: str, state: tuple[set[Cell], Cell] | None = None
                    ) -> bool:
        """Replace trips ``[i, j)`` by ``pairs`` when that is strictly
        cheaper and verified (module docstring)."""
        st = self.stats.setdefault(name, [0, 0])
        st[0] += 1
        tail = self.stand(j) if j < len(self.trips) else None
        c = self.cost
        cells = [x for pq in pairs for x in pq]
        if not self._on_frame(cells):  # (the accepted trips stay on it)
            self._frame(cells)
        if state is not None:  # a given state: plan on its own grid
            tiles_i, r_i = state
            tiles_j = set(tiles_i)
            for p, q in pairs:
                if p not in tiles_j or q in tiles_j:
                    return False
                tiles_j.discard(p)
                tiles_j.add(q)
            if tiles_j != self.state(j)[0]:
                return False
            wp = plan(tiles_i, r_i, pairs, w_empty=c.move_empty,
                      w_loaded=c.move_loaded, tail=tail,
                      obstacles=self.inst.obstacles)
        else:
            # the same configuration after the segment: the same net
            # change per cell (exact for valid sequences; the planner
            # rejects a pickup off the tiles or a dropoff on one, the
            # verifier checks connectivity)
            delta: dict[Cell, int] = {}
            for t in self.trips[i:j]:
                delta[t.p] = delta.get(t.p, 0) - 1
                delta[t.q] = delta.get(t.q, 0) + 1
            for p, q in pairs:
                delta[p] = delta.get(p, 0) + 1
                delta[q] = delta.get(q, 0) - 1
            if any(delta.values()):
                return False
            g = self.grid(i)
            r_i = self.robot_before(i)
            if len(pairs) <= 24:  # a bad pickup or dropoff found before
                # the DP (in a long segment the DP finds it as fast)
                x0, y0 = self._origin
                now: dict[Cell, int] = {}
                for p, q in pairs:
                    if not now.get(p, g[p[0] - x0, p[1] - y0]):
                        return False
                    now[p] = 0
                    if now.get(q, g[q[0] - x0, q[1] - y0]):
                        return False
                    now[q] = 1
            wp = plan_grid(g, self._blocked, self._origin, r_i, pairs,
                           w_empty=c.move_empty, w_loaded=c.move_loaded,
                           tail=tail)
        if wp is None:
            return False
        old_cost = sum(self.trip_cost(t) for t in self.trips[i:j])
        if tail is not None:
            old_cost += c.move_empty * len(self.trips[j].empty)
        new_cost = wp.walk_cost + (c.pickup + c.dropoff) * len(pairs)
        if new_cost >= old_cost + self.slack - _EPS:
            return False
        ops = wp.ops()
        new = trips_from_ops(ops)
        k = len(ops)
        while k > 0 and ops[k - 1].kind == MOVE:
            k -= 1
        walk_in = tuple(op.cell for op in ops[k:])
        new_cost = sum(self.trip_cost(t) for t in new)
        if tail is not None:
            new_cost += c.move_empty * len(walk_in)
        if new_cost >= old_cost + self.slack - _EPS:  # (not expected)
            return False
        if state is None:
            tiles_i = self._tiles(g)
            tiles_j = set(tiles_i)
            for p, q in pairs:
                tiles_j.discard(p)
                tiles_j.add(q)
        # C_i and C_j are states of the verified incumbent: no need to
        # check them again as an instance
        sub = Instance.unchecked(frozenset(tiles_i), frozenset(tiles_j), r_i,
                                 name="segment",
                                 obstacles=self.inst.obstacles)
        if not verify(sub, Schedule(r_i, tuple(ops)), self.cost).ok:
            return False
        if tail is not None:
            nxt = self.trips[j]
            self.trips[j] = Trip(walk_in, nxt.p, nxt.loaded, nxt.q)
        self.trips[i:j] = new
        self._changed(i)
        st[1] += 1
        self.gain[name] = self.gain.get(name, 0.0) + old_cost - new_cost
        return True

    def pairs(self, i: int, j: int) -> list[tuple[Cell, Cell]]:
        return [(t.p, t.q) for t in self.trips[i:j]]


# ------------------------------------------------------------ moves
def compact(ts: TripSchedule, rng: random.Random) -> bool:
    """All walks re-planned as cheapest walks (one segment)."""
    m = len(ts.trips)
    return m > 0 and ts.try_segment(0, m, ts.pairs(0, m), "compact")


def relay(ts: TripSchedule, rng: random.Random, max_span: int = 400
          ) -> bool:
    """One pass over relay pairs (``u → v`` then ``v → w``) in random
    order; each is merged early, merged late or cancelled when that pays.
    True when anything improved."""
    improved = False
    cand = _relay_pairs(ts, max_span)
    rng.shuffle(cand)
    for i, j in cand:
        if ts.out_of_time():
            break
        if j >= len(ts.trips):
            continue
        a, b = ts.trips[i], ts.trips[j]
        if a.q != b.p:
            continue
        u, w = a.p, b.q
        mid = ts.pairs(i + 1, j)
        if u == w:
            options = [mid]
        else:  # carried straight through at the first, the second or a
            # random time in between
            k = rng.randint(1, len(mid) - 1) if len(mid) > 1 else 0
            options = [[(u, w), *mid], [*mid, (u, w)]]
            if k:
                options.append([*mid[:k], (u, w), *mid[k:]])
        for pairs in options:
            if ts.try_segment(i, j + 1, pairs, "relay"):
                improved = True
                break
    return improved


def _relay_pairs(ts: TripSchedule, max_span: int) -> list[tuple[int, int]]:
    """``(i, j)``: trip ``j`` is the first pickup at trip ``i``'s
    dropoff cell."""
    dropped: dict[Cell, int] = {}
    out = []
    for k, t in enumerate(ts.trips):
        i = dropped.pop(t.p, None)
        if i is not None and k - i <= max_span:
            out.append((i, k))
        dropped[t.q] = k
    return out


def _random_trips(ts: TripSchedule, rng: random.Random, tries: int):
    """Up to ``tries`` times ``(m, i)``: the number of trips and a random
    trip index below ``m − 1``; stops early when fewer than two trips are
    left or the time is up."""
    for _ in range(tries):
        m = len(ts.trips)
        if m < 2 or ts.out_of_time():
            return
        yield m, rng.randrange(m - 1)


def reassign(ts: TripSchedule, rng: random.Random, span: int = 12,
             tries: int = 30) -> bool:
    """Random pairs of trips ``i < j`` (at most ``span`` apart) swap their
    dropoff cells or their pickup cells."""
    improved = False
    for m, i in _random_trips(ts, rng, tries):
        j = min(m - 1, i + rng.randint(1, span))
        pairs = ts.pairs(i, j + 1)
        (p1, q1), (p2, q2) = pairs[0], pairs[-1]
        if rng.random() < 0.5:
            if q1 == q2:
                continue
            pairs[0], pairs[-1] = (p1, q2), (p2, q1)
        else:
            if p1 == p2:
                continue
            pairs[0], pairs[-1] = (p2, q1), (p1, q2)
        if ts.try_segment(i, j + 1, pairs, "reassign"):
            improved = True
    return improved


def resequence(ts: TripSchedule, rng: random.Random, span: int = 6,
               tries: int = 30) -> bool:
    """Random trips moved up to ``span`` places earlier or later."""
    improved = False
    for _ in range(tries):
        m = len(ts.trips)
        if m < 2 or ts.out_of_time():
            break
        i = rng.randrange(m)
        k = max(0, min(m - 1, i + rng.choice([-1, 1]) * rng.randint(1, span)))
        if k == i:
            continue
        lo, hi = min(i, k), max(i, k) + 1
        pairs = ts.pairs(lo, hi)
        # trip i moves to position k; the others shift by one
        pairs = (pairs[1:] + pairs[:1]) if i < k else (pairs[-1:]
                                                       + pairs[:-1])
        if ts.try_segment(lo, hi, pairs, "resequence"):
            improved = True
    return improved


def split(ts: TripSchedule, rng: random.Random, span: int = 8,
          tries: int = 30, min_loaded: int = 3) -> bool:
    """Random trips ``u → w`` with at least ``min_loaded`` loaded moves
    are cut in two, ``u → x`` now and ``x → w`` later. Half of the tries
    take ``x`` next to a random cell of the trip's own loaded walk and put
    ``x → w`` at a random place among the next ``span`` trips; the other
    half take ``x`` next to a random cell of the walk of one of the next
    ``span`` trips (where the robot passes anyway) and put ``x → w`` just
    before or after that trip."""
    improved = False
    for m, i in _random_trips(ts, rng, tries):
        t = ts.trips[i]
        if len(t.loaded) < min_loaded:
            continue
        if rng.random() < 0.5:
            c = t.loaded[rng.randrange(len(t.loaded))]
            k = min(m, i + 1 + rng.randint(0, span))
            pos = None
        else:
            k2 = min(m - 1, i + 1 + rng.randint(0, span))
            walk = ts.trips[k2].empty + ts.trips[k2].loaded
            if not walk:
                continue
            c = walk[rng.randrange(len(walk))]
            k = k2 + 1
            pos = k2 - i + rng.randint(0, 1)
        x = rng.choice(neighbours(c))
        if x in (t.p, t.q):
            continue
        pairs = ts.pairs(i, k)
        pairs[0] = (t.p, x)
        pairs.insert(rng.randint(1, len(pairs)) if pos is None else pos,
                     (x, t.q))
        if ts.try_segment(i, k, pairs, "split"):
            improved = True
    return improved


Planner = Callable[..., Any]


def repair(ts: TripSchedule, rng: random.Random, planners: dict[str, Planner],
           span: tuple[int, int] = (4, 40), time_limit: float = 1.0
           ) -> bool:
    """One window ``C_i → C_j`` re-planned by each planner of
    ``planners`` (``f(instance, cost=, time_limit=) -> Result``); the
    cheapest verified replacement is kept when it pays."""
    m = len(ts.trips)
    if m < 2:
        return False
    w = rng.randint(min(span[0], m), min(span[1], m))
    i = rng.randrange(0, m - w + 1)
    j = i + w
    tiles_i, r_i = ts.state(i)
    tiles_j = set(tiles_i)
    for t in ts.trips[i:j]:
        tiles_j.discard(t.p)
        tiles_j.add(t.q)
    if tiles_i == tiles_j:
        return ts.try_segment(i, j, [], "repair")
    try:
        sub = Instance(frozenset(tiles_i), frozenset(tiles_j), r_i,
                       name="window", obstacles=ts.inst.obstacles)
    except InstanceError:
        return False
    improved = False
    for name, fn in planners.items():
        left = min(time_limit, ts.stop - ts.now())
        if left <= 0:
            break
        try:
            res = fn(sub, cost=ts.cost, time_limit=left)
        except Exception:  # a broken planner must not stop the search
            continue
        if res.schedule is None:
            continue
        pairs = res.schedule.trips()
        if ts.try_segment(i, j, pairs, f"repair_{name}",
                          state=(tiles_i, r_i)):
            improved = True
            break
    return improved


__all__ = ["Trip", "TripSchedule", "compact", "reassign", "relay",
           "repair", "resequence", "split", "to_ops", "to_trips"]
