"""ASCII maps (MODEL.md §3): ``.`` empty, ``S`` start only, ``T`` target
only, ``B`` both, ``R`` the robot's start tile, ``#`` an obstacle.
The top row comes first; the bottom-left character is cell (0, 0) when
parsing."""

from __future__ import annotations

from instances.geometry import Cell, bounding_box
from instances.instance import Instance, InstanceError


def render(instance: Instance, tiles: set[Cell] | None = None,
           robot: Cell | None = None) -> str:
    """Draw an instance; with ``tiles``/``robot``, a mid-schedule state
    (``S`` then marks a current tile off the target)."""
    cur = set(instance.start) if tiles is None else set(tiles)
    rob = instance.robot if robot is None else robot
    tgt = instance.target
    cells = cur | tgt | set(instance.obstacles)
    x0, y0, x1, y1 = bounding_box(cells)
    rows = []
    for y in range(y1, y0 - 1, -1):
        row = []
        for x in range(x0, x1 + 1):
            c = (x, y)
            if c == rob:
                row.append("R")
            elif c in instance.obstacles:
                row.append("#")
            elif c in cur and c in tgt:
                row.append("B")
            elif c in cur:
                row.append("S")
            elif c in tgt:
                row.append("T")
            else:
                row.append(".")
        rows.append("".join(row))
    return "\n".join(rows)


def parse(text: str, name: str = "") -> Instance:
    """Parse an ASCII map into an :class:`Instance`.

    ``R`` stands for ``S`` or ``B``: it is taken as a target cell too
    exactly when the map's target would otherwise have one tile fewer
    than its start (``|S| = |T|`` decides it)."""
    lines = [ln.rstrip() for ln in text.strip("\n").splitlines()]
    if not lines:
        raise InstanceError("empty ASCII map")
    start, target, obstacles = [], [], []
    robot = None
    h = len(lines)
    for row, line in enumerate(lines):
        y = h - 1 - row
        for x, ch in enumerate(line):
            c = (x, y)
            if ch == ".":
                continue
            if ch in "SBR":
                start.append(c)
            if ch in "TB":
                target.append(c)
            if ch == "R":
                if robot is not None:
                    raise InstanceError("ASCII map has more than one robot")
                robot = c
            if ch == "#":
                obstacles.append(c)
            if ch not in ".SBTR#":
                raise InstanceError(f"unknown map character {ch!r}")
    if robot is not None and len(target) == len(start) - 1:
        target.append(robot)
    return Instance(frozenset(start), frozenset(target), robot, name,
                    frozenset(obstacles))
