"""The reconfiguration instance: start S, target T, robot start r0."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from instances.config import is_connected
from instances.geometry import Cell, manhattan, neighbours

#: Coordinates must lie in ±COORD_LIMIT (the verifier packs cells in ints).
COORD_LIMIT = 1 << 30


class InstanceError(ValueError):
    """An instance (or schedule) is malformed; the message is one line."""


def as_cell(value: Any, what: str = "cell") -> Cell:
    """Validate one ``[x, y]`` integer pair (JSON booleans/floats rejected)."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise InstanceError(f"{what} must be an [x, y] pair, got {value!r}")
    x, y = value
    for v in (x, y):
        if isinstance(v, bool) or not isinstance(v, int):
            raise InstanceError(
                f"{what} coordinates must be integers, got {value!r}")
        if abs(v) >= COORD_LIMIT:
            raise InstanceError(f"{what} coordinate out of range: {value!r}")
    return (x, y)


def as_cells(values: Any, what: str) -> frozenset[Cell]:
    """Validate a list of cells without duplicates."""
    if not isinstance(values, (list, tuple, set, frozenset)):
        raise InstanceError(f"{what} must be a list of [x, y] cells")
    cells = [as_cell(v, f"{what} cell") for v in values]
    out = frozenset(cells)
    if len(out) != len(cells):
        seen: set[Cell] = set()
        dup = next(c for c in cells if c in seen or seen.add(c))
        raise InstanceError(f"{what} has duplicate cell {list(dup)}")
    return out


def default_robot(start: Iterable[Cell], target: Iterable[Cell]) -> Cell:
    """MODEL.md's default: the start tile nearest (Manhattan) to the target,
    ties broken by smallest ``(y, x)``.

    A start tile on the target is at distance 0, so overlapping shapes
    cost O(n); otherwise all start-target distances are compared, in
    vectorised chunks for large shapes (O(|S|·|T|) arithmetic)."""
    start = list(start)
    target = list(target)
    tset = set(target)
    common = [s for s in start if s in tset]
    if common:
        return min(common, key=_yx)
    if len(start) * len(target) <= 4096:
        def dist(s: Cell) -> int:
            return min(manhattan(s, t) for t in target)

        return min(start, key=lambda s: (dist(s), s[1], s[0]))
    import numpy as np

    sx, sy = (np.array(v, dtype=np.int64) for v in zip(*start, strict=True))
    tx, ty = (np.array(v, dtype=np.int64) for v in zip(*target,
                                                       strict=True))
    step = max(1, (1 << 21) // len(target))
    best = np.empty(len(start), dtype=np.int64)
    for a in range(0, len(start), step):
        d = (np.abs(sx[a:a + step, None] - tx[None, :])
             + np.abs(sy[a:a + step, None] - ty[None, :]))
        best[a:a + step] = d.min(axis=1)
    dmin = best.min()
    return min((s for s, d in zip(start, best.tolist(), strict=True)
                if d == dmin), key=_yx)


@dataclass(frozen=True)
class Instance:
    """A validated instance. Construction raises :class:`InstanceError`.

    ``start``/``target``/``obstacles`` are frozensets of integer cells;
    ``robot`` defaults to :func:`default_robot`; ``bille`` optionally holds
    the Bill-E start pose ``{"back": cell, "front": cell}``.
    """

    start: frozenset[Cell]
    target: frozenset[Cell]
    robot: Cell | None = None
    name: str = ""
    obstacles: frozenset[Cell] = field(default_factory=frozenset)
    meta: Mapping[str, Any] = field(default_factory=dict, hash=False)
    bille: Mapping[str, Cell] | None = field(default=None, hash=False)

    def __post_init__(self) -> None:
        start = as_cells(list(self.start), "start")
        target = as_cells(list(self.target), "target")
        obstacles = as_cells(list(self.obstacles), "obstacles")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "target", target)
        object.__setattr__(self, "obstacles", obstacles)
        if not isinstance(self.name, str):
            raise InstanceError("name must be a string")
        if not isinstance(self.meta, Mapping):
            raise InstanceError("meta must be an object")
        if not start:
            raise InstanceError("start is empty")
        if len(start) != len(target):
            raise InstanceError(
                f"start has {len(start)} tiles but target has {len(target)}")
        if not is_connected(start):
            raise InstanceError("start is not connected")
        if not is_connected(target):
            raise InstanceError("target is not connected")
        for what, cells in (("start", start), ("target", target)):
            bad = cells & obstacles
            if bad:
                c = min(bad)
                raise InstanceError(f"{what} cell {list(c)} is an obstacle")
        if self.robot is None:
            robot = default_robot(start, target)
        else:
            robot = as_cell(self.robot, "robot")
            if robot not in start:
                raise InstanceError(
                    f"robot {list(robot)} is not on a start tile")
        object.__setattr__(self, "robot", robot)
        if self.bille is not None:
            object.__setattr__(self, "bille", self._check_bille(self.bille))

    def _check_bille(self, pose: Any) -> dict[str, Cell]:
        if not isinstance(pose, Mapping) or set(pose) != {"back", "front"}:
            raise InstanceError("bille must be {\"back\": [x,y], "
                                "\"front\": [x,y]}")
        back = as_cell(pose["back"], "bille back")
        front = as_cell(pose["front"], "bille front")
        if back not in self.start or front not in self.start:
            raise InstanceError("bille feet must stand on start tiles")
        if front not in neighbours(back):
            raise InstanceError("bille feet must be on adjacent tiles")
        return {"back": back, "front": front}

    @classmethod
    def unchecked(cls, start: frozenset[Cell], target: frozenset[Cell],
                  robot: Cell, *, name: str = "",
                  obstacles: frozenset[Cell] = frozenset()) -> Instance:
        """An instance built without the checks of construction, for
        callers that hold two configurations of a schedule the verifier
        accepted (both connected, the robot on a tile of the first), such
        as the segment replays of :mod:`solvers.neighbourhoods` (on 1,000
        tiles the checks cost ten times the replay). Input from outside
        must be constructed normally."""
        self = object.__new__(cls)
        for key, value in (("start", start), ("target", target),
                           ("robot", robot), ("name", name),
                           ("obstacles", obstacles), ("meta", {}),
                           ("bille", None)):
            object.__setattr__(self, key, value)
        return self

    # ------------------------------------------------------------ views
    @property
    def n(self) -> int:
        return len(self.start)

    @property
    def feasible_trivially(self) -> bool:
        """False exactly for the model's known infeasible case without
        obstacles: ``n = 1`` and ``S ≠ T``."""
        return not (self.n == 1 and self.start != self.target)

    def with_robot(self, robot: Cell) -> Instance:
        return Instance(self.start, self.target, robot, self.name,
                        self.obstacles, self.meta, self.bille)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {}
        if self.name:
            d["name"] = self.name
        d["start"] = [list(c) for c in sorted(self.start, key=_yx)]
        d["target"] = [list(c) for c in sorted(self.target, key=_yx)]
        d["robot"] = list(self.robot)
        if self.obstacles:
            d["obstacles"] = [list(c) for c in sorted(self.obstacles,
                                                      key=_yx)]
        if self.bille is not None:
            d["bille"] = {k: list(v) for k, v in self.bille.items()}
        if self.meta:
            d["meta"] = dict(self.meta)
        return d

    @classmethod
    def from_dict(cls, d: Any) -> Instance:
        if not isinstance(d, Mapping):
            raise InstanceError("an instance must be a JSON object")
        unknown = set(d) - {"name", "start", "target", "robot", "obstacles",
                            "meta", "bille"}
        if unknown:
            raise InstanceError(f"unknown instance field(s) {sorted(unknown)}")
        for key in ("start", "target"):
            if key not in d:
                raise InstanceError(f"instance has no {key!r}")
        return cls(
            start=as_cells(d["start"], "start"),
            target=as_cells(d["target"], "target"),
            robot=d.get("robot"),
            name=_or(d.get("name"), ""),
            obstacles=as_cells(_or(d.get("obstacles"), []), "obstacles"),
            meta=_or(d.get("meta"), {}),
            bille=d.get("bille"),
        )


def _yx(c: Cell) -> tuple[int, int]:
    return (c[1], c[0])


def _or(value: Any, default: Any) -> Any:
    """``default`` for a missing or JSON-null field, else the value as
    given (so that ``"name": 0`` or ``"meta": []`` are rejected, not
    silently replaced)."""
    return default if value is None else value
