"""Pictures and animations of instances and schedules (matplotlib).

Every drawing function takes ``ax=None`` and returns the Axes; nothing here
calls ``plt.show()``. Writing files (pictures, GIFs, the HTML player) is
:func:`experiments.animate.save`; this module imports nothing of
``experiments`` (``animate → plots``, one way).
"""

from __future__ import annotations

from collections.abc import Iterator

from instances.geometry import Cell, bounding_box
from instances.instance import Instance
from instances.schedule import Schedule

START_COLOR = "#e0584f"
TARGET_COLOR = "#4f6fe0"
BOTH_COLOR = "#9b59b6"


def states(inst: Instance, sched: Schedule | None
           ) -> Iterator[tuple[set[Cell], Cell, bool]]:
    """Yield ``(tiles, robot, carrying)`` before the first and after every
    operation. The schedule must already be verified."""
    tiles = set(inst.start)
    robot = inst.robot
    carrying = False
    yield set(tiles), robot, carrying
    if sched is None:
        return
    for kind, x, y in sched.operations:
        c = (x, y)
        if kind == "move":
            robot = c
        elif kind == "pickup":
            tiles.discard(c)
            carrying = True
        else:
            tiles.add(c)
            carrying = False
        yield set(tiles), robot, carrying


def replay(inst: Instance, sched: Schedule) -> tuple[set[Cell], Cell]:
    """Final tiles and robot cell of a (verified) schedule."""
    *_, last = states(inst, sched)
    return last[0], last[1]


def draw_state(inst: Instance, tiles: set[Cell] | None = None,
               robot: Cell | None = None, carrying: bool = False,
               ax=None, title: str | None = None, extent=None):
    """Draw current tiles (red; purple where on target), target outline
    (blue) and the robot (black dot, ring when carrying)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    if ax is None:
        _fig, ax = plt.subplots(figsize=(6, 6))
    tiles = set(inst.start) if tiles is None else tiles
    robot = inst.robot if robot is None else robot
    for x, y in inst.target:
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, fill=False,
                               edgecolor=TARGET_COLOR, lw=1.5))
    for x, y in tiles:
        color = BOTH_COLOR if (x, y) in inst.target else START_COLOR
        ax.add_patch(Rectangle((x - 0.45, y - 0.45), 0.9, 0.9,
                               facecolor=color, edgecolor="none",
                               alpha=0.85))
    for x, y in inst.obstacles:
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, facecolor="#333",
                               hatch="xx"))
    ax.plot([robot[0]], [robot[1]], "o", color="black",
            ms=8 if not carrying else 11,
            mfc="black" if not carrying else "yellow")
    if extent is None:
        extent = bounding_box(set(inst.start) | set(inst.target)
                              | set(inst.obstacles))
    x0, y0, x1, y1 = extent
    ax.set_xlim(x0 - 1, x1 + 1)
    ax.set_ylim(y0 - 1, y1 + 1)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title)
    return ax


def draw_pose(back: Cell, front: Cell, ax, carrying: bool = False):
    """Draw Bill-E's two feet (back: square, front: circle with the
    gripper) and its heading (arrow from back to front and beyond)."""
    bx, by = back
    fx, fy = front
    hx, hy = fx - bx, fy - by
    ax.plot([bx], [by], "s", color="black", ms=9)
    ax.plot([fx], [fy], "o", color="black", ms=9,
            mfc="yellow" if carrying else "black")
    ax.annotate("", xy=(fx + 0.45 * hx, fy + 0.45 * hy), xytext=(bx, by),
                arrowprops={"arrowstyle": "->", "color": "black",
                            "lw": 1.8})
    return ax


def _extent(inst: Instance, sched: Schedule | None):
    cells = set(inst.start) | set(inst.target) | set(inst.obstacles)
    if sched is not None:
        cells |= {(x, y) for _k, x, y in sched.operations}
    return bounding_box(cells)
