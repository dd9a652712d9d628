"""A deliberately simple reference checker for the tests.

It shares no code with :mod:`instances.verify`: cells are plain tuples,
the configuration is a :class:`networkx.Graph` and connectivity after a
pickup is :func:`networkx.is_connected` on the whole graph. It is slow
(O(n) per pickup) and meant for small shapes only.

The order in which one operation's faults are reported is the model's
(and ``instances.verify``'s): adjacency first; a pickup then checks the
load, the occupancy and connectivity; a dropoff the load, the occupancy
and obstacles. Reasons are short codes (:data:`CODES`), which the tests
map onto the verifier's texts.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import networkx as nx

Cell = tuple[int, int]

#: Reason codes and a phrase the verifier's reason must contain.
CODES = {
    "robot": "robot",
    "malformed": "malformed operation",
    "range": "out of range",
    "adjacent": "not adjacent",
    "move_empty_cell": "move onto empty cell",
    "pickup_carrying": "while carrying",
    "pickup_empty_cell": "pickup of empty cell",
    "cut": "cut tile",
    "dropoff_not_carrying": "while not carrying",
    "dropoff_on_tile": "dropoff on a tile",
    "dropoff_on_obstacle": "obstacle",
    "kind": "unknown operation kind",
    "ends_carrying": "ends while carrying",
    "shape": "final shape differs",
}


def nbrs(c: Cell) -> list[Cell]:
    x, y = c
    return [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]


def grid_graph(cells: Iterable[Cell]) -> nx.Graph:
    """The 4-adjacency graph of a cell set."""
    g = nx.Graph()
    cells = set(cells)
    g.add_nodes_from(cells)
    for c in cells:
        for d in nbrs(c):
            if d in cells:
                g.add_edge(c, d)
    return g


@dataclass
class State:
    """The simulated world before one operation."""

    tiles: set[Cell]
    robot: Cell
    carrying: bool = False
    source: Cell | None = None


@dataclass
class Outcome:
    ok: bool
    index: int | None = None
    code: str | None = None
    counters: dict[str, int] = field(default_factory=dict)


def _is_int(v: object) -> bool:
    return isinstance(v, int)


def check(start: Iterable[Cell], target: Iterable[Cell], robot: Cell,
          ops: Sequence, schedule_robot: object | None = None,
          obstacles: Iterable[Cell] = ()) -> Outcome:
    """Replay ``ops`` from ``start`` (robot at ``robot``) and compare with
    ``target``. ``schedule_robot`` is the schedule's claimed start (the
    instance's by default)."""
    if schedule_robot is not None and tuple(schedule_robot) != robot:
        return Outcome(False, 0, "robot")
    g = grid_graph(start)
    blocked = set(obstacles)
    r = robot
    carrying = False
    src: Cell | None = None
    me = ml = pk = dp = disp = 0
    for i, op in enumerate(ops):
        if not isinstance(op, (list, tuple)) or len(op) != 3:
            return Outcome(False, i, "malformed")
        kind, x, y = op
        if not (_is_int(x) and _is_int(y)):
            return Outcome(False, i, "malformed")
        if not -(2 ** 30) <= y < 2 ** 30:
            return Outcome(False, i, "range")
        c = (x, y)
        if abs(c[0] - r[0]) + abs(c[1] - r[1]) != 1:
            return Outcome(False, i, "adjacent")
        if kind == "move":
            if c not in g:
                return Outcome(False, i, "move_empty_cell")
            r = c
            if carrying:
                ml += 1
            else:
                me += 1
        elif kind == "pickup":
            if carrying:
                return Outcome(False, i, "pickup_carrying")
            if c not in g:
                return Outcome(False, i, "pickup_empty_cell")
            g.remove_node(c)
            if not nx.is_connected(g):
                return Outcome(False, i, "cut")
            carrying, src = True, c
            pk += 1
        elif kind == "dropoff":
            if not carrying:
                return Outcome(False, i, "dropoff_not_carrying")
            if c in g:
                return Outcome(False, i, "dropoff_on_tile")
            if c in blocked:
                return Outcome(False, i, "dropoff_on_obstacle")
            g.add_node(c)
            g.add_edges_from((c, d) for d in nbrs(c) if d in g)
            carrying = False
            disp += abs(src[0] - x) + abs(src[1] - y)
            dp += 1
        else:
            return Outcome(False, i, "kind")
    if carrying:
        return Outcome(False, len(ops), "ends_carrying")
    if set(g.nodes) != set(target):
        return Outcome(False, len(ops), "shape")
    return Outcome(True, counters={
        "move_empty": me, "move_loaded": ml, "pickup": pk, "dropoff": dp,
        "makespan": me + ml + pk + dp, "pairs": dp,
        "tile_displacement": disp})


def states(start: Iterable[Cell], robot: Cell,
           ops: Sequence) -> list[State]:
    """The state before each of the (assumed legal) ``ops``, plus the
    final state."""
    tiles = set(start)
    r, carrying, src = robot, False, None
    out = []
    for kind, x, y in ops:
        out.append(State(set(tiles), r, carrying, src))
        if kind == "move":
            r = (x, y)
        elif kind == "pickup":
            tiles.discard((x, y))
            carrying, src = True, (x, y)
        else:
            tiles.add((x, y))
            carrying, src = False, None
    out.append(State(set(tiles), r, carrying, src))
    return out


def cut_tiles(tiles: set[Cell]) -> set[Cell]:
    """Tiles whose removal disconnects the rest (networkx)."""
    if len(tiles) <= 1:
        return set(tiles)
    return set(nx.articulation_points(grid_graph(tiles)))


def legal_ops(s: State, obstacles: set[Cell] = frozenset()) -> list:
    """Every legal next operation in state ``s`` (moves, and pickups of
    non-cut tiles or dropoffs on free cells)."""
    out = [("move", *c) for c in nbrs(s.robot) if c in s.tiles]
    if s.carrying:
        out += [("dropoff", *c) for c in nbrs(s.robot)
                if c not in s.tiles and c not in obstacles]
    else:
        cuts = cut_tiles(s.tiles)
        out += [("pickup", *c) for c in nbrs(s.robot)
                if c in s.tiles and c not in cuts]
    return out


def random_legal_schedule(start: set[Cell], robot: Cell, length: int,
                          rng, p_manip: float = 0.5,
                          obstacles: set[Cell] = frozenset()) -> list:
    """A random legal operation sequence of about ``length`` operations
    that ends not carrying: a random walk with random legal pickups and
    dropoffs (chosen with probability ``p_manip`` when available)."""
    tiles, r = set(start), robot
    carrying = False
    ops: list = []
    guard = 0
    while len(ops) < length or carrying:
        guard += 1
        if guard > 20 * length + 200:
            raise RuntimeError("random walk did not put its tile down")
        s = State(tiles, r, carrying)
        legal = legal_ops(s, obstacles)
        manip = [o for o in legal if o[0] != "move"]
        moves = [o for o in legal if o[0] == "move"]
        if manip and (not moves or rng.random() < p_manip
                      or (carrying and len(ops) >= length)):
            op = rng.choice(manip)
        elif moves:
            op = rng.choice(moves)
        else:  # isolated robot (n = 1): nothing to do
            break
        kind, x, y = op
        if kind == "move":
            r = (x, y)
        elif kind == "pickup":
            tiles.discard((x, y))
            carrying = True
        else:
            tiles.add((x, y))
            carrying = False
        ops.append(op)
    return ops


def final_tiles(start: Iterable[Cell], ops: Sequence) -> set[Cell]:
    tiles = set(start)
    for kind, x, y in ops:
        if kind == "pickup":
            tiles.discard((x, y))
        elif kind == "dropoff":
            tiles.add((x, y))
    return tiles
