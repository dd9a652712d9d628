"""Operations and schedules (MODEL.md §1, §3)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from instances.geometry import Cell

MOVE, PICKUP, DROPOFF = "move", "pickup", "dropoff"
KINDS = (MOVE, PICKUP, DROPOFF)


class Op(NamedTuple):
    """One operation: ``kind`` ∈ move/pickup/dropoff at cell ``(x, y)``.

    The cell is the tile the robot steps onto, lifts, or the empty cell it
    drops onto.
    """

    kind: str
    x: int
    y: int

    @property
    def cell(self) -> Cell:
        return (self.x, self.y)

    def to_list(self) -> list:
        return [self.kind, self.x, self.y]


@dataclass(frozen=True)
class Schedule:
    """A robot start cell and a sequence of operations."""

    robot: Cell
    operations: tuple[Op, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        object.__setattr__(self, "robot", tuple(self.robot))
        ops = tuple(
            o if isinstance(o, Op) else Op(*o) for o in self.operations
        )
        object.__setattr__(self, "operations", ops)

    def __len__(self) -> int:
        return len(self.operations)

    @classmethod
    def from_ops(cls, robot: Cell, ops: Iterable[Sequence]) -> Schedule:
        return cls(tuple(robot), tuple(Op(str(k), int(x), int(y))
                                       for k, x, y in ops))

    def trips(self) -> list[tuple[Cell, Cell]]:
        """The (pickup cell, dropoff cell) pairs in order."""
        out: list[tuple[Cell, Cell]] = []
        src: Cell | None = None
        for op in self.operations:
            if op.kind == PICKUP:
                src = op.cell
            elif op.kind == DROPOFF and src is not None:
                out.append((src, op.cell))
                src = None
        return out

    def profile(self) -> TripProfile:
        """How the schedule moves its tiles: :class:`TripProfile`."""
        return trip_profile(self)

    def trimmed(self) -> Schedule:
        """Drop the moves after the last dropoff (the end cell is free)."""
        ops = list(self.operations)
        while ops and ops[-1].kind == MOVE:
            ops.pop()
        return Schedule(self.robot, tuple(ops))


@dataclass(frozen=True)
class TripProfile:
    """The trip structure of a schedule (counts of operations, no costs).

    A *trip* runs from a pickup to the next dropoff; ``carry`` lists its
    loaded moves. ``short`` counts trips with at most one loaded move (a
    relay: lift from one side of the robot, drop on another), ``repicked``
    trips that lift a tile from a cell an earlier trip dropped onto, and
    ``walk_legs`` the empty-move runs between trips (with the walk to the
    first pickup). ``empty_share`` is the share of empty moves in all
    operations (their share of the makespan).
    """

    trips: int
    short: int
    repicked: int
    move_empty: int
    move_loaded: int
    carry: tuple[int, ...]
    walk_legs: tuple[int, ...]

    @property
    def operations(self) -> int:
        return self.move_empty + self.move_loaded + 2 * self.trips

    @property
    def empty_share(self) -> float:
        return self.move_empty / self.operations if self.operations else 0.0

    @property
    def short_share(self) -> float:
        return self.short / self.trips if self.trips else 0.0

    def to_dict(self) -> dict[str, float | int]:
        """The summary numbers (no per-trip lists)."""
        return {"trips": self.trips, "short": self.short,
                "repicked": self.repicked, "move_empty": self.move_empty,
                "move_loaded": self.move_loaded,
                "short_share": self.short_share,
                "empty_share": self.empty_share,
                "mean_carry": (self.move_loaded / self.trips
                               if self.trips else 0.0)}


_MOVES: dict[Cell, Op] = {}


def move_op(c: Cell) -> Op:
    """The ``move c`` operation, one shared object per cell (a schedule
    of millions of moves holds pointers, not millions of tuples)."""
    op = _MOVES.get(c)
    if op is None:
        if len(_MOVES) > 1 << 20:
            _MOVES.clear()
        op = _MOVES[c] = Op(MOVE, c[0], c[1])
    return op


def trip_profile(schedule: Schedule) -> TripProfile:
    """:class:`TripProfile` of ``schedule`` (read as written: a pickup
    without a dropoff after it counts as an open trip, moves after the last
    dropoff as a walk leg)."""
    carry: list[int] = []
    legs: list[int] = []
    dropped: set[Cell] = set()
    repicked = 0
    loaded = None  # loaded moves of the open trip, None when empty-handed
    walk = 0
    empty = 0
    for op in schedule.operations:
        if op.kind == MOVE:
            if loaded is None:
                walk += 1
                empty += 1
            else:
                loaded += 1
        elif op.kind == PICKUP:
            legs.append(walk)
            walk = 0
            repicked += op.cell in dropped
            loaded = 0
        elif op.kind == DROPOFF:
            carry.append(loaded or 0)
            dropped.add(op.cell)
            loaded = None
    if loaded is not None:
        carry.append(loaded)
    if walk:
        legs.append(walk)
    return TripProfile(trips=len(carry), short=sum(c <= 1 for c in carry),
                       repicked=repicked, move_empty=empty,
                       move_loaded=sum(carry), carry=tuple(carry),
                       walk_legs=tuple(legs))
