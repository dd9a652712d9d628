"""The independent simulator and verifier.

It re-simulates a schedule from the instance's start, one operation at a
time, and trusts nothing the producer says: adjacency, occupancy, the load,
connectivity after every pickup, obstacles, the final shape and the final
load are all checked here. It imports nothing from the planners.

Connectivity after a pickup at ``p`` is decided locally first: when the
occupied 4-neighbours of ``p`` are joined through occupied cells of the 3×3
ring around ``p``, every path through ``p`` can be rerouted, so the rest
stays connected. Otherwise a lock-step search runs from each locally
separated group of neighbours and stops as soon as all groups meet
(connected) or one group's component is exhausted (disconnected), so a
leaf-like cut costs only the size of the part it would cut off.

Operations whose coordinates are not integers (or whose ``y`` lies outside
``[-2**30, 2**30)``, where packing a cell into one int could alias) and
operations that are not ``(kind, x, y)`` triples are rejected with their
index, never coerced.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from operator import index
from typing import Any

from instances.config import RING_ARCS
from instances.cost import CostModel
from instances.instance import Instance
from instances.schedule import Schedule

_W = 1 << 32  # (x, y) is packed as (x << 32) + y; -2**30 <= y < 2**30
_ADJ = frozenset((1, -1, _W, -_W))
# The 8 ring offsets around a cell, cyclic: E, NE, N, NW, W, SW, S, SE.
_RING = (_W, _W + 1, 1, -_W + 1, -_W, -_W - 1, -1, _W - 1)


_ARCS = RING_ARCS


def pack(c: tuple[int, int]) -> int:
    """Pack an integer cell with ``-2**30 <= y < 2**30`` into one int."""
    return (c[0] << 32) + c[1]


def unpack(k: int) -> tuple[int, int]:
    """Inverse of :func:`pack`."""
    x, y = divmod(k, _W)
    if y >= _W // 2:
        x, y = x + 1, y - _W
    return (x, y)


def _ring_mask(tiles: set[int], p: int) -> int:
    """Bit ``i`` is set when ring cell ``_RING[i]`` around ``p`` is a
    tile (unrolled; the order of :data:`_RING`)."""
    return ((p + 4294967296 in tiles)
            | (p + 4294967297 in tiles) << 1
            | (p + 1 in tiles) << 2
            | (p - 4294967295 in tiles) << 3
            | (p - 4294967296 in tiles) << 4
            | (p - 4294967297 in tiles) << 5
            | (p - 1 in tiles) << 6
            | (p + 4294967295 in tiles) << 7)


def _still_connected(tiles: set[int], p: int) -> bool:
    """Is ``tiles`` (from which ``p`` was just removed) connected, given it
    was connected with ``p``? Local 3×3 test, then lock-step searches."""
    reps = _ARCS[_ring_mask(tiles, p)]
    if len(reps) <= 1:
        return True
    return _search(tiles, p, reps)


def _search(tiles: set[int], p: int, reps: tuple[int, ...]) -> bool:
    """Lock-step searches from one neighbour of ``p`` per locally
    separated arc (``reps``: ring indices); True when all meet. The
    packed-integer twin of :func:`instances.config.lockstep_split` (which
    the planners use on tuple cells): kept separate because it is the
    verifier's hot path (integer cells avoid building tuples)."""
    k = len(reps)
    if k == 2:
        return _search2(tiles, p + _RING[reps[0]], p + _RING[reps[1]])
    starts = [p + _RING[i] for i in reps]
    owner = {c: j for j, c in enumerate(starts)}
    root = list(range(k))

    def find(j: int) -> int:
        while root[j] != j:
            root[j] = root[root[j]]
            j = root[j]
        return j

    fronts = [deque([c]) for c in starts]
    live = [1] * k  # non-empty frontiers per class root
    classes = k
    while True:
        for j in range(k):
            fr = fronts[j]
            if not fr:
                continue
            c = fr.popleft()
            for nb in (c + 1, c - 1, c + _W, c - _W):
                if nb not in tiles:
                    continue
                o = owner.get(nb)
                if o is None:
                    owner[nb] = j
                    fr.append(nb)
                elif o != j:
                    a, b = find(o), find(j)
                    if a != b:
                        root[a] = b
                        live[b] += live[a]
                        classes -= 1
                        if classes == 1:
                            return True
            if not fr:
                rj = find(j)
                live[rj] -= 1
                if live[rj] == 0:
                    return False


def _search2(tiles: set[int], a: int, b: int) -> bool:
    """The two-arc case of :func:`_search` (by far the commonest): two
    alternating breadth-first searches from ``a`` and ``b``; True as
    soon as they touch, False when either is exhausted."""
    W = _W
    seen_a, seen_b = {a}, {b}
    qa, qb = [a], [b]
    ia = ib = 0
    while True:
        if ia == len(qa):
            return False
        c = qa[ia]
        ia += 1
        for nb in (c + 1, c - 1, c + W, c - W):
            if nb in tiles and nb not in seen_a:
                if nb in seen_b:
                    return True
                seen_a.add(nb)
                qa.append(nb)
        if ib == len(qb):
            return False
        c = qb[ib]
        ib += 1
        for nb in (c + 1, c - 1, c + W, c - W):
            if nb in tiles and nb not in seen_b:
                if nb in seen_a:
                    return True
                seen_b.add(nb)
                qb.append(nb)


def _connected_full(tiles: set[int]) -> bool:
    """Plain graph search over all tiles (the naive check)."""
    if not tiles:
        return True
    seed = next(iter(tiles))
    seen = {seed}
    stack = [seed]
    while stack:
        c = stack.pop()
        for nb in (c + 1, c - 1, c + _W, c - _W):
            if nb in tiles and nb not in seen:
                seen.add(nb)
                stack.append(nb)
    return len(seen) == len(tiles)


@dataclass
class Verdict:
    """The verifier's answer: counters, weighted cost, or the first error.

    ``index`` is the 0-based index of the offending operation (the number
    of operations for end-of-schedule errors), ``reason`` a short text.
    """

    ok: bool
    counters: dict[str, int] = field(default_factory=dict)
    cost: float | None = None
    index: int | None = None
    reason: str | None = None

    def to_dict(self) -> dict[str, Any]:
        if not self.ok:
            return {"valid": False, "index": self.index,
                    "reason": self.reason}
        d: dict[str, Any] = {"valid": True}
        d.update(self.counters)
        d["cost"] = {k: self.counters[k] for k in
                     ("move_empty", "move_loaded", "pickup", "dropoff",
                      "makespan")}
        d["weighted_cost"] = self.cost
        return d


class VerificationError(ValueError):
    """Raised by :func:`check` for an invalid schedule."""

    def __init__(self, verdict: Verdict):
        super().__init__(f"operation {verdict.index}: {verdict.reason}")
        self.verdict = verdict


def verify(instance: Instance, schedule: Schedule | Any,
           cost: CostModel | None = None, *,
           local_check: bool = True) -> Verdict:
    """Replay ``schedule`` on ``instance`` and check every operation.

    Parameters
    ----------
    instance : Instance
    schedule : Schedule, or any object with ``robot`` and ``operations``
        (operations as ``(kind, x, y)`` triples).
    cost : CostModel, optional
        Weights for the returned ``cost`` (unit by default).
    local_check : bool
        Use the local 3×3 connectivity test before searching (default).
        ``False`` runs a full search after every pickup (the naive verifier,
        kept for benchmarks and cross-checks).

    Returns
    -------
    Verdict
        ``ok`` with counters ``move_empty``, ``move_loaded``, ``pickup``,
        ``dropoff``, ``makespan``, ``pairs``, ``tile_displacement`` and the
        weighted cost; or the first illegal operation's index and reason.
    """
    cost = cost or CostModel.unit()
    adj = _ADJ
    arcs = _ARCS
    tiles = {(x << 32) + y for x, y in instance.start}
    blocked = {(x << 32) + y for x, y in instance.obstacles}
    try:
        robot = tuple(schedule.robot)
    except TypeError:
        robot = None
    if robot != instance.robot:
        return Verdict(False, index=0, reason=(
            f"schedule starts the robot at "
            f"{_show(None if robot is None else list(robot))}, but the "
            f"instance's robot is at {list(instance.robot)}"))
    r = pack(instance.robot)
    carrying = False
    sx = sy = 0  # the carried tile's source cell
    mv = pk = dp = disp = 0  # moves, pickups, dropoffs, displacement
    ml = mv0 = 0  # loaded moves; the move count at the last pickup
    ops = schedule.operations

    def fail(i: int, why: str) -> Verdict:
        return Verdict(False, index=i, reason=why)

    i, op = -1, None
    try:
        for i, op in enumerate(ops):
            kind, x, y = op
            if type(x) is not int or type(y) is not int:
                # numpy and other integers become Python ints (fixed-width
                # shifts could wrap); floats and strings raise TypeError.
                x, y = index(x), index(y)
            # -2**30 <= y < 2**30, so that packing is exact.
            if (y >> 30) + 1 >> 1:
                return fail(i, f"{_kind(kind)} {[x, y]}: coordinate "
                               "out of range")
            c = (x << 32) + y
            if c - r not in adj:
                return fail(i, f"{_kind(kind)} {[x, y]} is not adjacent "
                               f"to the robot at {list(unpack(r))}")
            if kind == "move":
                if c not in tiles:
                    return fail(i, f"move onto empty cell {[x, y]}")
                r = c
                mv += 1
            elif kind == "pickup":
                if carrying:
                    return fail(i, f"pickup {[x, y]} while carrying a tile")
                if c not in tiles:
                    return fail(i, f"pickup of empty cell {[x, y]}")
                tiles.discard(c)
                if local_check:
                    reps = arcs[
                        (c + 4294967296 in tiles)
                        | (c + 4294967297 in tiles) << 1
                        | (c + 1 in tiles) << 2
                        | (c - 4294967295 in tiles) << 3
                        | (c - 4294967296 in tiles) << 4
                        | (c - 4294967297 in tiles) << 5
                        | (c - 1 in tiles) << 6
                        | (c + 4294967295 in tiles) << 7]
                    ok = len(reps) <= 1 or _search(tiles, c, reps)
                else:
                    ok = _connected_full(tiles)
                if not ok:
                    return fail(i, f"pickup of cut tile {[x, y]} "
                                   "disconnects the configuration")
                carrying = True
                sx, sy = x, y
                mv0 = mv
                pk += 1
            elif kind == "dropoff":
                if not carrying:
                    return fail(i, f"dropoff {[x, y]} while not carrying")
                if c in tiles:
                    return fail(i, f"dropoff on a tile at {[x, y]}")
                if c in blocked:
                    return fail(i, f"dropoff on obstacle {[x, y]}")
                tiles.add(c)
                carrying = False
                ml += mv - mv0
                disp += abs(sx - x) + abs(sy - y)
                dp += 1
            else:
                return fail(i, f"unknown operation kind {_show(kind)}")
    except (TypeError, ValueError):
        return fail(i, f"malformed operation {_show(op)}: expected "
                       "[kind, x, y] with integer x, y")
    n = i + 1
    if carrying:
        return fail(n, "schedule ends while carrying a tile")
    goal = {(x << 32) + y for x, y in instance.target}
    if tiles != goal:
        missing = len(goal - tiles)
        return fail(n, f"final shape differs from the target "
                       f"({missing} target cell(s) empty)")
    counters = {"move_empty": mv - ml, "move_loaded": ml, "pickup": pk,
                "dropoff": dp, "makespan": mv + pk + dp,
                "pairs": dp, "tile_displacement": disp}
    return Verdict(True, counters, cost.weigh(counters))


def _kind(kind: Any) -> str:
    return kind if kind in ("move", "pickup", "dropoff") else _show(kind)


def _show(v: Any) -> str:
    """A short one-line rendering of an untrusted value."""
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def check(instance: Instance, schedule: Schedule,
          cost: CostModel | None = None) -> Verdict:
    """Like :func:`verify` but raise :class:`VerificationError` if invalid."""
    v = verify(instance, schedule, cost)
    if not v.ok:
        raise VerificationError(v)
    return v
