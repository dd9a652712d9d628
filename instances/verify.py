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
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

from instances.cost import CostModel
from instances.instance import Instance
from instances.schedule import Schedule

_W = 1 << 32  # cell (x, y) is packed as x * _W + y; |y| < 2**30
_ADJ = frozenset((1, -1, _W, -_W))
# The 8 ring offsets around a cell, cyclic: E, NE, N, NW, W, SW, S, SE.
_RING = (_W, _W + 1, 1, -_W + 1, -_W, -_W - 1, -1, _W - 1)


def _arc_table() -> tuple[tuple[int, ...], ...]:
    """For each 8-bit ring mask, one ring index per occupied arc that holds
    an edge neighbour (even index). One entry means locally safe."""
    table = []
    for mask in range(256):
        occ = [(mask >> i) & 1 for i in range(8)]
        reps: list[int] = []
        if all(occ):
            reps = [0]
        else:
            start = next(i for i in range(8) if not occ[i])
            i = (start + 1) % 8
            steps = 0
            rep = None
            while steps < 8:
                if occ[i]:
                    if rep is None and i % 2 == 0:
                        rep = i
                else:
                    if rep is not None:
                        reps.append(rep)
                    rep = None
                i = (i + 1) % 8
                steps += 1
            if rep is not None:
                reps.append(rep)
        table.append(tuple(reps))
    return tuple(table)


_ARCS = _arc_table()


def pack(c: tuple[int, int]) -> int:
    return c[0] * _W + c[1]


def unpack(k: int) -> tuple[int, int]:
    x, y = divmod(k, _W)
    if y >= _W // 2:
        x, y = x + 1, y - _W
    return (x, y)


def _still_connected(tiles: set[int], p: int) -> bool:
    """Is ``tiles`` (from which ``p`` was just removed) connected, given it
    was connected with ``p``? Local 3×3 test, then lock-step searches."""
    mask = 0
    for i, off in enumerate(_RING):
        if p + off in tiles:
            mask |= 1 << i
    reps = _ARCS[mask]
    if len(reps) <= 1:
        return True
    k = len(reps)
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
            for off in (1, -1, _W, -_W):
                nb = c + off
                if nb not in tiles:
                    continue
                o = owner.get(nb)
                if o is None:
                    owner[nb] = j
                    fr.append(nb)
                else:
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


def _connected_full(tiles: set[int]) -> bool:
    """Plain graph search over all tiles (the naive check)."""
    if not tiles:
        return True
    seed = next(iter(tiles))
    seen = {seed}
    stack = [seed]
    while stack:
        c = stack.pop()
        for off in (1, -1, _W, -_W):
            nb = c + off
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
    W = _W
    adj = _ADJ
    tiles = {x * W + y for x, y in instance.start}
    blocked = {x * W + y for x, y in instance.obstacles}
    robot = tuple(schedule.robot)
    if robot != instance.robot:
        return Verdict(False, index=0, reason=(
            f"schedule starts the robot at {list(robot)}, but the instance's "
            f"robot is at {list(instance.robot)}"))
    r = robot[0] * W + robot[1]
    carrying = False
    src = 0
    me = ml = pk = dp = disp = 0
    ops = schedule.operations

    def fail(i: int, why: str) -> Verdict:
        return Verdict(False, index=i, reason=why)

    for i, op in enumerate(ops):
        kind, x, y = op
        c = x * W + y
        if c - r not in adj:
            return fail(i, f"{kind} {[x, y]} is not adjacent to the robot "
                           f"at {list(unpack(r))}")
        if kind == "move":
            if c not in tiles:
                return fail(i, f"move onto empty cell {[x, y]}")
            r = c
            if carrying:
                ml += 1
            else:
                me += 1
        elif kind == "pickup":
            if carrying:
                return fail(i, f"pickup {[x, y]} while carrying a tile")
            if c not in tiles:
                return fail(i, f"pickup of empty cell {[x, y]}")
            tiles.discard(c)
            ok = (_still_connected(tiles, c) if local_check
                  else _connected_full(tiles))
            if not ok:
                return fail(i, f"pickup of cut tile {[x, y]} disconnects "
                               "the configuration")
            carrying = True
            src = c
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
            a, b = unpack(src)
            disp += abs(a - x) + abs(b - y)
            dp += 1
        else:
            return fail(i, f"unknown operation kind {kind!r}")
    n = len(ops)
    if carrying:
        return fail(n, "schedule ends while carrying a tile")
    if tiles != {x * W + y for x, y in instance.target}:
        missing = len(instance.target) - len(
            tiles & {x * W + y for x, y in instance.target})
        return fail(n, f"final shape differs from the target "
                       f"({missing} target cell(s) empty)")
    counters = {"move_empty": me, "move_loaded": ml, "pickup": pk,
                "dropoff": dp, "makespan": me + ml + pk + dp,
                "pairs": dp, "tile_displacement": disp}
    return Verdict(True, counters, cost.weigh(counters))


def check(instance: Instance, schedule: Schedule,
          cost: CostModel | None = None) -> Verdict:
    """Like :func:`verify` but raise :class:`VerificationError` if invalid."""
    v = verify(instance, schedule, cost)
    if not v.ok:
        raise VerificationError(v)
    return v
