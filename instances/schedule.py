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

    def trimmed(self) -> Schedule:
        """Drop the moves after the last dropoff (the end cell is free)."""
        ops = list(self.operations)
        while ops and ops[-1].kind == MOVE:
            ops.pop()
        return Schedule(self.robot, tuple(ops))
