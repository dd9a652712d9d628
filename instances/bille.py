"""The Bill-E gait model (MODEL.md §2, ALGORITHMS.md §8): poses, primitives,
hardware rules, the gait verifier and the abstract → gait converter.

The inchworm robot stands with a back foot ``b`` and a front foot ``f`` on
two adjacent tiles; its heading is ``h = f − b`` and the gripper sits on the
front foot. The primitives (exactly MODEL.md §2's table;
``R_cw(x, y) = (y, −x)``, ``R_ccw(x, y) = (−y, x)``):

==============  =====================  ==================
primitive       new (back, front)      needs a tile at
==============  =====================  ==================
forward         (f, f+h)               f+h
backward        (b−h, b)               b−h
front_cw/ccw    (b, b+R(h))            b+R(h)
forward_cw/ccw  (f, f+R(h))            f+R(h)
turn_cw/ccw     (b, b−h)               b−h
pickup          unchanged, lifts q     q; C∖{q} connected
dropoff         unchanged, fills q     q empty
==============  =====================  ==================

Handling cells (:class:`BilleRules`): with ``reach="sides"`` (default) an
unassisted pickup/dropoff handles ``q ∈ {f+h, f+R_cw(h), f+R_ccw(h)}``,
with ``reach="front"`` only ``q = f+h``. ``front_clear`` forbids handling
``q`` while ``q+h`` holds a tile; a location with ≥ 2 occupied neighbours
other than ``f`` is *hard* — counted, forbidden under ``max_neighbours``.
With ``assist`` (default on) an *assisted* pickup/dropoff
(``assisted_pickup`` / ``assisted_dropoff``) handles any cell adjacent to
``f`` other than ``b``, ignores ``front_clear`` and ``max_neighbours``
(a person does it, so it is never counted as hard) and weighs
``assist_cost``.

A primitive is a name, or for handling a ``(name, cell)`` pair (JSON
``["pickup", [x, y]]``); a bare ``"pickup"``/``"dropoff"`` means
``q = f+h``; assisted ones must name their cell. While carrying, the
carried tile is not a tile.

Facts used by the bounds and tests [P] (proved in the docstrings of
:func:`trip_lower_bound` and :func:`chain_bound`): every locomotion primitive
moves the pose's midpoint ``(b+f)/2`` by exactly 1 in L1, every handling
cell lies at L1 distance 1.5 from it, and a trip over ``d ≥ 1`` cells needs
≥ ``max(0, d − 3)`` locomotion primitives between its pickup and dropoff
(≥ 1 unless both cells touch the front foot, i.e. ``d = 2`` with side
handling).
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import time
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from instances.config import is_connected
from instances.geometry import Cell, neighbours
from instances.instance import Instance, InstanceError, as_cell
from instances.result import Status
from instances.schedule import Schedule
from instances.verify import verify

FORWARD, BACKWARD = "forward", "backward"
FRONT_CW, FRONT_CCW = "front_cw", "front_ccw"
FORWARD_CW, FORWARD_CCW = "forward_cw", "forward_ccw"
TURN_CW, TURN_CCW = "turn_cw", "turn_ccw"
PICKUP, DROPOFF = "pickup", "dropoff"
ASSISTED_PICKUP, ASSISTED_DROPOFF = "assisted_pickup", "assisted_dropoff"

#: The eight locomotion primitives, in the (deterministic) search order.
LOCOMOTION: tuple[str, ...] = (FORWARD, BACKWARD, FRONT_CW, FRONT_CCW,
                               FORWARD_CW, FORWARD_CCW, TURN_CW, TURN_CCW)
#: The ten unassisted primitives (the keys ``weights`` may set).
PRIMITIVES: tuple[str, ...] = (*LOCOMOTION, PICKUP, DROPOFF)
#: The two assisted handling primitives (they weigh ``assist_cost``).
ASSISTED: tuple[str, ...] = (ASSISTED_PICKUP, ASSISTED_DROPOFF)
#: Every primitive name.
ALL_PRIMITIVES: tuple[str, ...] = (*PRIMITIVES, *ASSISTED)
#: Handling names and whether they are pickups.
HANDLING: dict[str, bool] = {PICKUP: True, DROPOFF: False,
                             ASSISTED_PICKUP: True, ASSISTED_DROPOFF: False}
REACHES = ("sides", "front")

#: A primitive: a name, or ``(name, cell)`` for a handling primitive.
Prim = str | tuple[str, Cell]


def prim_name(prim: Prim) -> str:
    """The name of a primitive token."""
    return prim if isinstance(prim, str) else prim[0]


def r_cw(h: Cell) -> Cell:
    """Rotate a heading by 90° clockwise: ``(x, y) ↦ (y, −x)``."""
    return (h[1], -h[0])


def r_ccw(h: Cell) -> Cell:
    """Rotate a heading by 90° counter-clockwise: ``(x, y) ↦ (−y, x)``."""
    return (-h[1], h[0])


class Pose(NamedTuple):
    """Feet of the robot: ``back`` and ``front`` on adjacent cells."""

    back: Cell
    front: Cell

    @property
    def heading(self) -> Cell:
        return (self.front[0] - self.back[0], self.front[1] - self.back[1])

    @property
    def target(self) -> Cell:
        """The front gripper cell ``q = f + h``."""
        (bx, by), (fx, fy) = self.back, self.front
        return (2 * fx - bx, 2 * fy - by)

    def target_ahead(self) -> Cell:
        """The cell in front of the gripper cell, ``q + h`` (the
        ``front_clear`` cell)."""
        (bx, by), (fx, fy) = self.back, self.front
        return (3 * fx - 2 * bx, 3 * fy - 2 * by)

    def around(self) -> tuple[Cell, Cell, Cell]:
        """The three cells adjacent to the front foot other than the back
        foot: ``f+h, f+R_cw(h), f+R_ccw(h)`` (reach ``sides``, and where an
        assisted operation may handle)."""
        (bx, by), (fx, fy) = self.back, self.front
        hx, hy = fx - bx, fy - by
        return ((fx + hx, fy + hy), (fx + hy, fy - hx), (fx - hy, fy + hx))


def locomote(pose: Pose, prim: str) -> tuple[Pose, Cell]:
    """The pose after locomotion primitive ``prim`` and the cell where the
    moved foot lands (it needs a tile there). Raises ``ValueError`` for a
    non-locomotion name."""
    (bx, by), (fx, fy) = pose
    hx, hy = fx - bx, fy - by
    if prim == FORWARD:
        c = (fx + hx, fy + hy)
        return Pose(pose.front, c), c
    if prim == BACKWARD:
        c = (bx - hx, by - hy)
        return Pose(c, pose.back), c
    if prim in (TURN_CW, TURN_CCW):
        c = (bx - hx, by - hy)
        return Pose(pose.back, c), c
    if prim == FRONT_CW:
        c = (bx + hy, by - hx)
        return Pose(pose.back, c), c
    if prim == FRONT_CCW:
        c = (bx - hy, by + hx)
        return Pose(pose.back, c), c
    if prim == FORWARD_CW:
        c = (fx + hy, fy - hx)
        return Pose(pose.front, c), c
    if prim == FORWARD_CCW:
        c = (fx - hy, fy + hx)
        return Pose(pose.front, c), c
    raise ValueError(f"unknown locomotion primitive {prim!r}")


def _weight_ok(v: Any) -> bool:
    return (not isinstance(v, bool) and isinstance(v, (int, float))
            and math.isfinite(v) and v >= 0)


@dataclass(frozen=True)
class BilleRules:
    """Hardware rules and primitive weights of the gait model.

    Parameters
    ----------
    front_clear : bool
        Forbid an unassisted pickup/dropoff at ``q`` while a tile lies at
        ``q+h`` (on by default, MODEL.md §2).
    max_neighbours : bool
        Forbid *hard* locations (≥ 2 occupied neighbours besides ``f``);
        they are counted either way (unassisted operations only).
    weights : mapping primitive → non-negative float
        Missing primitives weigh 1. The gait makespan is the weighted sum.
    assist : bool
        Allow assisted pickups/dropoffs (default on; ``--no-assist``).
    assist_cost : float
        Weight of one assisted operation (default 10).
    reach : ``"sides"`` (default) or ``"front"``
        Cells an unassisted gripper handles: front, left and right of the
        front foot, or only ``f+h``.
    """

    front_clear: bool = True
    max_neighbours: bool = False
    weights: Mapping[str, float] = field(default_factory=dict)
    assist: bool = True
    assist_cost: float = 10.0
    reach: str = "sides"

    def __post_init__(self) -> None:
        w = dict(self.weights)
        for k, v in w.items():
            if k in ASSISTED:
                raise ValueError(f"{k} weighs assist_cost; do not set it in "
                                 "weights")
            if k not in PRIMITIVES:
                raise ValueError(f"unknown primitive {k!r} in weights")
            if not _weight_ok(v):
                raise ValueError(f"weight of {k} must be finite and >= 0")
        if not _weight_ok(self.assist_cost):
            raise ValueError("assist_cost must be finite and >= 0")
        if self.reach not in REACHES:
            raise ValueError(f"reach must be one of {', '.join(REACHES)}")
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "assist_cost", float(self.assist_cost))

    def weight(self, prim: str) -> float:
        if prim in ASSISTED:
            return self.assist_cost
        return self.weights.get(prim, 1.0)

    @property
    def is_unit(self) -> bool:
        return all(self.weight(p) == 1 for p in PRIMITIVES)

    @property
    def side_handling(self) -> bool:
        """Can a handling cell be beside the front foot (reach ``sides``
        or assists on)?"""
        return self.reach == "sides" or self.assist

    def min_weight(self) -> float:
        """The smallest weight of any primitive usable under these rules."""
        ws = [self.weight(p) for p in PRIMITIVES]
        if self.assist:
            ws.append(self.assist_cost)
        return min(ws)

    def to_dict(self) -> dict[str, Any]:
        return {"front_clear": self.front_clear,
                "max_neighbours": self.max_neighbours,
                "weights": dict(self.weights), "assist": self.assist,
                "assist_cost": self.assist_cost, "reach": self.reach}


def handling_check(tiles: Collection[Cell], pose: Pose, rules: BilleRules,
                   *, pickup: bool, obstacles: Collection[Cell] = (),
                   check_connected: bool = True, q: Cell | None = None,
                   assisted: bool = False) -> tuple[str | None, bool]:
    """Check a pickup (``pickup=True``) or dropoff at ``q`` (default the
    front cell ``f+h``) from ``pose``, assisted or not.

    ``tiles`` is the current configuration (the carried tile not in it).
    Returns ``(rule, hard)``: ``rule`` is ``None`` when legal, else a short
    code (``"reach"``, ``"assist_off"``, ``"empty"``, ``"occupied"``,
    ``"obstacle"``, ``"front_clear"``, ``"max_neighbours"``,
    ``"cut_tile"``); ``hard`` tells whether an unassisted ``q`` has ≥ 2
    occupied neighbours besides the front foot (always ``False`` for an
    assisted operation). The load state is the caller's business.
    """
    f = pose.front
    if q is None:
        q = pose.target
    around = pose.around()
    if assisted:
        if not rules.assist:
            return "assist_off", False
        if q not in around:
            return "reach", False
    elif q != around[0] and (rules.reach == "front" or q not in around):
        return "reach", False
    if pickup:
        if q not in tiles:
            return "empty", False
    else:
        if q in tiles:
            return "occupied", False
        if q in obstacles:
            return "obstacle", False
    hard = False
    if not assisted:
        hx, hy = pose.heading
        hard = sum(1 for c in neighbours(q) if c != f and c in tiles) >= 2
        if rules.front_clear and (q[0] + hx, q[1] + hy) in tiles:
            return "front_clear", hard
        if hard and rules.max_neighbours:
            return "max_neighbours", hard
    if pickup and check_connected:
        rest = set(tiles)
        rest.discard(q)
        if not is_connected(rest):
            return "cut_tile", hard
    return None, hard


def handling_token(name: str, q: Cell, pose: Pose) -> Prim:
    """The primitive token for handling ``q`` from ``pose``: a bare name
    for an unassisted operation at ``f+h``, else ``(name, q)``."""
    if name in (PICKUP, DROPOFF) and q == pose.target:
        return name
    return (name, q)


def handling_options(stand: Collection[Cell], tiles: Collection[Cell],
                     q: Cell, rules: BilleRules, *, pickup: bool,
                     obstacles: Collection[Cell] = ()
                     ) -> tuple[list[tuple[Pose, Prim, float]], list[str]]:
    """Every pose with both feet on ``stand`` that can handle ``q``, with
    the cheapest legal primitive token there and its weight.

    ``tiles`` is the configuration the rules look at (with ``q`` for a
    pickup). Connectivity is the caller's business. Returns
    ``(options, rules that blocked)``; poses in a fixed order (front foot
    +x, +y, −x, −y of ``q``, then back foot likewise).
    """
    out: list[tuple[Pose, Prim, float]] = []
    why: list[str] = []
    name, aname = (PICKUP, ASSISTED_PICKUP) if pickup else (DROPOFF,
                                                            ASSISTED_DROPOFF)
    w, wa = rules.weight(name), rules.assist_cost
    for f in neighbours(q):
        if f not in stand:
            continue
        for b in neighbours(f):
            if b == q or b not in stand:
                continue
            pose = Pose(b, f)
            best: tuple[Prim, float] | None = None
            rule, _hard = handling_check(tiles, pose, rules, pickup=pickup,
                                         obstacles=obstacles,
                                         check_connected=False, q=q)
            if rule is None:
                best = (handling_token(name, q, pose), w)
            elif rule != "reach":
                why.append(rule)
            if rules.assist and (best is None or wa < w) and handling_check(
                    tiles, pose, rules, pickup=pickup, obstacles=obstacles,
                    check_connected=False, q=q, assisted=True)[0] is None:
                best = ((aname, q), wa)
            if best is not None:
                out.append((pose, *best))
    return out, why


def default_pose(instance: Instance) -> Pose:
    """MODEL.md §2's start pose: ``instance.bille`` if given, else
    ``back = robot`` and ``front`` its first tile neighbour in the order
    +x, +y, −x, −y. Raises :class:`InstanceError` when the robot's tile
    has no tile neighbour (``n = 1``)."""
    if instance.bille is not None:
        return Pose(tuple(instance.bille["back"]),
                    tuple(instance.bille["front"]))
    r = instance.robot
    for c in neighbours(r):
        if c in instance.start:
            return Pose(r, c)
    raise InstanceError("Bill-E needs two adjacent start tiles to stand on "
                        "(n = 1)")


# ---------------------------------------------------------------- verifier
@dataclass
class GaitVerdict:
    """The gait verifier's answer.

    ``counters`` has one entry per primitive name plus ``locomotion``,
    ``primitives`` (total count), ``assists``, ``pairs``,
    ``hard_locations`` and ``tile_displacement``; ``gait_makespan`` is the
    weighted primitive sum (assisted ones weigh ``assist_cost``). On
    failure ``index`` is the 0-based index of the first illegal primitive
    (the number of primitives for end-of-sequence errors).
    """

    ok: bool
    counters: dict[str, int] = field(default_factory=dict)
    gait_makespan: float | None = None
    hard_locations: int = 0
    hard_cells: list[tuple[int, Cell]] = field(default_factory=list)
    index: int | None = None
    reason: str | None = None
    assisted: list[tuple[int, str, Cell]] = field(default_factory=list)

    @property
    def assists(self) -> int:
        return len(self.assisted)

    def to_dict(self) -> dict[str, Any]:
        if not self.ok:
            return {"valid": False, "index": self.index,
                    "reason": self.reason}
        return {"valid": True, "gait_makespan": self.gait_makespan,
                "hard_locations": self.hard_locations,
                "assists": self.assists,
                "assisted": [[i, k, list(c)] for i, k, c in self.assisted],
                "counters": dict(self.counters)}


def zero_counters() -> dict[str, int]:
    """The counters of the empty primitive sequence."""
    return dict.fromkeys((*ALL_PRIMITIVES, "locomotion", "primitives",
                          "assists", "pairs", "hard_locations",
                          "tile_displacement"), 0)


def _parse_token(prim: Any, pose: Pose) -> tuple[str, Cell | None, str]:
    """``(name, handling cell or None, error text or "")``."""
    if isinstance(prim, str):
        if prim in LOCOMOTION:
            return prim, None, ""
        if prim in (PICKUP, DROPOFF):
            return prim, pose.target, ""
        if prim in ASSISTED:
            return prim, None, f"{prim} must name its cell"
        return "", None, f"unknown primitive {prim!r}"
    if (isinstance(prim, (tuple, list)) and len(prim) == 2
            and isinstance(prim[0], str)):
        name = prim[0]
        if name not in HANDLING:
            return "", None, f"only pickups and dropoffs name a cell, not " \
                             f"{name!r}"
        try:
            q = as_cell(prim[1], f"{name} cell")
        except InstanceError as e:
            return "", None, str(e)
        return name, q, ""
    return "", None, f"unknown primitive {prim!r}"


def verify_gait(instance: Instance, back: Cell, front: Cell,
                primitives: Sequence[Prim], rules: BilleRules | None = None,
                *, strict_start: bool = True) -> GaitVerdict:
    """Replay a Bill-E primitive sequence and check every primitive.

    Parameters
    ----------
    instance : Instance
    back, front : Cell
        The start pose. With ``strict_start`` (default) it must be
        :func:`default_pose` of the instance; otherwise any two adjacent
        start tiles.
    primitives : sequence of primitive tokens (names, or ``(name, cell)``
        for pickups and dropoffs; see the module docstring)
    rules : BilleRules, default ``BilleRules()``

    Returns
    -------
    GaitVerdict
        Counters, weighted gait makespan, hard locations and the assisted
        operations ``(index, name, cell)``; or the index and reason of the
        first illegal primitive. The final shape must equal the target
        with the robot not carrying.
    """
    rules = rules or BilleRules()
    tiles = set(instance.start)
    prims = list(primitives)
    try:
        pose = Pose(as_cell(back, "bille back"), as_cell(front, "bille front"))
    except InstanceError as e:
        return GaitVerdict(False, index=0, reason=str(e))
    if not prims and instance.n == 1 and instance.start == instance.target:
        return GaitVerdict(True, zero_counters(), 0.0)
    if strict_start:
        try:
            want = default_pose(instance)
        except InstanceError as e:
            return GaitVerdict(False, index=0, reason=str(e))
        if pose != want:
            return GaitVerdict(False, index=0, reason=(
                f"start pose back {list(pose.back)} front {list(pose.front)}"
                f" is not the instance's pose back {list(want.back)} front "
                f"{list(want.front)}"))
    if pose.back not in tiles or pose.front not in tiles:
        return GaitVerdict(False, index=0,
                           reason="start feet must stand on start tiles")
    if pose.front not in neighbours(pose.back):
        return GaitVerdict(False, index=0,
                           reason="start feet must be on adjacent tiles")
    counts = dict.fromkeys(ALL_PRIMITIVES, 0)
    carrying: Cell | None = None
    hard: list[tuple[int, Cell]] = []
    assisted: list[tuple[int, str, Cell]] = []
    disp = 0
    total = 0.0

    def fail(i: int, why: str) -> GaitVerdict:
        return GaitVerdict(False, index=i, reason=why)

    for i, tok in enumerate(prims):
        prim, q, err = _parse_token(tok, pose)
        if err:
            return fail(i, err)
        if q is None:
            new, c = locomote(pose, prim)
            if c not in tiles:
                why = "the carried tile's cell" if c == carrying else ""
                return fail(i, f"{prim} needs a tile at {list(c)}"
                               + (f" ({why})" if why else ""))
            pose = new
        else:
            pick = HANDLING[prim]
            if pick and carrying is not None:
                return fail(i, f"{prim} {list(q)} while carrying a tile")
            if not pick and carrying is None:
                return fail(i, f"{prim} {list(q)} while not carrying")
            rule, is_hard = handling_check(
                tiles, pose, rules, pickup=pick, obstacles=instance.obstacles,
                q=q, assisted=prim in ASSISTED)
            if rule is not None:
                return fail(i, _rule_text(rule, prim, q, pose, rules))
            if is_hard:
                hard.append((i, q))
            if prim in ASSISTED:
                assisted.append((i, prim, q))
            if pick:
                tiles.remove(q)
                carrying = q
            else:
                tiles.add(q)
                disp += abs(q[0] - carrying[0]) + abs(q[1] - carrying[1])
                carrying = None
        counts[prim] += 1
        total += rules.weight(prim)
    n = len(prims)
    if carrying is not None:
        return fail(n, "sequence ends while carrying a tile")
    if tiles != set(instance.target):
        missing = len(instance.target - tiles)
        return fail(n, f"final shape differs from the target "
                       f"({missing} target cell(s) empty)")
    counters = dict(counts)
    counters["locomotion"] = sum(counts[p] for p in LOCOMOTION)
    counters["primitives"] = n
    counters["assists"] = len(assisted)
    counters["pairs"] = counts[DROPOFF] + counts[ASSISTED_DROPOFF]
    counters["hard_locations"] = len(hard)
    counters["tile_displacement"] = disp
    return GaitVerdict(True, counters, total, len(hard), hard,
                       assisted=assisted)


def _rule_text(rule: str, prim: str, q: Cell, pose: Pose,
               rules: BilleRules) -> str:
    h = list(pose.heading)
    front = [q[0] + h[0], q[1] + h[1]]
    where = ("any cell next to the front foot but the back foot"
             if prim in ASSISTED or rules.reach == "sides" else
             "only the cell in front of the front foot")
    return {
        "reach": f"{prim} at {list(q)} out of reach from back "
                 f"{list(pose.back)} front {list(pose.front)} ({where}; "
                 f"reach={rules.reach})",
        "assist_off": f"{prim} at {list(q)}: assisted operations are off "
                      "(--no-assist)",
        "empty": f"{prim} of empty cell {list(q)}",
        "occupied": f"{prim} on a tile at {list(q)}",
        "obstacle": f"{prim} on obstacle {list(q)}",
        "front_clear": f"{prim} at {list(q)} blocked by front_clear: a tile "
                       f"lies in front at {front}",
        "max_neighbours": f"{prim} at {list(q)} forbidden by max_neighbours:"
                          " >= 2 occupied neighbours besides the front foot",
        "cut_tile": f"{prim} of cut tile {list(q)} disconnects the "
                    "configuration",
    }[rule]


# ---------------------------------------------------------------- JSON
def token_to_json(prim: Prim) -> Any:
    """A primitive token as JSON: a name, or ``[name, [x, y]]``."""
    return prim if isinstance(prim, str) else [prim[0], list(prim[1])]


def to_dict(pose: Pose, primitives: Iterable[Prim]) -> dict[str, Any]:
    """The schedule's ``"bille"`` block of MODEL.md §3."""
    return {"back": list(pose.back), "front": list(pose.front),
            "primitives": [token_to_json(p) for p in primitives]}


def from_dict(d: Any) -> tuple[Pose, list[Prim]]:
    """Parse a ``"bille"`` block; raises :class:`InstanceError`."""
    if not isinstance(d, Mapping):
        raise InstanceError("bille must be an object")
    unknown = set(d) - {"back", "front", "primitives"}
    if unknown or not {"back", "front", "primitives"} <= set(d):
        raise InstanceError('bille must be {"back": [x,y], "front": [x,y], '
                            '"primitives": [...]}')
    back = as_cell(d["back"], "bille back")
    front = as_cell(d["front"], "bille front")
    prims = d["primitives"]
    if not isinstance(prims, list):
        raise InstanceError("bille primitives must be a list")
    out: list[Prim] = []
    for i, p in enumerate(prims):
        if isinstance(p, str) and p in ALL_PRIMITIVES:
            if p in ASSISTED:
                raise InstanceError(f"bille primitive {i}: {p} must name "
                                    f'its cell, ["{p}", [x, y]]')
            out.append(p)
        elif (isinstance(p, list) and len(p) == 2 and isinstance(p[0], str)
              and p[0] in HANDLING):
            out.append((p[0], as_cell(p[1], f"bille primitive {i} cell")))
        else:
            raise InstanceError(
                f"bille primitive {i} ({p!r}) must be one of "
                f"{', '.join(PRIMITIVES)} or [name, [x, y]] for "
                f"{', '.join(HANDLING)}")
    return Pose(back, front), out


# ---------------------------------------------------------------- search
def poses_facing(tiles: Collection[Cell], q: Cell) -> list[Pose]:
    """Poses with both feet on ``tiles`` whose gripper cell is ``q``
    (``f = q − h``, ``b = q − 2h``), in heading order +x, +y, −x, −y."""
    out = []
    for hx, hy in ((1, 0), (0, 1), (-1, 0), (0, -1)):
        f = (q[0] - hx, q[1] - hy)
        b = (q[0] - 2 * hx, q[1] - 2 * hy)
        if f in tiles and b in tiles:
            out.append(Pose(b, f))
    return out


def pose_distances(tiles: Collection[Cell], sources: Mapping[Pose, float],
                   rules: BilleRules, goals: Collection[Pose] | None = None
                   ) -> tuple[dict[Pose, float], dict[Pose, tuple]]:
    """Dijkstra over poses on ``tiles`` with locomotion edges.

    Returns ``(dist, parent)`` where ``parent[pose] = (prev, prim)`` or
    ``None`` at a source (keys are ``(back, front)`` tuples, equal to
    :class:`Pose`). Stops once every pose of ``goals`` is settled. The
    primitive table of :func:`locomote` is inlined (the converter's hot
    loop; tested against it).
    """
    dist: dict[Pose, float] = {}
    parent: dict[Pose, tuple | None] = {}
    heap: list = []
    best: dict[Pose, float] = {}
    tie = 0
    for p, d in sources.items():
        best[p] = d
        heap.append((d, tie, p, None))
        tie += 1
    heapq.heapify(heap)
    todo = set(goals) if goals is not None else None
    w = [rules.weight(p) for p in LOCOMOTION]
    names = LOCOMOTION
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        d, _t, pose, par = pop(heap)
        if pose in dist:
            continue
        dist[pose] = d
        parent[pose] = par
        if todo is not None:
            todo.discard(pose)
            if not todo:
                break
        (bx, by), (fx, fy) = b, f = pose
        hx, hy = fx - bx, fy - by
        back = (bx - hx, by - hy)
        for k, new in enumerate((
                (f, (fx + hx, fy + hy)),                # forward
                (back, b),                              # backward
                (b, (bx + hy, by - hx)),                # front_cw
                (b, (bx - hy, by + hx)),                # front_ccw
                (f, (fx + hy, fy - hx)),                # forward_cw
                (f, (fx - hy, fy + hx)),                # forward_ccw
                (b, back),                              # turn_cw
                (b, back))):                            # turn_ccw
            land = back if k == 1 else new[1]
            if land not in tiles or new in dist:
                continue
            nd = d + w[k]
            if nd < best.get(new, math.inf):
                best[new] = nd
                tie += 1
                push(heap, (nd, tie, new, (pose, names[k])))
    return dist, parent


def unwind(parent: Mapping[Pose, tuple | None], pose: Pose
           ) -> tuple[Pose, list[str]]:
    """Follow :func:`pose_distances` parents back to a source: returns
    ``(source, primitives from it to pose)``."""
    prims: list[str] = []
    while parent[pose] is not None:
        prev, prim = parent[pose]
        prims.append(prim)
        pose = prev
    prims.reverse()
    return Pose(*pose), prims


@dataclass
class TripPlan:
    """One trip's cheapest gait realisation for every reachable end pose.

    ``ends[pose] = (cost, source_pose, primitives)``: the cheapest total
    cost (source cost included) of reaching ``pose`` after the dropoff, the
    source pose it starts from and the primitives (pickup and dropoff
    included).
    """

    ends: dict[Pose, tuple[float, Pose, list[Prim]]]
    rule: str | None = None
    reason: str | None = None


def plan_trip(tiles: Collection[Cell], sources: Mapping[Pose, float],
              p: Cell, q: Cell, rules: BilleRules,
              obstacles: Collection[Cell] = (),
              layer0: tuple[dict, dict] | None = None) -> TripPlan:
    """The two-layer search of ALGORITHMS.md §8 for one trip ``p → q``.

    Layer 0: poses on ``tiles``; pickup edges (unassisted where the rules
    and ``reach`` allow, assisted where ``assist`` is on, the cheaper of
    the two per pose: :func:`handling_options`) lead to layer 1 (poses on
    ``tiles ∖ {p}``); goals are layer-1 poses that can drop at ``q``.
    Dijkstra with the primitive weights, multi-source with the given
    source costs, so chaining trips is an exact DP over the end poses of
    each trip. ``p`` must be removable (checked once by the caller).
    ``layer0`` may pass a precomputed ``pose_distances`` result for the
    same sources.
    """
    tiles = tiles if isinstance(tiles, (set, frozenset)) else set(tiles)
    rest = set(tiles)
    rest.discard(p)
    picks, pick_rules = handling_options(rest, tiles, p, rules, pickup=True)
    if not picks:
        if not pick_rules:
            return TripPlan({}, "no_pose", (
                f"no pose can reach the pickup cell {list(p)} (reach="
                f"{rules.reach}, assist={'on' if rules.assist else 'off'})"))
        rule = ("front_clear" if "front_clear" in pick_rules
                else "max_neighbours")
        return TripPlan({}, rule, _block_text(rule, "pickup", p))
    drops, drop_rules = handling_options(rest, rest, q, rules, pickup=False,
                                         obstacles=obstacles)
    if not drops:
        if not drop_rules:
            return TripPlan({}, "no_pose", (
                f"no pose can reach the dropoff cell {list(q)} after the "
                f"pickup (reach={rules.reach}, assist="
                f"{'on' if rules.assist else 'off'})"))
        rule = next(r for r in ("occupied", "obstacle", "front_clear",
                                "max_neighbours") if r in drop_rules)
        return TripPlan({}, rule, _block_text(rule, "dropoff", q))
    if layer0 is None:
        layer0 = pose_distances(tiles, sources, rules,
                                goals=[x[0] for x in picks])
    d0, par0 = layer0
    src1: dict[Pose, float] = {}
    pick_tok: dict[Pose, Prim] = {}
    for pose, tok, w in picks:
        if pose in d0:
            src1[pose] = d0[pose] + w
            pick_tok[pose] = tok
    if not src1:
        return TripPlan({}, "unreachable", (
            f"the feet cannot walk to any pose that can pick up {list(p)}"))
    d1, par1 = pose_distances(rest, src1, rules,
                              goals=[x[0] for x in drops])
    ends: dict[Pose, tuple[float, Pose, list[Prim]]] = {}
    for pose, tok, w in drops:
        if pose not in d1:
            continue
        mid, prims1 = unwind(par1, pose)
        src, prims0 = unwind(par0, mid)
        ends[pose] = (d1[pose] + w, src,
                      [*prims0, pick_tok[mid], *prims1, tok])
    if not ends:
        return TripPlan({}, "unreachable", (
            f"the feet cannot walk from a pose that picks up {list(p)} to "
            f"one that can drop at {list(q)}"))
    return TripPlan(ends)


def _block_text(rule: str, what: str, c: Cell) -> str:
    if rule == "front_clear":
        return (f"front_clear blocks the {what} at {list(c)}: every pose "
                "facing it has a tile in front of it")
    if rule == "max_neighbours":
        return (f"max_neighbours forbids the {what} at {list(c)} (hard "
                "location: >= 2 occupied neighbours besides the front foot)")
    return f"the {what} at {list(c)} is illegal ({rule})"


@dataclass
class ConvertResult:
    """Outcome of :func:`convert`.

    ``ok``: a gait sequence exists for the schedule's trips in order;
    ``primitives`` then starts from ``start`` and passes
    :func:`verify_gait`, and ``counters``/``gait_makespan`` come from that
    verifier. Otherwise ``trip`` is the 0-based index of the first trip
    that cannot be realised, ``trip_cells`` its (pickup, dropoff) cells,
    ``rule`` a short code (``no_pose``, ``front_clear``,
    ``max_neighbours``, ``unreachable``, ``abstract_invalid``, ...) and
    ``reason`` a sentence.
    """

    ok: bool
    primitives: list[Prim] = field(default_factory=list)
    start: Pose | None = None
    trip: int | None = None
    trip_cells: tuple[Cell, Cell] | None = None
    rule: str | None = None
    reason: str | None = None
    counters: dict[str, int] = field(default_factory=dict)
    gait_makespan: float | None = None
    hard_locations: int = 0
    trips: list[tuple[Cell, Cell]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        if not self.ok:
            return {"ok": False, "trip": self.trip,
                    "trip_cells": (None if self.trip_cells is None else
                                   [list(c) for c in self.trip_cells]),
                    "rule": self.rule, "reason": self.reason}
        return {"ok": True, "bille": to_dict(self.start, self.primitives),
                "gait_makespan": self.gait_makespan,
                "hard_locations": self.hard_locations,
                "assists": self.counters.get("assists", 0),
                "counters": dict(self.counters)}


def convert_trips(instance: Instance, trips: Sequence[tuple[Cell, Cell]],
                  rules: BilleRules | None = None,
                  start: Pose | None = None,
                  deadline: float | None = None,
                  prefix: bool = False) -> ConvertResult:
    """Cheapest gait sequence performing ``trips`` (pickup, dropoff cells)
    in order, from ``start`` (default :func:`default_pose`). Past
    ``deadline`` (a ``time.perf_counter()`` value, checked per trip) it
    stops with ``rule="time_limit"``; ``prefix=True`` drops the check that
    the trips end on the target (a first part of a plan).

    Exact: one multi-source two-layer Dijkstra per trip whose sources are
    the previous trip's end poses (≤ 12) with their costs, i.e. a DP over
    end poses, so the result is the cheapest over the *whole* sequence
    (primitives + ``assist_cost`` × assists), not per trip greedily;
    assisted operations appear only where they are cheaper or the only
    way. O(n log n) per trip (≤ 4n poses per layer, 8 successors each).
    With assists on, every trip of a valid abstract schedule has a
    handling pose (the abstract robot's cell as front foot, another tile
    neighbour of it as back foot), so a failure (``rule="unreachable"``)
    means the feet cannot walk between poses. The trips are validated
    first (pickup cell a removable tile, dropoff cell empty and not an
    obstacle, final shape = target).
    """
    rules = rules or BilleRules()
    trips = [(tuple(p), tuple(q)) for p, q in trips]
    tiles = set(instance.start)
    try:
        pose0 = start if start is not None else default_pose(instance)
    except InstanceError as e:
        if not trips and instance.start == instance.target:
            return ConvertResult(True, [], None, counters={},
                                 gait_makespan=0.0)
        return ConvertResult(False, rule="no_pose", reason=str(e),
                             trips=trips)
    sources: dict[Pose, float] = {pose0: 0.0}
    plans: list[TripPlan] = []
    for k, (p, q) in enumerate(trips):
        if deadline is not None and time.perf_counter() > deadline:
            return ConvertResult(False, start=pose0, trip=k,
                                 trip_cells=(p, q), rule="time_limit",
                                 reason=f"time limit reached at trip {k} of "
                                        f"{len(trips)}", trips=trips)
        bad = _abstract_check(tiles, p, q, instance.obstacles)
        if bad:
            return ConvertResult(False, start=pose0, trip=k,
                                 trip_cells=(p, q), rule="abstract_invalid",
                                 reason=bad, trips=trips)
        plan = plan_trip(tiles, sources, p, q, rules, instance.obstacles)
        if not plan.ends:
            return ConvertResult(False, start=pose0, trip=k,
                                 trip_cells=(p, q), rule=plan.rule,
                                 reason=f"trip {k} {list(p)} -> {list(q)}: "
                                        f"{plan.reason}", trips=trips)
        plans.append(plan)
        sources = {pose: v[0] for pose, v in plan.ends.items()}
        tiles.discard(p)
        tiles.add(q)
    if not prefix and tiles != set(instance.target):
        return ConvertResult(False, start=pose0, rule="abstract_invalid",
                             reason="the trips do not produce the target",
                             trips=trips)
    prims: list[str] = []
    if plans:
        pose = min(sources, key=lambda s: (sources[s], s))
        chunks = []
        for plan in reversed(plans):
            _c, src, seq = plan.ends[pose]
            chunks.append(seq)
            pose = src
        for seq in reversed(chunks):
            prims.extend(seq)
    check = (dataclasses.replace(instance, target=frozenset(tiles))
             if prefix else instance)
    v = verify_gait(check, pose0.back, pose0.front, prims, rules,
                    strict_start=start is None)
    if not v.ok:  # pragma: no cover - would be a bug in the search
        return ConvertResult(False, prims, pose0, rule="internal",
                             reason=f"internal error: primitive {v.index}: "
                                    f"{v.reason}", trips=trips)
    return ConvertResult(True, prims, pose0, counters=v.counters,
                         gait_makespan=v.gait_makespan,
                         hard_locations=v.hard_locations, trips=trips)


def _abstract_check(tiles: set[Cell], p: Cell, q: Cell,
                    obstacles: Collection[Cell]) -> str | None:
    if p not in tiles:
        return f"pickup of empty cell {list(p)}"
    rest = tiles - {p}
    if not is_connected(rest):
        return f"pickup of cut tile {list(p)}"
    if q in rest:
        return f"dropoff on a tile at {list(q)}"
    if q in obstacles:
        return f"dropoff on obstacle {list(q)}"
    return None


def convert(instance: Instance, schedule: Schedule,
            rules: BilleRules | None = None,
            deadline: float | None = None) -> ConvertResult:
    """Convert an abstract schedule into the cheapest Bill-E primitive
    sequence with the same pickups and dropoffs in the same order
    (ALGORITHMS.md §8). The abstract walks are dropped; the schedule is
    replayed by the independent verifier first. See :func:`convert_trips`.
    """
    v = verify(instance, schedule)
    if not v.ok:
        return ConvertResult(False, rule="abstract_invalid", reason=(
            f"abstract schedule invalid at operation {v.index}: "
            f"{v.reason}"))
    return convert_trips(instance, schedule.trips(), rules,
                         deadline=deadline)


# ---------------------------------------------------------------- bounds
def trip_lower_bound(d: int, side: bool = False) -> int:
    """Fewest primitives of one trip over ``d = |p − q|₁`` [P]:
    ``0`` if ``d = 0``; else ``max(3, d − 1)``, except ``2`` at ``d = 2``
    when ``side`` (a handling cell may lie beside the front foot: reach
    ``sides`` or assists on).

    *Proof.* Each locomotion primitive moves the midpoint ``m = (b+f)/2``
    by exactly 1 in L1 (check the table: forward/backward move it by
    ``h``; a front swing by ``(R(h) − h)/2``; forward+swing by
    ``(h + R(h))/2``; a turn by ``−h``). Every cell a pickup or dropoff may
    handle (``f+h`` or ``f+R(h)``) lies at L1 distance exactly 1.5 from
    ``m`` (``|1.5h|`` or ``|R(h) + h/2|``), so ≥ ``d − 3`` locomotion
    primitives lie between the pickup and the dropoff. With none, both
    cells are handling cells of one pose: the same cell (front only, or
    ``d = 0``) or two neighbours of ``f`` (``d = 2``); so ``d ≠ 2`` (or
    front-only handling) needs ≥ 1. This is at least §8's front-foot
    bound ``2 + ⌈(d−2)/2⌉``.
    """
    if d == 0:
        return 0
    if side and d == 2:
        return 2
    return max(3, d - 1)


def chain_bound(d: int, side: bool = False) -> int:
    """A lower bound on the primitives with which *any* chain of trips
    (tile relays) carries one tile ``d`` cells [P]; 0 at ``d = 0``.

    Front only: ``min_{k ≥ 1} max(3k, d − k)``. A chain of k trips with
    lengths ``d_i ≥ 1``, ``Σ d_i ≥ d`` (triangle inequality), costs
    ``Σ max(3, d_i − 1) ≥ max(3k, d − k)``. This closure is
    non-decreasing and subadditive. ``trip_lower_bound`` itself is *not*
    a metric (two trips of 10 cost ≥ 18 < 19 for one of 20): relays are
    cheaper per cell.

    With ``side``: one trip costs ≥ ``trip_lower_bound(d, True)``; k ≥ 2
    trips cost ≥ ``2k + max(⌈(d − 2k)⁺/2⌉, d − 3k)``: a trip without a
    step moves its tile ≤ 2 cells (the three handling cells of a pose are
    pairwise 2 apart), one with ``ℓ ≥ 1`` steps ≤ ``3 + ℓ``, so ``b``
    stepping trips among k need ``max(b, d − 2k − b)`` steps, minimised
    over ``b``; the minimum of the two cases. The matching argument
    (:mod:`lower_bounds.gait`) needs only that every chain from ``s`` to
    ``t`` costs ≥ this value.
    """
    if d <= 0:
        return 0
    if not side:
        k0 = max(1, d // 4)
        return min(max(3 * k, d - k) for k in (k0, k0 + 1) if k >= 1)
    multi = min(2 * k + max(-(-max(0, d - 2 * k) // 2), d - 3 * k)
                for k in range(2, d + 1)) if d >= 2 else d + 2
    return min(trip_lower_bound(d, True), multi)


def carry_bound(m2: Cell, t: Cell, side: bool = False) -> int:
    """Fewest primitives to finish a carried tile's chain at ``t`` from a
    pose with doubled midpoint ``m2 = b + f`` (so ``m = m2/2``) [P].

    The first dropoff at ``q₁`` needs ≥ ``max(0, |m − q₁| − 1.5)``
    locomotion primitives plus the dropoff (every handling cell lies 1.5
    from the midpoint), then the chain ``q₁ → t`` costs ≥
    ``chain_bound``. With ``D = max(0, |m − t| − 1.5)`` (an integer) and
    ``d₂ = |q₁ − t|`` the total is ≥ ``1 + max(0, D − d₂) +
    chain_bound(d₂)``, minimised over ``d₂``; ``d₂ > D + 2`` never helps
    (``chain_bound`` is non-decreasing from ``d = 2`` on).
    """
    dd = abs(m2[0] - 2 * t[0]) + abs(m2[1] - 2 * t[1])  # 2|m − t|, odd
    d = max(0, (dd - 3) // 2)
    if not side:
        return 1 + min(d, chain_bound(d))
    return 1 + min(max(0, d - e) + chain_bound(e, True)
                   for e in range(d + 3))


@dataclass
class BilleSolveResult:
    """Outcome of a gait-aware algorithm (exact A* or the gait planner).

    ``primitives`` start from ``start`` and pass :func:`verify_gait`
    whenever ``status`` is ``optimal``/``feasible``; ``cost`` is their
    weighted sum and ``counters`` the verifier's counters (never the
    planner's). ``lower_bound`` is a proven bound under the same weights.
    ``trips`` are the (pickup, dropoff) cells in order.
    """

    algorithm: str
    instance: str
    status: Status
    primitives: list[Prim] | None = None
    start: Pose | None = None
    cost: float | None = None
    lower_bound: float | None = None
    counters: dict[str, int] | None = None
    trips: list[tuple[Cell, Cell]] = field(default_factory=list)
    runtime_s: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def optimal(self) -> bool:
        return self.status == Status.OPTIMAL

    @property
    def has_schedule(self) -> bool:
        return self.primitives is not None

    def refuse(self, instance: Instance, rules: BilleRules | None, *,
               no_pose: Status = Status.FAILED, prefix: str = "no_pose: ",
               certificate: bool = True) -> bool:
        """Set :attr:`start` to the default pose; ``True`` (with
        ``status`` and ``meta["reason"]`` set) when there is none
        (``no_pose``, reason ``prefix`` + why) or, with ``certificate``,
        when :func:`infeasibility_certificate` proves the instance
        unsolvable (``infeasible``, reason ``gait_infeasible: …``)."""
        try:
            self.start = default_pose(instance)
        except InstanceError as e:
            self.status = no_pose
            self.meta["reason"] = f"{prefix}{e}"
            return True
        cert = (infeasibility_certificate(instance, rules)
                if certificate else None)
        if cert is not None:
            self.status = Status.INFEASIBLE
            self.meta["reason"] = f"gait_infeasible: {cert}"
            return True
        return False


def trips_of(pose: Pose, primitives: Iterable[Prim]
             ) -> list[tuple[Cell, Cell]]:
    """The (pickup, dropoff) cells of a primitive sequence from ``pose``
    (no legality check)."""
    out = []
    src: Cell | None = None
    for tok in primitives:
        name, q, err = _parse_token(tok, pose)
        if err:
            continue
        if q is None:
            pose = locomote(pose, name)[0]
        elif HANDLING[name]:
            src = q
        elif src is not None:
            out.append((src, q))
            src = None
    return out


def infeasibility_certificate(instance: Instance,
                              rules: BilleRules | None = None
                              ) -> str | None:
    """A cheap proof that no primitive sequence solves ``instance`` [P],
    or ``None`` when these necessary conditions hold:

    - *first pickup*: some removable start tile ``p`` can be picked up
      under ``rules`` (reach, assists) from a pose reachable from the start
      pose by locomotion on S (nothing changes before the first pickup);
    - *last dropoff*: the last handling primitive is a dropoff producing T,
      so some ``q ∈ T`` with ``T ∖ {q}`` connected has a pose on
      ``T ∖ {q}`` that may drop at ``q`` under ``rules``.

    Only meaningful when ``S ≠ T``.
    """
    rules = rules or BilleRules()
    if instance.start == instance.target:
        return None
    try:
        pose0 = default_pose(instance)
    except InstanceError as e:
        return str(e)
    start = set(instance.start)
    dist, _par = pose_distances(start, {pose0: 0.0}, rules)
    first = False
    for key in dist:
        pose = Pose(*key)
        for p in pose.around():
            if p in start and any(
                    handling_check(start, pose, rules, pickup=True, q=p,
                                   assisted=a)[0] is None
                    for a in (False, True)):
                first = True
                break
        if first:
            break
    if not first:
        return ("no first pickup: no start tile can be lifted from a pose "
                "reachable from the start pose")
    target = set(instance.target)
    for q in target:
        rest = target - {q}
        if not is_connected(rest):
            continue
        if handling_options(rest, rest, q, rules, pickup=False,
                            obstacles=instance.obstacles)[0]:
            return None
    return ("no last dropoff: no target cell q can be filled last (no pose "
            "on T minus q may drop at q under the rules)")
