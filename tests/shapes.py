"""Small random and special shapes for tests (independent of the bundled
generators, so that tests do not depend on them)."""

from __future__ import annotations

import random

from instances import Instance
from instances.geometry import Cell, neighbours


def random_polyomino(n: int, rng: random.Random,
                     origin: Cell = (0, 0)) -> set[Cell]:
    """Grow a polyomino of ``n`` cells by random boundary additions."""
    cells = {origin}
    frontier = list(neighbours(origin))
    while len(cells) < n:
        c = frontier.pop(rng.randrange(len(frontier)))
        if c in cells:
            continue
        cells.add(c)
        frontier.extend(nb for nb in neighbours(c) if nb not in cells)
    return cells


def shift(cells: set[Cell], dx: int, dy: int) -> set[Cell]:
    return {(x + dx, y + dy) for x, y in cells}


def random_instance(n: int, rng: random.Random,
                    kind: str = "any") -> Instance:
    """``kind``: ``separated`` (horizontal bisector), ``bisectors`` (both),
    ``overlap`` (boxes intersect) or ``any``."""
    if kind == "any":
        kind = rng.choice(["separated", "bisectors", "overlap"])
    s = random_polyomino(n, rng)
    t = random_polyomino(n, rng)
    sx = [c[0] for c in s]
    sy = [c[1] for c in s]
    tx = [c[0] for c in t]
    ty = [c[1] for c in t]
    if kind == "overlap":
        t = shift(t, rng.randint(-1, 1), rng.randint(-1, 1))
    else:
        gap = rng.randint(1, 3)
        dy = min(sy) - max(ty) - gap
        dx = rng.randint(-2, 2)
        if kind == "bisectors":
            dx = max(sx) - min(tx) + rng.randint(1, 3)
        t = shift(t, dx, dy)
    robot = rng.choice(sorted(s))
    return Instance(frozenset(s), frozenset(t), robot,
                    name=f"rand-{kind}-{n}")


def ring(w: int, h: int) -> set[Cell]:
    return {(x, y) for x in range(w) for y in range(h)
            if x in (0, w - 1) or y in (0, h - 1)}


def comb(teeth: int, length: int) -> set[Cell]:
    cells = {(x, 0) for x in range(2 * teeth - 1)}
    for k in range(teeth):
        cells |= {(2 * k, y) for y in range(1, length + 1)}
    return cells


def spiral(turns: int) -> set[Cell]:
    cells = {(0, 0)}
    x = y = 0
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    step = 2
    for i in range(4 * turns):
        dx, dy = dirs[i % 4]
        for _ in range(step):
            x, y = x + dx, y + dy
            cells.add((x, y))
        if i % 2 == 1:
            step += 2
    return cells


def u_shape(w: int, h: int) -> set[Cell]:
    return ({(x, 0) for x in range(w)} | {(0, y) for y in range(h)}
            | {(w - 1, y) for y in range(h)})


def special_instances() -> list[Instance]:
    """Hand-made awkward cases: rings with holes, combs, spirals, U, n=2,
    the ⊔→⊓ MWPMexpand trap of ALGORITHMS.md §3.3."""
    out = []
    r = ring(4, 4)
    out.append(Instance(frozenset(r), frozenset(shift(r, 1, -6)),
                        name="ring-sep"))
    out.append(Instance(frozenset(r), frozenset(shift(r, 2, 1)),
                        name="ring-overlap"))
    c = comb(3, 3)
    out.append(Instance(frozenset(c), frozenset(shift(c, 0, -6)),
                        name="comb-sep"))
    out.append(Instance(frozenset(c),
                        frozenset({(x, -y) for x, y in c}),
                        name="comb-mirror"))
    sp = spiral(2)
    out.append(Instance(frozenset(sp), frozenset(shift(sp, 12, -12)),
                        name="spiral-bisectors"))
    u = u_shape(5, 4)
    out.append(Instance(frozenset(u),
                        frozenset({(x, y) for x in range(7, 11)
                                   for y in range(-6, -3)} - {(10, -4)}),
                        name="u-sep"))
    out.append(Instance(frozenset({(0, 0), (1, 0)}),
                        frozenset({(0, 3), (0, 4)}), name="n2-sep"))
    out.append(Instance(frozenset({(0, 0), (1, 0)}),
                        frozenset({(1, 0), (1, 1)}), name="n2-overlap"))
    cup = {(0, 1), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (4, 1)}
    cap = {(0, 1), (0, 2), (1, 2), (2, 2), (3, 2), (4, 2), (4, 1)}
    out.append(Instance(frozenset(cup), frozenset(cap), name="cup-cap"))
    line = {(0, 0), (0, 1), (0, 2)}
    out.append(Instance(frozenset(line),
                        frozenset({(0, -4), (0, -5), (0, -6)}), (0, 0),
                        name="caterpillar"))
    return out
