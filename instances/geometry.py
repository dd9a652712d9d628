"""Grid geometry on Z²: cells, adjacency, distances, the 8 symmetries."""

from __future__ import annotations

from collections.abc import Callable, Iterable

Cell = tuple[int, int]

#: Neighbour offsets in the canonical order +x, +y, −x, −y (MODEL.md §2).
DIRECTIONS: tuple[Cell, ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))


def neighbours(c: Cell) -> tuple[Cell, Cell, Cell, Cell]:
    """The 4-neighbourhood of ``c`` in the order +x, +y, −x, −y."""
    x, y = c
    return ((x + 1, y), (x, y + 1), (x - 1, y), (x, y - 1))


def manhattan(a: Cell, b: Cell) -> int:
    """L1 distance ``|a − b|₁``."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def adjacent(a: Cell, b: Cell) -> bool:
    """True when ``a`` and ``b`` differ by 1 in exactly one coordinate."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1


def yx_key(c: Cell) -> tuple[int, int]:
    """The tie-break key of MODEL.md: smallest ``(y, x)`` first."""
    return (c[1], c[0])


def bounding_box(cells: Iterable[Cell]) -> tuple[int, int, int, int]:
    """``(xmin, ymin, xmax, ymax)`` of a non-empty cell set."""
    xs, ys = zip(*cells, strict=True)
    return min(xs), min(ys), max(xs), max(ys)


# The dihedral group of the square acting on Z². Index k: rotate by k·90° ccw
# for k < 4, then the same after mirroring x ↦ −x for k ≥ 4.
def _rot(k: int) -> Callable[[Cell], Cell]:
    def f(c: Cell) -> Cell:
        x, y = c
        for _ in range(k % 4):
            x, y = -y, x
        return (x, y)

    return f


def symmetry(k: int) -> Callable[[Cell], Cell]:
    """The k-th of the 8 grid symmetries (0 = identity, 1..3 rotations ccw,
    4..7 the mirror ``(x, y) ↦ (−x, y)`` followed by rotation ``k − 4``)."""
    if not 0 <= k < 8:
        raise ValueError("symmetry index must be in 0..7")
    rot = _rot(k % 4)
    if k < 4:
        return rot
    return lambda c: rot((-c[0], c[1]))


def inverse_symmetry(k: int) -> Callable[[Cell], Cell]:
    """The inverse of :func:`symmetry` ``k``."""
    if not 0 <= k < 8:
        raise ValueError("symmetry index must be in 0..7")
    if k < 4:
        return _rot((4 - k) % 4)
    # (rot_j ∘ m)⁻¹ = m ∘ rot_{-j}; mirrors are involutions.
    rot = _rot((4 - (k - 4)) % 4)
    return lambda c: (-rot(c)[0], rot(c)[1])
