"""Random instance generators and the four bundled benchmark sets.

Shapes
------
* :func:`boxy` grows a polyomino by adding tiles only to the right of or
  above existing tiles, giving blocky shapes (the seed's *Boxy* maps).
* :func:`snakey` adds tiles in all four directions next to existing tiles,
  preferring recently placed ones, giving long winding shapes (*Snakey*).

Both run in expected O(n) time (n = 10,000 takes a few tens of ms).

Families
--------
Each family function takes a per-instance ``seed`` and returns a validated
:class:`~instances.instance.Instance` named ``"<family>-<index:04d>"``
whose ``meta`` records the generator, its parameters and the seed:

* ``boxy`` / ``snakey``: start and target are both drawn with that shape
  generator and separated by a horizontal bisector (case (a): y-ranges
  disjoint, x-ranges intersect) or by both bisectors (case (c)), each with
  probability 1/2 unless ``case`` is given. The seed states that all its
  Boxy and Snakey maps fall in these two cases.
* ``overlapping``: the bounding boxes intersect (case (d)); each shape is
  boxy or snakey with probability 1/2. ``gap`` is not used.
* ``bisector``: the boxes share no x and no y coordinate (case (c)); the
  horizontal and vertical gaps are drawn independently, so
  ``gap_x − gap_y`` takes negative and positive values (the seed's
  H_space − V_space experiment). Shapes as in ``overlapping``.

A *gap* is the number of empty rows (columns) strictly between the two
bounding boxes, so ``gap = 0`` means touching boxes; see :func:`box_gaps`.
The seed gives no sizes, gaps, robot start or scaling, so these are
parameters; the defaults (10–100 tiles, gaps 1–10, MODEL.md's default
robot start, unscaled) are this project's choices.

With ``scaled=2`` the whole unscaled instance (n/4 tiles, half the gaps)
is generated and then scaled by 2 with
:func:`~instances.config.scale_cells`, so both shapes are 2-scaled on the
same lattice; n is then a multiple of 4 and gaps are even.

:func:`generate` derives instance i's seed from ``(seed, i)`` alone
(:func:`derive_seed`), so any instance can be regenerated on its own with
:func:`generate_one` or ``FAMILIES[family](meta["seed"], ...)``.
"""

from __future__ import annotations

import hashlib
import math
import random
from collections.abc import Callable, Mapping, Sequence
from importlib import resources
from importlib.abc import Traversable
from typing import Any

from instances.config import scale_cells
from instances.geometry import Cell, bounding_box, neighbours
from instances.instance import Instance
from instances.io import iter_instance_lines, write_instances

__all__ = [
    "DEFAULT_GAP",
    "DEFAULT_SETS",
    "DEFAULT_TILES",
    "FAMILIES",
    "bisector_family",
    "box_gaps",
    "boxy",
    "boxy_family",
    "bundled_path",
    "derive_seed",
    "generate",
    "generate_one",
    "load_bundled",
    "obstacle_region",
    "overlapping_family",
    "place_obstacles",
    "separation_case",
    "snakey",
    "snakey_family",
    "with_obstacles",
    "write_default_sets",
]

#: Default tile count range (inclusive), drawn uniformly per instance.
DEFAULT_TILES: tuple[int, int] = (10, 100)
#: Default gap range (inclusive): empty rows/columns between the boxes.
DEFAULT_GAP: tuple[int, int] = (1, 10)

Range = int | Sequence[int]
RngLike = random.Random | int

#: Obstacles are placed in the bounding box of S ∪ T grown by this many
#: cells on every side (see :func:`obstacle_region`).
DEFAULT_OBSTACLE_MARGIN = 2
#: Draws of obstacle sets tried per instance before giving up.
OBSTACLE_ATTEMPTS = 20

#: A solvability check for :func:`with_obstacles`: ``check(instance)`` →
#: ``(verdict, how)``, verdict ``"solvable"``, ``"infeasible"`` (proven) or
#: ``None`` (unknown: draw again). ``instances/`` imports no solver, so the
#: caller supplies it (``experiments.study_obstacles.check_solvable``).
Check = Callable[[Instance], tuple[str | None, str]]


# ------------------------------------------------------------ validation
def _rng(rng: RngLike) -> random.Random:
    if isinstance(rng, random.Random):
        return rng
    if isinstance(rng, bool) or not isinstance(rng, int):
        raise ValueError(f"rng must be a random.Random or an int seed, "
                         f"got {rng!r}")
    return random.Random(rng)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _range(value: Range, what: str, minimum: int) -> tuple[int, int]:
    """Normalise an int or an inclusive ``(lo, hi)`` pair."""
    if _is_int(value):
        lo = hi = value
    elif (isinstance(value, Sequence) and not isinstance(value, str)
          and len(value) == 2 and all(_is_int(v) for v in value)):
        lo, hi = value
    else:
        raise ValueError(f"{what} must be an int or an (lo, hi) pair of "
                         f"ints, got {value!r}")
    if lo > hi:
        raise ValueError(f"{what} range ({lo}, {hi}) has lo > hi")
    if lo < minimum:
        if what == "tiles" and lo == 1:
            raise ValueError("tiles must be >= 2 (with one tile and S != T "
                             "the instance is infeasible)")
        raise ValueError(f"{what} must be >= {minimum}, got {lo}")
    return lo, hi


def _scale(scaled: int | None) -> int:
    if scaled is None:
        return 1
    if not _is_int(scaled) or scaled not in (1, 2):
        raise ValueError(f"scaled must be None, 1 or 2, got {scaled!r}")
    return scaled


def _check_n(n: Any) -> int:
    if not _is_int(n):
        raise ValueError(f"n must be an int, got {n!r}")
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    return n


# ------------------------------------------------------------ shapes
def boxy(n: int, rng: RngLike) -> frozenset[Cell]:
    """A random polyomino of ``n`` cells grown only rightwards and upwards.

    Starting from ``(0, 0)``, each step picks uniformly one of the
    (tile, direction) pairs with direction right (+x) or up (+y) whose
    target cell is still empty, and adds that cell. Cells touching several
    tiles from the left/below are thus more likely, which fills corners
    and keeps the shape blocky.

    Guarantees: connected; ``(0, 0)`` is the lowest-leftmost cell and
    every other cell has a tile directly to its left or directly below it;
    the bounding box starts at ``(0, 0)``. Expected time O(n).
    """
    n = _check_n(n)
    rng = _rng(rng)
    cells: set[Cell] = {(0, 0)}
    cand: list[Cell] = [(1, 0), (0, 1)]
    randrange = rng.randrange
    while len(cells) < n:
        i = randrange(len(cand))
        c = cand[i]
        cand[i] = cand[-1]
        cand.pop()
        if c in cells:
            continue
        cells.add(c)
        x, y = c
        cand.append((x + 1, y))
        cand.append((x, y + 1))
    return frozenset(cells)


def snakey(n: int, rng: RngLike, recency: float = 0.85) -> frozenset[Cell]:
    """A random polyomino of ``n`` cells grown in all directions, preferring
    recently placed tiles.

    The placed tiles that may still have an empty neighbour are kept in
    placement order. Each step picks the one that is ``k`` places from the
    newest, with ``k`` geometric (``P(k) = recency·(1−recency)^k``; the
    oldest if ``k`` runs past the start), and adds a uniformly chosen empty
    4-neighbour of it; a tile without one is dropped from the list. A high
    ``recency`` gives long self-avoiding-walk-like arms, a low one bushier
    shapes.

    Guarantees: connected; bounding box starts at ``(0, 0)``. Expected time
    O(n / recency).
    """
    n = _check_n(n)
    rng = _rng(rng)
    if not 0.0 < recency <= 1.0:
        raise ValueError(f"recency must be in (0, 1], got {recency!r}")
    cells: set[Cell] = {(0, 0)}
    active: list[Cell] = [(0, 0)]
    rand = rng.random
    log_q = math.log1p(-recency) if recency < 1.0 else None
    while len(cells) < n:
        # Inverse-CDF geometric draw (1 - U in (0, 1]); recency 1 -> 0.
        k = 0 if log_q is None else int(math.log(1.0 - rand()) / log_q)
        idx = len(active) - 1 - k
        if idx < 0:
            idx = 0
        c = active[idx]
        free = [nb for nb in neighbours(c) if nb not in cells]
        if not free:
            del active[idx]
            continue
        nb = free[int(rand() * len(free))] if len(free) > 1 else free[0]
        cells.add(nb)
        active.append(nb)
    return _normalise(cells)


SHAPES: dict[str, Callable[[int, random.Random], frozenset[Cell]]] = {
    "boxy": boxy,
    "snakey": snakey,
}


def _normalise(cells: set[Cell] | frozenset[Cell]) -> frozenset[Cell]:
    x0, y0, _, _ = bounding_box(cells)
    if x0 == 0 and y0 == 0:
        return frozenset(cells)
    return frozenset((x - x0, y - y0) for x, y in cells)


def _shift(cells: frozenset[Cell], dx: int, dy: int) -> frozenset[Cell]:
    return frozenset((x + dx, y + dy) for x, y in cells)


# ------------------------------------------------------------ cases
def box_gaps(instance: Instance) -> tuple[int, int]:
    """``(gap_x, gap_y)`` between the bounding boxes of start and target.

    ``gap_x`` is the number of empty columns strictly between the two
    x-ranges (0 when they touch) and is negative when the x-ranges share
    a column; likewise ``gap_y`` for rows. So a horizontal line separates
    the boxes exactly when ``gap_y >= 0``.
    """
    return _gaps(instance.start, instance.target)


def _gaps(start: frozenset[Cell], target: frozenset[Cell]
          ) -> tuple[int, int]:
    sx0, sy0, sx1, sy1 = bounding_box(start)
    tx0, ty0, tx1, ty1 = bounding_box(target)
    return (max(tx0 - sx1, sx0 - tx1) - 1, max(ty0 - sy1, sy0 - ty1) - 1)


def separation_case(instance: Instance) -> str:
    """The seed's separation case of the two bounding boxes.

    ``"horizontal"``: a horizontal line separates them (y-ranges disjoint,
    x-ranges intersect); ``"vertical"``: x-ranges disjoint, y-ranges
    intersect; ``"both"``: both disjoint; ``"overlap"``: the boxes
    intersect.
    """
    return _case(*box_gaps(instance))


def _case(gx: int, gy: int) -> str:
    if gx >= 0 and gy >= 0:
        return "both"
    if gy >= 0:
        return "horizontal"
    if gx >= 0:
        return "vertical"
    return "overlap"


# ------------------------------------------------------------ families
def _n0_range(tiles: tuple[int, int], k: int,
              min_n0: int = 1) -> tuple[int, int]:
    """Range of the unscaled tile count (the final n is ``k*k`` times it).
    """
    q = k * k
    return max(-(-tiles[0] // q), min_n0), tiles[1] // q


def _draw_n(rng: random.Random, tiles: tuple[int, int], k: int,
            min_n0: int = 1) -> int:
    return rng.randint(*_n0_range(tiles, k, min_n0))


def _unscaled_gap(gap: tuple[int, int], k: int) -> tuple[int, int]:
    lo, hi = gap
    return -(-lo // k), hi // k


def _validate(tiles: Range, gap: Range,
              scaled: int | None, robot: str, min_n0: int = 1
              ) -> tuple[tuple[int, int], tuple[int, int], int]:
    t = _range(tiles, "tiles", 2)
    g = _range(gap, "gap", 0)
    k = _scale(scaled)
    if k > 1:
        q = k * k
        lo, hi = _n0_range(t, k, min_n0)
        if lo > hi:
            raise ValueError(f"scaled={k} needs a tile count that is a "
                             f"multiple of {q}, at least {q * min_n0}, "
                             f"in {list(t)}")
        if -(-g[0] // k) > g[1] // k:
            raise ValueError(f"scaled={k} needs a gap that is a multiple "
                             f"of {k} in {list(g)}")
    if robot not in ("default", "random"):
        raise ValueError(f"robot must be 'default' or 'random', got "
                         f"{robot!r}")
    return t, g, k


def _params(tiles: Range, gap: Range | None, scaled: int | None,
            robot: str, **extra: Any) -> dict[str, Any]:
    d: dict[str, Any] = {
        "tiles": list(tiles) if not _is_int(tiles) else tiles,
    }
    if gap is not None:
        d["gap"] = list(gap) if not _is_int(gap) else gap
    d["scaled"] = scaled
    d["robot"] = robot
    d.update(extra)
    return d


def _finish(family: str, seed: int, index: int, set_seed: int | None,
            start: frozenset[Cell], target: frozenset[Cell], k: int,
            robot: str, rng: random.Random, params: dict[str, Any],
            shapes: list[str]) -> Instance:
    if k > 1:
        start = frozenset(scale_cells(start, k))
        target = frozenset(scale_cells(target, k))
    r0 = None
    if robot == "random":
        r0 = rng.choice(sorted(start, key=lambda c: (c[1], c[0])))
    gx, gy = _gaps(start, target)
    meta: dict[str, Any] = {"generator": family, "seed": seed}
    if set_seed is not None:
        meta["set_seed"] = set_seed
    meta["index"] = index
    meta["params"] = params
    meta.update({"n": len(start), "shapes": shapes,
                 "case": _case(gx, gy), "gap_x": gx, "gap_y": gy})
    return Instance(start, target, r0, name=f"{family}-{index:04d}",
                    meta=meta)


def _separated(family: str, shape: str, seed: int, *, index: int,
               tiles: Range, gap: Range, scaled: int | None, robot: str,
               case: str | None, set_seed: int | None) -> Instance:
    t, g, k = _validate(tiles, gap, scaled, robot)
    if case not in (None, "horizontal", "both"):
        raise ValueError(f"case must be None, 'horizontal' or 'both', got "
                         f"{case!r}")
    rng = random.Random(seed)
    n0 = _draw_n(rng, t, k)
    grow = SHAPES[shape]
    s = grow(n0, rng)
    tt = grow(n0, rng)
    chosen = case or rng.choice(("horizontal", "both"))
    tt = _place(rng, s, tt, chosen, _unscaled_gap(g, k))
    params = _params(tiles, gap, scaled, robot, case=case)
    return _finish(family, seed, index, set_seed, s, tt, k, robot, rng,
                   params, [shape, shape])


def _place(rng: random.Random, s: frozenset[Cell], t: frozenset[Cell],
           case: str, gap: tuple[int, int]) -> frozenset[Cell]:
    """Translate ``t`` (normalised) relative to ``s`` (normalised)."""
    _, _, sx1, sy1 = bounding_box(s)
    _, _, tx1, ty1 = bounding_box(t)
    wt, ht = tx1 + 1, ty1 + 1
    if case == "overlap":
        while True:
            dx = rng.randint(-wt + 1, sx1)
            dy = rng.randint(-ht + 1, sy1)
            moved = _shift(t, dx, dy)
            if moved != s:
                return moved
    gy = rng.randint(*gap)
    dy = sy1 + 1 + gy if rng.random() < 0.5 else -gy - ht
    if case == "horizontal":
        dx = rng.randint(-wt + 1, sx1)
    else:
        gx = rng.randint(*gap)
        dx = sx1 + 1 + gx if rng.random() < 0.5 else -gx - wt
    return _shift(t, dx, dy)


def boxy_family(seed: int, *, index: int = 0,
                tiles: Range = DEFAULT_TILES, gap: Range = DEFAULT_GAP,
                scaled: int | None = None, robot: str = "default",
                case: str | None = None,
                set_seed: int | None = None) -> Instance:
    """A Boxy instance: two :func:`boxy` shapes separated by a horizontal
    bisector or by both bisectors (``case`` None draws one, 1/2 each).

    ``tiles``: n or an inclusive ``(lo, hi)`` range; ``gap``: inclusive
    range of empty rows/columns between the boxes; ``scaled``: None or 2;
    ``robot``: ``"default"`` (MODEL.md's rule) or ``"random"`` start tile.
    The result depends only on the arguments.
    """
    return _separated("boxy", "boxy", seed, index=index, tiles=tiles,
                      gap=gap, scaled=scaled, robot=robot, case=case,
                      set_seed=set_seed)


def snakey_family(seed: int, *, index: int = 0,
                  tiles: Range = DEFAULT_TILES, gap: Range = DEFAULT_GAP,
                  scaled: int | None = None, robot: str = "default",
                  case: str | None = None,
                  set_seed: int | None = None) -> Instance:
    """A Snakey instance: as :func:`boxy_family` with :func:`snakey`
    shapes."""
    return _separated("snakey", "snakey", seed, index=index, tiles=tiles,
                      gap=gap, scaled=scaled, robot=robot, case=case,
                      set_seed=set_seed)


def _mixed(rng: random.Random, n0: int) -> tuple[list[str],
                                                 frozenset[Cell],
                                                 frozenset[Cell]]:
    kinds = [rng.choice(("boxy", "snakey")) for _ in range(2)]
    s = SHAPES[kinds[0]](n0, rng)
    t = SHAPES[kinds[1]](n0, rng)
    return kinds, s, t


def overlapping_family(seed: int, *, index: int = 0,
                       tiles: Range = DEFAULT_TILES,
                       gap: Range | None = None,
                       scaled: int | None = None, robot: str = "default",
                       set_seed: int | None = None) -> Instance:
    """An Overlapping instance: the bounding boxes intersect (case (d)),
    with ``S ≠ T``. Each shape is boxy or snakey (1/2 each); the target's
    box offset is uniform over all offsets that make the boxes intersect.
    ``gap`` is accepted for a uniform call shape and ignored."""
    # Two aligned 2x2 blocks cannot overlap without being equal: n0 >= 2.
    t, _, k = _validate(tiles, DEFAULT_GAP, scaled, robot, min_n0=2)
    rng = random.Random(seed)
    n0 = _draw_n(rng, t, k, min_n0=2)
    kinds, s, tt = _mixed(rng, n0)
    tt = _place(rng, s, tt, "overlap", (0, 0))
    params = _params(tiles, None, scaled, robot)
    return _finish("overlapping", seed, index, set_seed, s, tt, k, robot,
                   rng, params, kinds)


def bisector_family(seed: int, *, index: int = 0,
                    tiles: Range = DEFAULT_TILES, gap: Range = DEFAULT_GAP,
                    scaled: int | None = None, robot: str = "default",
                    set_seed: int | None = None) -> Instance:
    """A two-bisector instance: start and target share no x and no y
    coordinate. ``gap_x`` and ``gap_y`` are drawn independently from
    ``gap`` and the quadrant of the target uniformly, so ``gap_x − gap_y``
    is symmetric around 0. Shapes as in :func:`overlapping_family`."""
    t, g, k = _validate(tiles, gap, scaled, robot)
    rng = random.Random(seed)
    n0 = _draw_n(rng, t, k)
    kinds, s, tt = _mixed(rng, n0)
    tt = _place(rng, s, tt, "both", _unscaled_gap(g, k))
    params = _params(tiles, gap, scaled, robot)
    return _finish("bisector", seed, index, set_seed, s, tt, k, robot,
                   rng, params, kinds)


FAMILIES: dict[str, Callable[..., Instance]] = {
    "boxy": boxy_family,
    "snakey": snakey_family,
    "overlapping": overlapping_family,
    "bisector": bisector_family,
}


# ------------------------------------------------------------ obstacles
def obstacle_region(instance: Instance, margin: int = DEFAULT_OBSTACLE_MARGIN
                    ) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)``, inclusive: the bounding box of S ∪ T grown by
    ``margin`` cells on every side, where :func:`place_obstacles` puts
    obstacles."""
    x0, y0, x1, y1 = bounding_box(set(instance.start) | set(instance.target))
    return x0 - margin, y0 - margin, x1 + margin, y1 + margin


def _check_density(density: Any, margin: Any) -> None:
    if isinstance(density, bool) or not isinstance(density, (int, float)) \
            or not 0 <= density < 1 or math.isnan(density):
        raise ValueError(f"obstacle density must be in [0, 1), got "
                         f"{density!r}")
    if not _is_int(margin) or margin < 0:
        raise ValueError(f"obstacle margin must be an int >= 0, got "
                         f"{margin!r}")


def place_obstacles(instance: Instance, density: float, seed: int, *,
                    margin: int = DEFAULT_OBSTACLE_MARGIN) -> Instance:
    """``instance`` with ``round(density · m)`` obstacle cells drawn
    uniformly without replacement (``random.Random(seed)``) from the ``m``
    cells of :func:`obstacle_region` that are not in S ∪ T; ``meta``
    records ``obstacle_density``, ``obstacle_margin``, ``obstacle_seed``
    and ``obstacle_count``. Density 0 returns ``instance`` itself. No
    solvability check (see :func:`with_obstacles`)."""
    _check_density(density, margin)
    if density == 0:
        return instance
    x0, y0, x1, y1 = obstacle_region(instance, margin)
    used = set(instance.start) | set(instance.target)
    free = [(x, y) for y in range(y0, y1 + 1) for x in range(x0, x1 + 1)
            if (x, y) not in used]
    k = round(density * len(free))
    obst = frozenset(random.Random(seed).sample(free, k))
    meta = dict(instance.meta)
    meta.update(obstacle_density=density, obstacle_margin=margin,
                obstacle_seed=seed, obstacle_count=k)
    return Instance(instance.start, instance.target, instance.robot,
                    name=instance.name, obstacles=obst, meta=meta)


def with_obstacles(instance: Instance, density: float, seed: int, *,
                   margin: int = DEFAULT_OBSTACLE_MARGIN,
                   check: Check | None = None,
                   attempts: int = OBSTACLE_ATTEMPTS) -> Instance:
    """Obstacles for ``instance`` (seeded by ``seed``), kept only when
    ``check`` calls them solvable or proves them infeasible.

    Draw ``a = 0, 1, …`` uses :func:`place_obstacles` with seed
    ``derive_seed(seed, a)``; a draw whose verdict is unknown is replaced
    by the next one. ``meta`` gets ``feasible`` (True, False when proven
    infeasible, None when every draw stayed unknown), ``feasibility``
    (``how`` of the check) and ``obstacle_attempt``. Without ``check`` the
    first draw is returned unchecked. Density 0 returns ``instance``.
    """
    _check_density(density, margin)
    if density == 0:
        return instance
    inst = instance
    for a in range(max(1, attempts)):
        inst = place_obstacles(instance, density, derive_seed(seed, a),
                               margin=margin)
        inst.meta["obstacle_attempt"] = a
        if check is None:
            return inst
        verdict, how = check(inst)
        if verdict is not None:
            inst.meta["feasible"] = verdict == "solvable"
            inst.meta["feasibility"] = how
            return inst
    inst.meta["feasible"] = None
    inst.meta["feasibility"] = f"unknown after {attempts} draws"
    return inst


# ------------------------------------------------------------ sets
def derive_seed(seed: int, index: int) -> int:
    """The 63-bit seed of instance ``index`` of a set with seed ``seed``
    (SHA-256 of ``"seed:index"``; platform independent)."""
    if not (_is_int(seed) and _is_int(index)):
        raise ValueError("seed and index must be ints")
    h = hashlib.sha256(f"{seed}:{index}".encode()).digest()
    return int.from_bytes(h[:8], "big") >> 1


def _family(family: str) -> Callable[..., Instance]:
    try:
        return FAMILIES[family]
    except (KeyError, TypeError):
        raise ValueError(f"unknown family {family!r}; choose from "
                         f"{', '.join(FAMILIES)}") from None


def generate_one(family: str, seed: int, index: int, *,
                 tiles: Range = DEFAULT_TILES, gap: Range = DEFAULT_GAP,
                 scaled: int | None = None, obstacles: float = 0.0,
                 obstacle_margin: int = DEFAULT_OBSTACLE_MARGIN,
                 check: Check | None = None,
                 **params: Any) -> Instance:
    """Instance ``index`` of ``generate(family, count, seed, ...)`` for any
    ``count > index``, generated alone."""
    fn = _family(family)
    if not _is_int(index) or index < 0:
        raise ValueError(f"index must be an int >= 0, got {index!r}")
    _check_density(obstacles, obstacle_margin)
    inst_seed = derive_seed(seed, index)
    inst = fn(inst_seed, index=index, tiles=tiles, gap=gap, scaled=scaled,
              set_seed=seed, **params)
    return with_obstacles(inst, obstacles, inst_seed,
                          margin=obstacle_margin, check=check)


def generate(family: str, count: int, seed: int, *,
             tiles: Range = DEFAULT_TILES, gap: Range = DEFAULT_GAP,
             scaled: int | None = None, obstacles: float = 0.0,
             obstacle_margin: int = DEFAULT_OBSTACLE_MARGIN,
             check: Check | None = None,
             **params: Any) -> list[Instance]:
    """``count`` instances of ``family`` (a key of :data:`FAMILIES`).

    Instance i is ``FAMILIES[family](derive_seed(seed, i), index=i, ...)``,
    so the set is deterministic and any member can be regenerated alone.
    Extra ``params`` (``robot``, ``case``) go to the family function.
    ``obstacles`` > 0 adds obstacles with that density around S ∪ T
    (:func:`with_obstacles`, seeded by the instance's seed, checked by
    ``check``); 0 gives exactly the instances without the option.
    Raises ValueError on bad arguments (checked before generating).
    """
    fn = _family(family)
    if not _is_int(count) or count < 1:
        raise ValueError(f"count must be an int >= 1, got {count!r}")
    if not _is_int(seed):
        raise ValueError(f"seed must be an int, got {seed!r}")
    # Validate once up front (also for families that ignore ``gap``).
    _validate(tiles, gap if gap is not None else DEFAULT_GAP, scaled,
              params.get("robot", "default"))
    _check_density(obstacles, obstacle_margin)
    out = []
    for i in range(count):
        inst = fn(derive_seed(seed, i), index=i, tiles=tiles, gap=gap,
                  scaled=scaled, set_seed=seed, **params)
        out.append(with_obstacles(inst, obstacles, derive_seed(seed, i),
                                  margin=obstacle_margin, check=check))
    return out


#: The four bundled sets (instances/data/<name>.jsonl), 1000 instances
#: each: ``generate(**DEFAULT_SETS[name])`` reproduces the file exactly.
DEFAULT_SETS: dict[str, dict[str, Any]] = {
    "boxy": {"family": "boxy", "count": 1000, "seed": 101,
             "tiles": (10, 100), "gap": (1, 10)},
    "snakey": {"family": "snakey", "count": 1000, "seed": 102,
               "tiles": (10, 100), "gap": (1, 10)},
    "overlapping": {"family": "overlapping", "count": 1000, "seed": 103,
                    "tiles": (10, 100), "gap": (1, 10)},
    "bisector": {"family": "bisector", "count": 1000, "seed": 104,
                 "tiles": (10, 100), "gap": (1, 10)},
}


def _set_name(name: str) -> str:
    if name not in DEFAULT_SETS:
        raise ValueError(f"unknown bundled set {name!r}; choose from "
                         f"{', '.join(DEFAULT_SETS)}")
    return name


def bundled_path(name: str) -> Traversable:
    """The packaged file of bundled set ``name`` (see :data:`DEFAULT_SETS`);
    a :class:`pathlib.Path` for normal installs."""
    return resources.files("instances.data").joinpath(
        f"{_set_name(name)}.jsonl")


def load_bundled(name: str) -> list[Instance]:
    """Read bundled set ``name`` (1000 instances)."""
    path = bundled_path(name)
    return list(iter_instance_lines(path.read_text(encoding="utf-8"),
                                    f"{name}.jsonl"))


def write_default_sets(directory: Any = None,
                       names: Sequence[str] | None = None) -> list[str]:
    """Regenerate the bundled sets into ``directory`` (default: the
    package data directory); returns the paths written."""
    from pathlib import Path

    out = []
    base = (Path(str(resources.files("instances.data")))
            if directory is None else Path(directory))
    for name in names or list(DEFAULT_SETS):
        spec: Mapping[str, Any] = DEFAULT_SETS[_set_name(name)]
        insts = generate(**spec)
        path = base / f"{name}.jsonl"
        write_instances(path, insts)
        out.append(str(path))
    return out


if __name__ == "__main__":  # pragma: no cover
    for p in write_default_sets():
        print(p)
