"""Search states and the misplaced-cell sets every bound starts from."""

from __future__ import annotations

from dataclasses import dataclass

from instances.cost import CostModel
from instances.geometry import Cell
from instances.instance import Instance


@dataclass(frozen=True)
class State:
    """A configuration ``tiles``, the robot cell and the load.

    While ``carrying``, ``tiles`` holds the n − 1 tiles on the grid (the
    carried tile is not in it); the robot always stands on a tile.
    """

    tiles: frozenset[Cell]
    robot: Cell
    carrying: bool = False

    @classmethod
    def initial(cls, instance: Instance) -> State:
        """The instance's start state ``(S, r0, not carrying)``."""
        return cls(frozenset(instance.start), instance.robot, False)

    def is_goal(self, instance: Instance) -> bool:
        return not self.carrying and self.tiles == instance.target


def resolve(instance: Instance, state: State | None,
            cost: CostModel | None) -> tuple[State, CostModel]:
    """Defaults: the start state and the unit cost model."""
    if state is None:
        state = State.initial(instance)
    if cost is None:
        cost = CostModel.unit()
    return state, cost


def out_in(instance: Instance, state: State) -> tuple[list[Cell],
                                                      list[Cell]]:
    """``Out = C ∖ T`` and ``In = T ∖ C``, each sorted by ``(y, x)``.

    Not carrying, ``|Out| = |In|``; carrying, ``|In| = |Out| + 1``.
    """
    target = instance.target
    tiles = state.tiles
    out = sorted((c for c in tiles if c not in target),
                 key=lambda c: (c[1], c[0]))
    inn = sorted((c for c in target if c not in tiles),
                 key=lambda c: (c[1], c[0]))
    return out, inn
