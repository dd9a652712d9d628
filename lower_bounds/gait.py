"""Lower bounds on the Bill-E gait makespan (MODEL.md §2): weighted
primitives plus ``assist_cost`` × assists.

*Per trip* [P]. Let ``H = h_p + h_d`` with ``h_p`` the cheapest legal
pickup weight (``min(w_pickup, assist_cost)`` with assists on, else
``w_pickup``; ``h_d`` likewise) and ``w_l`` the smallest locomotion weight.
Every locomotion primitive moves the pose midpoint ``(b+f)/2`` by exactly 1
in L1 and every handling cell lies 1.5 from it
(:func:`instances.bille.trip_lower_bound`), so a trip over ``d`` cells
costs ≥ ``H + w_l · L(d)`` with ``L(d) = max(1, d − 3)``, except
``L(2) = 0`` when a handling cell may lie beside the front foot
(``rules.side_handling``: reach ``sides`` or assists on).

*Chains* [P]. The trips' multigraph ``p_k → q_k`` has out − in degree 1
at the cells of ``C ∖ T``, −1 at ``T ∖ C`` and 0 elsewhere, so it splits
into paths from misplaced tiles to empty target cells (plus cycles, cost
≥ 0). A path of ``k`` trips with lengths ``d_i`` has ``Σ d_i ≥ d`` (the
triangle inequality). Per trip with ``ℓ_i`` locomotion primitives while
carrying: ``d_i ≤ 3 + ℓ_i`` (both handling cells lie 1.5 from the
midpoint, which moves ``ℓ_i``), and with ``ℓ_i = 0`` both cells are
handling cells of one pose, so ``d_i ≤ 2`` under side handling (front,
left and right of the front foot are pairwise 2 apart) and ``d_i = 0``
otherwise. Hence, front only, ``Σ ℓ_i ≥ max(k, d − 3k)``; with side
handling, ``b`` trips that move and ``k − b`` that do not give ``Σ ℓ_i ≥
max(b, d − 2(k − b) − 3b) = max(b, d − 2k − b)``, whose minimum over
``0 ≤ b ≤ k`` is ``max(⌈(d − 2k)⁺/2⌉, d − 3k)``. So ``chain(d) =
min(trip(d), min_{k ≥ 2} kH + w_l · R_k(d))`` with ``R_k(d) = max(k, d −
3k)`` (front only) or ``max(⌈(d − 2k)⁺/2⌉, d − 3k)`` (side). Long relays
cost ≥ ``¾ d`` with unit weights (``k ≈ d/4``: trips of 4 cells with one
step); the previous version let a side-handled trip move 3 cells without
a step (``⅔ d``). The paths pair the misplaced tiles with the empty
target cells, so the minimum-cost perfect matching under ``chain`` is a
lower bound on the sum. Primitives outside trips weigh ≥ 0.

*Carried tile* [P] (for A* states): its first dropoff at ``q₁`` costs ≥
``h_d + w_l · max(0, |m − q₁| − 1.5)`` from the current midpoint ``m``,
then ``chain(|q₁ − t|)``; :meth:`GaitBound.carry` minimises over the split.

With unit weights and no side handling ``chain`` is
:func:`instances.bille.chain_bound` (tested).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment

from instances.bille import (
    ASSISTED_DROPOFF,
    ASSISTED_PICKUP,
    DROPOFF,
    LOCOMOTION,
    PICKUP,
    BilleRules,
    Pose,
)
from instances.geometry import Cell
from instances.instance import Instance


class GaitBound:
    """The matching bound of the module docstring, as a callable
    ``(tiles, pose, carrying) -> float``, cached on (tiles, midpoint if
    carrying)."""

    def __init__(self, target: frozenset[Cell], rules: BilleRules):
        self.target = target
        self.rules = rules
        wp, wd = rules.weight(PICKUP), rules.weight(DROPOFF)
        if rules.assist:
            wp = min(wp, rules.weight(ASSISTED_PICKUP))
            wd = min(wd, rules.weight(ASSISTED_DROPOFF))
        self.hd = wd
        self.h = wp + wd
        self.wl = min(rules.weight(p) for p in LOCOMOTION)
        self.side = rules.side_handling
        self.table: list[float] = [0.0]
        self.cache: dict[tuple, float] = {}

    def trip(self, d: int) -> float:
        """Lower bound on one trip over ``d ≥ 1`` cells."""
        loco = 0 if (self.side and d == 2) else max(1, d - 3)
        return self.h + self.wl * loco

    def chain(self, d: int) -> float:
        """Lower bound on any chain of trips carrying a tile ``d`` cells."""
        t = self.table
        while len(t) <= d:
            e = len(t)
            best = self.trip(e)
            for k in range(2, e + 1):
                r = (max(-(-max(0, e - 2 * k) // 2), e - 3 * k)
                     if self.side else max(k, e - 3 * k))
                best = min(best, k * self.h + self.wl * r)
            t.append(best)
        return t[d]

    def carry(self, m2: Cell, t: Cell) -> float:
        """Lower bound on finishing a carried tile's chain at ``t`` from a
        pose with doubled midpoint ``m2 = b + f``."""
        dd = abs(m2[0] - 2 * t[0]) + abs(m2[1] - 2 * t[1])  # odd
        d = max(0, (dd - 3) // 2)
        return self.hd + min(self.wl * max(0, d - e) + self.chain(e)
                             for e in range(d + 3))

    def __call__(self, tiles: frozenset[Cell], pose: Pose,
                 carrying: bool) -> float:
        m2 = ((pose.back[0] + pose.front[0], pose.back[1] + pose.front[1])
              if carrying else None)
        key = (tiles, m2)
        v = self.cache.get(key)
        if v is None:
            v = self.value(tiles, m2)
            self.cache[key] = v
        return v

    def value(self, tiles: frozenset[Cell], m2: Cell | None) -> float:
        out = [c for c in tiles if c not in self.target]
        into = [c for c in self.target if c not in tiles]
        if not into:
            return 0.0
        rows = [[self.chain(abs(s[0] - t[0]) + abs(s[1] - t[1]))
                 for t in into] for s in out]
        if m2 is not None:
            rows.append([self.carry(m2, t) for t in into])
        cost = np.array(rows, dtype=float)
        if cost.shape[0] != cost.shape[1]:  # not a reachable state
            return 0.0
        r, c = linear_sum_assignment(cost)
        v = float(cost[r, c].sum())
        return v if math.isfinite(v) else 0.0


def gait_lower_bound(instance: Instance,
                     rules: BilleRules | None = None) -> float:
    """A proven lower bound on the gait makespan (weighted primitives +
    ``assist_cost`` × assists) of ``instance`` under ``rules`` [P]
    (module docstring); 0 when ``S = T``."""
    rules = rules or BilleRules()
    if instance.start == instance.target:
        return 0.0
    bound = GaitBound(frozenset(instance.target), rules)
    return bound(frozenset(instance.start), Pose((0, 0), (1, 0)), False)
