"""Gait-aware GLC-like planner for the Bill-E model (ALGORITHMS.md §8,
gait-aware idea 1).

Each step is one transfer ``t → g``, chosen by GLC's phases (ALGORITHMS.md
§3.2), each with a strict progress measure ``P``:

1. *bridge* (``C ∩ T = ∅``):
   a. *ribbon*: grow a two-wide ribbon towards T — first by whole rows
      beside a 2×2 block of tiles near the front (:func:`_block_steps`),
      else by drops whose pose has a tile beside the front foot
      (:func:`_two_wide`). A one-wide line can only be extended straight
      (a side cell of it has no facing pose), so a one-wide bridge cannot
      turn; a two-wide one can. Drops one step nearer to T than the gap,
      or (with a far source) within ``gap + 1``;
   b. plain bridge: any drop one step nearer to T (the old rule);
2. *growth*: K the largest component of ``C ∩ T``, N the empty target cells
   touching K, L the removable tiles outside K (``|K|`` grows);
3. *place* (when no growth pair is gait-feasible): removable tiles outside
   T onto any empty target cell touching ``C ∖ {t}`` (``|C ∩ T|`` grows);
   then *scaffold* (:func:`_scaffold`): a helper tile dropped outside T
   behind an empty target cell that has no facing pose, then the fill;
4. *escape* (when 1–3 are stuck): a bounded best-first search over
   gait-feasible transfers (:func:`best_first`) for the cheapest-looking
   sequence that reaches a configuration with larger ``P``.

``P = (0, −gap, #tiles within gap + 1 of T)`` before the overlap,
``(1, |K|, |C ∩ T|)`` after, so it grows with every step and each attempt
terminates. Candidates are ranked by class, then (``far``, the default) by
the source's BFS distance inside C from the front, farthest first — the
material is drained from its tail ends, so what is left stays peelable —
then by ``d(t, g)``. At most ``per_source`` destinations per source and
``k`` gait-feasible candidates are priced by the two-layer search of
ALGORITHMS.md §8 from the current pose (walk + pickup + carry + dropoff,
with every handling pose the rules allow, side reach and assisted
operations at ``assist_cost`` included:
:func:`instances.bille.handling_options`);
the best by (leaves < 2 pickable tiles, class, dead leaves created
(:func:`_dead_leaves`), access penalty added, gait cost) is applied. So the
planner only ever applies operations the robot can do. At the end the trip
sequence is converted exactly (:func:`instances.bille.convert_trips`, a DP
over end poses) and replayed by :func:`instances.bille.verify_gait`.

Restarts: attempt 0 is the deterministic default, attempt 1 the GLC order
(nearest pairs first), later ones seeded random variants (ranking noise,
``k``, source order, ribbon/access switches); the first success is
returned, all within ``time_limit``.

Without assists it is incomplete under the hardware rules (GLC's
completeness proof does not survive them: many targets need helper tiles
outside T that the phases never place, and thin leftovers — a leaf whose
neighbour has no tile straight behind it — cannot be lifted front-on) and
reports ``failed`` with ``meta["reason"]`` and ``meta["stuck"]``
(:func:`blockers`) when stuck. With assists every removable tile and every
empty cell next to the structure has a handling pose, so the phases never
lack a candidate; the access penalty is then 0 and assisted operations are
charged through their weight.
``mode="search"`` runs :func:`best_first` to the target directly.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
import time
from collections import deque
from collections.abc import Callable, Collection
from dataclasses import dataclass

from heuristics.builder import bfs_from
from instances.bille import (
    DROPOFF,
    LOCOMOTION,
    BilleRules,
    BilleSolveResult,
    Pose,
    convert_trips,
    handling_check,
    handling_options,
    zero_counters,
)
from instances.config import components, removable_tiles
from instances.geometry import Cell, bounding_box, manhattan, neighbours
from instances.instance import Instance
from instances.result import Status
from lower_bounds.gait import gait_lower_bound

Trip = tuple[Cell, Cell]


class _Step:
    """Gait pricing of candidate transfers from one state."""

    def __init__(self, tiles: set[Cell], pose: Pose, rules: BilleRules,
                 obstacles: Collection[Cell]):
        self.tiles = tiles
        self.rules = rules
        self.obstacles = obstacles
        self.d0 = pose_costs(tiles, {pose: 0.0}, rules)
        self.layer1: dict[Cell, tuple | None] = {}
        self.evaluated = 0

    def _layer1(self, t: Cell):
        if t in self.layer1:
            return self.layer1[t]
        rest = set(self.tiles)
        rest.discard(t)
        src = {}
        for pose, _tok, w in handling_options(rest, self.tiles, t,
                                              self.rules, pickup=True)[0]:
            if pose in self.d0:
                src[pose] = self.d0[pose] + w
        out = None
        if src:
            d1 = pose_costs(rest, src, self.rules)
            out = (rest, d1, None)
        self.layer1[t] = out
        return out

    def price(self, t: Cell, g: Cell,
              pose_ok: Callable[[set[Cell], Pose], bool] | None = None
              ) -> tuple[float, Pose] | None:
        """Cheapest gait cost of transfer ``t → g`` and its end pose
        (dropoff poses restricted to ``pose_ok(rest, pose)`` if given)."""
        self.evaluated += 1
        lay = self._layer1(t)
        if lay is None:
            return None
        rest, d1, _par = lay
        best = None
        for pose, _tok, w in handling_options(rest, rest, g, self.rules,
                                              pickup=False,
                                              obstacles=self.obstacles)[0]:
            if pose_ok is not None and not pose_ok(rest, pose):
                continue
            if pose in d1:
                c = d1[pose] + w
                if best is None or c < best[0]:
                    best = (c, pose)
        return best


def _yx(c: Cell) -> tuple[int, int]:
    return (c[1], c[0])


def bille_plan(instance: Instance, *, cost=None,
               rules: BilleRules | None = None,
               time_limit: float | None = None, seed: int = 0,
               mode: str = "greedy", k: int = 8, max_eval: int = 400,
               escape_budget: int = 150, weight: float = 3.0,
               max_expansions: int | None = None, restarts: int = 12,
               ribbon: bool = True, access: bool = True,
               jitter: float = 0.5) -> BilleSolveResult:
    """Plan a Bill-E primitive sequence (see module docstring).

    Parameters
    ----------
    instance : Instance
    cost : ignored (the gait weights are ``rules.weights``)
    rules : BilleRules, default ``BilleRules()``
    time_limit : float, optional
        Seconds for all attempts together; on expiry ``failed`` with
        reason ``time_limit``.
    seed : int
        Seeds the randomised restarts (deterministic per seed).
    mode : ``"greedy"`` (phases 1–4) or ``"search"`` (best-first search
        over transfers straight to the target, ``max_expansions`` states).
    k : int
        Gait-feasible candidates priced per greedy step.
    max_eval : int
        Candidates tried per phase and step before moving on.
    escape_budget : int
        Expanded states per escape search.
    weight : float
        Weight of the guide in the best-first priority ``g + weight·H``.
    restarts : int
        Randomised greedy attempts after the deterministic first one
        (ranking noise, varied ``k``); the first success is returned. Each
        attempt is a complete greedy run, so the time limit bounds them.
    ribbon : bool
        Bridge with a two-wide ribbon (phase 1a) before the plain bridge.
    access : bool
        Rank candidates by the access penalty they add first
        (:meth:`_Context.penalty`).
    jitter : float
        Relative ranking noise of the randomised attempts.

    Returns
    -------
    BilleSolveResult
        ``feasible`` with verified primitives, trips, counters and
        ``meta`` (phase counts, attempts, hard locations); or ``failed``
        with ``meta["reason"]`` (``gait_stuck``, ``time_limit``,
        ``no_pose``, ``expansion_limit``); ``infeasible`` when
        :func:`instances.bille.infeasibility_certificate` proves it.
    """
    t0 = time.perf_counter()
    if mode not in ("greedy", "search"):
        raise ValueError("mode must be greedy or search")
    rules = rules or BilleRules()
    res = BilleSolveResult("bille_plan", instance.name, Status.FAILED,
                           meta={"rules": rules.to_dict(), "mode": mode})
    target = frozenset(instance.target)
    if instance.start == target:
        res.status, res.primitives, res.cost = Status.FEASIBLE, [], 0.0
        res.counters = zero_counters()
        return _done(res, t0)
    if res.refuse(instance, rules):
        return _done(res, t0)
    pose0 = res.start
    # keep back time for the final exact conversion (≈ 8 ms per tile)
    search_limit = (None if time_limit is None else
                    time_limit - min(0.3 * time_limit, 0.008 * instance.n
                                     + 0.05))
    ctx = _Context(instance, rules, t0, search_limit, weight)
    if mode == "search":
        budget = 50 * instance.n + 200 if max_expansions is None else (
            max_expansions)
        out = best_first(ctx, frozenset(instance.start), pose0,
                         lambda c: c == target, budget)
        trips = out[0] if isinstance(out, tuple) else None
        if trips is None:
            res.meta["reason"] = out
    else:
        trips = None
        reasons: list[str] = []
        for a in range(max(0, restarts) + 1):
            opts = _attempt_opts(a, seed, k, max_eval, escape_budget, ribbon,
                                 access, jitter)
            meta: dict = {}
            trips = _greedy(ctx, pose0, opts, meta)
            res.meta["attempts"] = a + 1
            if trips is not None:
                res.meta["phases"] = meta["phases"]
                break
            reasons.append(meta["reason"])
            if "stuck" in meta and "stuck" not in res.meta:
                res.meta["stuck"] = meta["stuck"]
            if meta["reason"] == "time_limit" or ctx.late():
                break
        if trips is None:
            first = reasons[0]
            res.meta["reason"] = (
                "time_limit" if reasons[-1] == "time_limit" or ctx.late()
                else first + (f" [{len(reasons)} attempts]"
                              if len(reasons) > 1 else ""))
            res.meta["attempt_reasons"] = reasons
    if trips is None:
        return _done(res, t0)
    conv = convert_trips(instance, trips, rules)
    if not conv.ok:  # pragma: no cover - every trip was priced feasible
        res.meta["reason"] = f"internal error: {conv.reason}"
        return _done(res, t0)
    res.status = Status.FEASIBLE
    res.primitives = conv.primitives
    res.cost = conv.gait_makespan
    res.counters = conv.counters
    res.trips = list(trips)
    res.meta["hard_locations"] = conv.hard_locations
    res.lower_bound = gait_lower_bound(instance, rules)
    return _done(res, t0)


@dataclass
class _Opts:
    k: int
    max_eval: int
    escape_budget: int
    ribbon: bool
    access: bool
    rng: random.Random | None
    jitter: float
    per_source: int = 2
    far: bool = True
    leaves: bool = True
    scaffold: bool = True


def _attempt_opts(a: int, seed: int, k: int, max_eval: int,
                  escape_budget: int, ribbon: bool, access: bool,
                  jitter: float) -> _Opts:
    """Attempt ``a``'s strategy: 0 the deterministic default (far sources
    first), 1 deterministic GLC order (nearest pairs first), then seeded
    random variants (ranking noise, ``k``, source order, ribbon, access)."""
    if a == 0:
        return _Opts(k, max_eval, escape_budget, ribbon, access, None,
                     jitter)
    if a == 1:
        return _Opts(k, max_eval, escape_budget, ribbon, access, None,
                     jitter, far=False)
    rng = random.Random(f"bille_plan:{seed}:{a}")
    return _Opts(rng.choice((k, 2 * k, max(2, k // 2))), max_eval,
                 escape_budget, ribbon and rng.random() < 0.8,
                 access and rng.random() < 0.8, rng, jitter,
                 per_source=rng.choice((1, 2, 3)), far=rng.random() < 0.7)


class _Context:
    def __init__(self, instance: Instance, rules: BilleRules, t0: float,
                 time_limit: float | None, weight: float):
        self.start = frozenset(instance.start)
        self.target = frozenset(instance.target)
        self.obstacles = frozenset(instance.obstacles)
        self.rules = rules
        self.deadline = None if time_limit is None else t0 + time_limit
        self.weight = weight
        x0, y0, x1, y1 = bounding_box(instance.start | instance.target)
        m = 2
        self.box = (x0 - m, y0 - m, x1 + m, y1 + m)
        phi = {c: 0 for c in self.target}
        queue = deque(self.target)
        while queue:
            c = queue.popleft()
            for nb in neighbours(c):
                if nb not in phi and self.inside(nb):
                    phi[nb] = phi[c] + 1
                    queue.append(nb)
        self.phi = phi
        self._pen: dict[frozenset[Cell], int] = {}

    def inside(self, c: Cell) -> bool:
        b = self.box
        return b[0] <= c[0] <= b[2] and b[1] <= c[1] <= b[3]

    def late(self) -> bool:
        return self.deadline is not None and time.perf_counter() > (
            self.deadline)

    def penalty(self, tiles: frozenset[Cell]) -> int:
        """Access penalty: empty target cells no pose could fill now plus
        misplaced tiles no pose could lift now (front-on test with the
        ``front_clear`` rule; reachability ignored). Cached."""
        v = self._pen.get(tiles)
        if v is not None:
            return v
        v = 0
        if self.rules.assist:  # every cell has an (assisted) pose
            self._pen[tiles] = v
            return v
        rules = self.rules
        for q in self.target - tiles:
            if not handling_options(tiles, tiles, q, rules,
                                    pickup=False)[0]:
                v += 1
        for c in tiles - self.target:
            rest = tiles - {c}
            if not handling_options(rest, tiles, c, rules, pickup=True)[0]:
                v += 1
        self._pen[tiles] = v
        return v

    def dist(self, c: Cell) -> int:
        """Manhattan distance from ``c`` to T (the BFS inside the box)."""
        v = self.phi.get(c)
        if v is None:
            v = min(manhattan(c, t) for t in self.target)
        return v

    def h(self, c: Cell) -> float:
        """Guide term of a tile: 0 on T, else 3 + distance to T."""
        return 0.0 if c in self.target else 3.0 + self.phi[c]


def _progress(tiles: Collection[Cell], target: frozenset[Cell]) -> tuple:
    overlap = set(tiles) & target
    if not overlap:
        dist = [min(manhattan(c, t) for t in target) for c in tiles]
        gap = min(dist)
        return (0, -gap, sum(1 for d in dist if d <= gap + 1))
    return (1, len(components(overlap)[0]), len(overlap))


def _greedy(ctx: _Context, pose: Pose, opts: _Opts,
            meta: dict) -> list[Trip] | None:
    """Phases 1–4; returns the trips or ``None`` (reason in ``meta``)."""
    tiles = set(ctx.start)
    target = ctx.target
    trips: list[Trip] = []
    phases = {"ribbon": 0, "bridge": 0, "growth": 0, "place": 0,
              "scaffold": 0, "escape": 0, "escape_trips": 0}
    meta["phases"] = phases
    while tiles != target:
        if ctx.late():
            meta["reason"] = "time_limit"
            return None
        step = _Step(tiles, pose, ctx.rules, ctx.obstacles)
        rem = removable_tiles(tiles)
        pen0 = ctx.penalty(frozenset(tiles)) if opts.access else 0
        chosen = None
        for phase, cands, pose_ok in _phases(ctx, tiles, rem, opts):
            chosen = _pick(ctx, step, cands, opts, pen0, pose_ok)
            if chosen is not None:
                phases[phase] += 1
                break
        if chosen is not None:
            (t, g), end = chosen
            trips.append((t, g))
            tiles.discard(t)
            tiles.add(g)
            pose = end
            continue
        if opts.scaffold and tiles & target:
            macro = _scaffold(ctx, step, rem, opts)
            if macro is not None:
                for (t, g) in macro[0]:
                    trips.append((t, g))
                    tiles.discard(t)
                    tiles.add(g)
                pose = macro[1]
                phases["scaffold"] += 1
                continue
        p0 = _progress(tiles, target)
        out = best_first(ctx, frozenset(tiles), pose,
                         lambda c, p0=p0: _progress(c, target) > p0,
                         opts.escape_budget)
        if not isinstance(out, tuple):
            meta["reason"] = ("time_limit" if out == "time_limit" else
                              f"gait_stuck: no gait-feasible progress "
                              f"after {len(trips)} transfers ({out})")
            meta["transfers_before_failure"] = len(trips)
            meta["stuck"] = blockers(tiles, target, ctx.rules)
            return None
        more, end_tiles, pose = out
        phases["escape"] += 1
        phases["escape_trips"] += len(more)
        trips.extend(more)
        tiles = set(end_tiles)
    return trips


def _block_steps(tiles: set[Cell], dist: dict[Cell, int], gap: int,
                 ctx: _Context) -> set[Cell]:
    """Empty cells that extend a 2×2 block of tiles near the front (its
    nearest cell within ``gap + 1`` of T) by one row towards T: the two
    cells beside one face of the block, when nearer to T than the block.
    A ribbon grown this way stays two wide and can turn (MODEL.md §2: a
    one-wide line can only be extended straight)."""
    out: set[Cell] = set()
    for (x, y) in tiles:
        blk = ((x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1))
        if not all(c in tiles for c in blk[1:]):
            continue
        bd = min(dist[c] for c in blk)
        if bd > gap + 1:
            continue
        for pair in (((x + 2, y), (x + 2, y + 1)),
                     ((x - 1, y), (x - 1, y + 1)),
                     ((x, y + 2), (x + 1, y + 2)),
                     ((x, y - 1), (x + 1, y - 1))):
            if any(c in ctx.obstacles for c in pair):
                continue
            if min(ctx.dist(c) for c in pair) >= bd:
                continue
            out.update(c for c in pair if c not in tiles)
    return out


def _scaffold(ctx: _Context, step: _Step, rem: set[Cell], opts: _Opts,
              tries: int = 6):
    """Scaffold macro (after the overlap, when phases 2–3 are stuck): an
    empty target cell ``q`` with a tile at ``q−h`` but none at ``q−2h``
    gets a helper tile at ``z = q−2h`` (outside T) so that the pose
    ``(z, q−h)`` can fill ``q``; both transfers use sources off T and are
    priced by the two-layer search. ``z`` stays behind as a misplaced
    leaf with the run ``q−h, q`` behind it, so a later growth step can
    lift it. Returns ``([(t1, z), (t2, q)], end pose)`` or ``None``; ``P``
    grows by the second transfer."""
    tiles, target = step.tiles, ctx.target
    kset = components(tiles & target)[0]
    src = sorted(rem - target, key=_yx)
    if not src:
        return None
    opts_q = []
    for q in target - tiles:
        for hx, hy in ((1, 0), (0, 1), (-1, 0), (0, -1)):
            f = (q[0] - hx, q[1] - hy)
            z = (q[0] - 2 * hx, q[1] - 2 * hy)
            if (f in tiles and z not in tiles and z not in target
                    and z not in ctx.obstacles and ctx.inside(z)
                    and (q[0] + hx, q[1] + hy) not in tiles):
                grow = any(nb in kset for nb in neighbours(q))
                opts_q.append((not grow, _yx(q), z, q))
    opts_q.sort()
    for _g, _k, z, q in opts_q[:tries]:
        best = None
        for t in src:
            pr = step.price(t, z)
            if pr is not None and (best is None or pr[0] < best[0]):
                best = (pr[0], t, pr[1])
        if best is None:
            continue
        _c, t1, end1 = best
        after = (tiles - {t1}) | {z}
        step2 = _Step(after, end1, ctx.rules, ctx.obstacles)
        best2 = None
        for t in sorted(removable_tiles(after) - target - {z}, key=_yx):
            pr = step2.price(t, q)
            if pr is not None and (best2 is None or pr[0] < best2[0]):
                best2 = (pr[0], t, pr[1])
        if best2 is not None:
            return [(t1, z), (best2[1], q)], best2[2]
    return None


def _dead_leaves(tiles: Collection[Cell], target: frozenset[Cell],
                 near: tuple[Cell, ...]) -> int:
    """Misplaced *dead leaves* around the cells ``near`` (within distance
    2): tiles off T with one tile neighbour ``N`` and no tile at
    ``2N − c``, so no pose faces them (a front-on pickup of a leaf needs
    the straight run ``c, N, 2N − c``, and ``2N − c`` cannot be filled
    from ``N``: a pose with its back foot on a leaf is unreachable). The
    greedy avoids creating them (ranked by the change)."""
    out = 0
    seen = set()
    for z in near:
        for dx in range(-2, 3):
            for dy in range(-2 + abs(dx), 3 - abs(dx)):
                c = (z[0] + dx, z[1] + dy)
                if c in seen or c not in tiles or c in target:
                    continue
                seen.add(c)
                nbs = [nb for nb in neighbours(c) if nb in tiles]
                if len(nbs) == 1:
                    n = nbs[0]
                    if (2 * n[0] - c[0], 2 * n[1] - c[1]) not in tiles:
                        out += 1
    return out


def _two_wide(rest: set[Cell], pose: Pose) -> bool:
    """Ribbon pose test: the front foot has a tile beside it (across the
    heading), so the strip being extended is two wide there."""
    (fx, fy), (hx, hy) = pose.front, pose.heading
    return (fx + hy, fy - hx) in rest or (fx - hy, fy + hx) in rest


def _phases(ctx: _Context, tiles: set[Cell], rem: set[Cell], opts: _Opts):
    """Yield ``(phase, ranked candidates (class, t, g), pose filter)`` in
    phase order. Every candidate strictly increases :func:`_progress`.
    With ``opts.far`` the sources are ranked by their distance inside C
    from the front (C ∩ T, else the tiles nearest T), farthest first, so
    the material is drained from its tail ends and stays peelable."""
    target = ctx.target
    overlap = tiles & target
    if not overlap:
        dist = {c: ctx.dist(c) for c in tiles}
        gap = min(dist.values())
        sd = bfs_from([c for c in tiles if dist[c] == gap], tiles)
        fringe = {p for c in tiles for p in neighbours(c)
                  if p not in tiles and p not in ctx.obstacles}
        fd = {p: ctx.dist(p) for p in fringe}
        dec = {p for p in fringe if fd[p] == gap - 1}
        far = {t for t in rem if dist[t] > gap + 1}
        if opts.ribbon:
            cells = _block_steps(tiles, dist, gap, ctx)
            if cells:
                cands = [x for x in _pairs(tiles, rem, cells, 0, opts.rng)
                         if x[2] in dec or x[1] in far]
                yield "ribbon", _far(cands, sd, opts), None
            side = {p for p in fringe if fd[p] in (gap, gap + 1)}
            cands = (_pairs(tiles, rem, dec, 0, opts.rng)
                     + _pairs(tiles, far, side, 1, opts.rng))
            cands.sort(key=lambda x: x[0])
            yield "ribbon", _far(cands, sd, opts), _two_wide
        yield "bridge", _far(_pairs(tiles, rem, dec, 0, opts.rng), sd,
                             opts), None
        return
    kset = components(overlap)[0]
    sd = bfs_from(overlap, tiles)
    empty_t = target - tiles
    grow = {g for g in empty_t if any(nb in kset for nb in neighbours(g))}
    yield "growth", _far(_pairs(tiles, rem - kset, grow, 0, opts.rng), sd,
                         opts), None
    yield "place", _far(_pairs(tiles, rem - target, set(empty_t), 0,
                               opts.rng), sd, opts), None


def _far(cands: list, sd: dict[Cell, int], opts: _Opts) -> list:
    """Stable re-rank: class first, then sources farthest inside C (with
    noise on randomised attempts); no-op unless ``opts.far``."""
    if not opts.far:
        return cands
    if opts.rng is None:
        return sorted(cands, key=lambda x: (x[0], -sd.get(x[1], 0)))
    noise = {t: 3 * opts.rng.random() for t in sorted({x[1] for x in cands})}
    return sorted(cands, key=lambda x: (x[0], -sd.get(x[1], 0) - noise[x[1]]))


def _pairs(tiles: set[Cell], src: Collection[Cell], dst: Collection[Cell],
           cls: int = 0, rng: random.Random | None = None
           ) -> list[tuple[int, Cell, Cell]]:
    """Candidate transfers ``(cls, t, g)`` with ``g`` touching
    ``C ∖ {t}``, ranked by ``d(t, g)`` (ties: ``(y, x)`` of g, then t);
    with ``rng`` the distance gets noise in ``[0, 2)``."""
    out = []
    for t in src:
        for g in dst:
            if g != t and any(nb in tiles and nb != t
                              for nb in neighbours(g)):
                out.append((cls, t, g))
    if rng is None:
        out.sort(key=lambda x: (manhattan(x[1], x[2]), _yx(x[2]),
                                _yx(x[1])))
    else:
        noise = {x: 2 * rng.random() for x in sorted(out)}
        out.sort(key=lambda x: (manhattan(x[1], x[2]) + noise[x],
                                _yx(x[2]), _yx(x[1])))
    return out


def _pick(ctx: _Context, step: _Step, cands: list, opts: _Opts, pen0: int,
          pose_ok):
    """Price candidates in rank order until ``k`` are gait-feasible; return
    the best ``((t, g), end pose)`` by (leaves < 2 pickable tiles, class,
    added access penalty, gait cost, d, (y, x))."""
    best = None
    found = 0
    rng = opts.rng
    per_src: dict[Cell, int] = {}
    for i, (cls, t, g) in enumerate(cands):
        if i >= opts.max_eval or found >= opts.k or ctx.late():
            break
        if per_src.get(t, 0) >= opts.per_source:
            continue
        priced = step.price(t, g, pose_ok)
        if priced is None:
            continue
        found += 1
        per_src[t] = per_src.get(t, 0) + 1
        after = (step.tiles - {t}) | {g}
        stuck = mobility(after, step.rules, 2) < 2
        dpen = (max(0, ctx.penalty(frozenset(after)) - pen0)
                if opts.access else 0)
        dead = (_dead_leaves(after, ctx.target, (t, g))
                - _dead_leaves(step.tiles, ctx.target, (t, g))
                if opts.leaves and not step.rules.side_handling else 0)
        c = priced[0]
        if rng is not None:
            c *= 1 + opts.jitter * rng.random()
        key = (stuck, cls, dead, dpen, c, manhattan(t, g), _yx(g), _yx(t))
        if best is None or key < best[0]:
            best = (key, (t, g), priced[1])
    if best is None:
        return None
    return best[1], best[2]


def blockers(tiles: Collection[Cell], target: Collection[Cell],
             rules: BilleRules) -> dict[str, dict[str, int]]:
    """Why a configuration is stuck: misplaced tiles (``C ∖ T``) by the
    first thing that stops a front-on pickup — ``cut`` (not removable),
    ``no_pose`` (no tiles at ``q−h, q−2h``), ``front_clear``,
    ``max_neighbours`` or ``ok`` (liftable by some pose, reachability
    ignored) — and empty target cells by the same dropoff tests."""
    tiles = set(tiles)
    rem = removable_tiles(tiles)
    mis: dict[str, int] = {}
    for c in tiles - set(target):
        if c not in rem:
            why = "cut"
        else:
            why = _why(tiles, tiles - {c}, c, rules, True)
        mis[why] = mis.get(why, 0) + 1
    emp: dict[str, int] = {}
    for q in set(target) - tiles:
        why = _why(tiles, tiles, q, rules, False)
        emp[why] = emp.get(why, 0) + 1
    return {"misplaced": mis, "empty_target": emp}


def _why(tiles: set[Cell], stand: set[Cell], q: Cell, rules: BilleRules,
         pickup: bool) -> str:
    opts, rs = handling_options(stand, tiles if pickup else stand, q, rules,
                                pickup=pickup)
    if opts:
        return "ok"
    if not rs:
        return "no_pose"
    return "front_clear" if "front_clear" in rs else rs[0]


def mobility(tiles: Collection[Cell], rules: BilleRules,
             enough: int | None = None) -> int:
    """Number of removable tiles some pose could pick up front-on under
    ``rules`` (reachability ignored); stops counting at ``enough``. The
    greedy avoids transfers that leave fewer than 2 (a cheap guard against
    gait dead ends)."""
    tiles = set(tiles)
    count = 0
    for t in removable_tiles(tiles):
        if handling_options(tiles - {t}, tiles, t, rules, pickup=True)[0]:
            count += 1
            if enough is not None and count >= enough:
                break
    return count


def pose_costs(tiles: Collection[Cell], sources, rules: BilleRules
               ) -> dict[tuple[Cell, Cell], float]:
    """Cheapest locomotion cost of every pose on ``tiles`` from the
    weighted ``sources`` — the distances of
    :func:`instances.bille.pose_distances` without parents, with the
    primitive table inlined (keys are plain ``(back, front)`` tuples,
    equal to :class:`Pose`). The planner's hot loop."""
    w = [rules.weight(p) for p in LOCOMOTION]
    dist: dict[tuple[Cell, Cell], float] = {}
    best: dict[tuple[Cell, Cell], float] = {}
    heap = []
    for p, d in sources.items():
        key = (tuple(p[0]), tuple(p[1]))
        if d < best.get(key, math.inf):
            best[key] = d
            heap.append((d, key))
    heapq.heapify(heap)
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        d, pose = pop(heap)
        if pose in dist:
            continue
        dist[pose] = d
        (bx, by), (fx, fy) = b, f = pose
        hx, hy = fx - bx, fy - by
        for k, new in enumerate((
                (f, (fx + hx, fy + hy)),                # forward
                ((bx - hx, by - hy), b),                # backward
                (b, (bx + hy, by - hx)),                # front_cw
                (b, (bx - hy, by + hx)),                # front_ccw
                (f, (fx + hy, fy - hx)),                # forward_cw
                (f, (fx - hy, fy + hx)),                # forward_ccw
                (b, (bx - hx, by - hy)),                # turn_cw
                (b, (bx - hx, by - hy)))):              # turn_ccw
            land = new[0] if k == 1 else new[1]
            if land not in tiles or new in dist:
                continue
            nd = d + w[k]
            if nd < best.get(new, math.inf):
                best[new] = nd
                push(heap, (nd, new))
    return dist


def transfers(tiles: frozenset[Cell], pose: Pose, rules: BilleRules,
              obstacles: Collection[Cell] = (),
              inside: Callable[[Cell], bool] | None = None
              ) -> list[tuple[Cell, Cell, float, Pose]]:
    """Every gait-feasible transfer from ``(tiles, pose)``: tuples
    ``(t, q, cost, end pose)`` with the cheapest cost per ``(t, q)``.
    One layer-0 Dijkstra, then one layer-1 Dijkstra per pickable tile."""
    d0 = pose_costs(tiles, {pose: 0.0}, rules)
    wd = rules.weight(DROPOFF)
    out = []
    for tt in sorted(removable_tiles(tiles), key=_yx):
        rest = set(tiles)
        rest.discard(tt)
        src = {}
        for p, _tok, w in handling_options(rest, tiles, tt, rules,
                                           pickup=True)[0]:
            if p in d0:
                src[p] = d0[p] + w
        if not src:
            continue
        d1 = pose_costs(rest, src, rules)
        best: dict[Cell, tuple[float, Pose]] = {}
        for (b, f), dist in d1.items():
            p = Pose(b, f)
            for qq in p.around():
                if (qq == tt or qq in rest or qq in obstacles
                        or (inside is not None and not inside(qq))):
                    continue
                if qq in best and best[qq][0] <= dist + min(
                        wd, rules.assist_cost):
                    continue
                c = None
                if handling_check(rest, p, rules, pickup=False,
                                  q=qq)[0] is None:
                    c = dist + wd
                if rules.assist and (c is None or rules.assist_cost < wd):
                    c = dist + rules.assist_cost
                if c is not None and (qq not in best or c < best[qq][0]):
                    best[qq] = (c, p)
        for qq, (c, p) in best.items():
            out.append((tt, qq, c, p))
    return out


def best_first(ctx: _Context, tiles0: frozenset[Cell], pose0: Pose,
               is_goal: Callable[[frozenset[Cell]], bool], budget: int):
    """Best-first search over macro states ``(C, pose)`` whose edges are
    all gait-feasible transfers (:func:`transfers`, priced exactly).

    Priority ``g + weight·(H + 3·A)`` with ``H = Σ_{c ∈ C∖T} (3 + φ(c))``
    (φ the distance to T) and ``A`` the access penalty
    (:meth:`_Context.penalty`), evaluated lazily when a state is first
    popped. A guide, not admissible. Tiles stay in ``bbox(S ∪ T) + 2``.
    Returns ``(trips, tiles, pose)`` of the first goal popped, or a reason
    string."""
    tie = itertools.count()
    w = ctx.weight
    h0 = sum(ctx.h(c) for c in tiles0)
    a0 = ctx.penalty(tiles0)
    # entries: (priority, tie, g, H, A of parent, parent id, t, q, pose,
    #           evaluated)
    heap = [(w * (h0 + 3 * a0), next(tie), 0.0, h0, a0, -1, None, None,
             pose0, True)]
    nodes: list[tuple[int, Cell | None, Cell | None]] = []
    configs: list[frozenset[Cell]] = []
    closed: set = set()
    expanded = 0
    while heap:
        _f, _t, g, hh, aa, par, t, q, pose, done = heapq.heappop(heap)
        tiles = tiles0 if par < 0 else (configs[par] - {t}) | {q}
        key = (tiles, pose)
        if key in closed:
            continue
        if not done:
            a = ctx.penalty(tiles)
            if a > aa:
                heapq.heappush(heap, (g + w * (hh + 3 * a), next(tie), g,
                                      hh, a, par, t, q, pose, True))
                continue
            aa = a
        closed.add(key)
        nodes.append((par, t, q))
        configs.append(tiles)
        me = len(nodes) - 1
        if par >= 0 and is_goal(tiles):
            trips = []
            node = me
            while nodes[node][0] >= 0:
                pr, x, y = nodes[node]
                trips.append((x, y))
                node = pr
            trips.reverse()
            return trips, tiles, pose
        expanded += 1
        if expanded > budget:
            return "expansion_limit"
        if ctx.late():
            return "time_limit"
        for tt, qq, c, p in transfers(tiles, pose, ctx.rules,
                                      ctx.obstacles, ctx.inside):
            nh = hh - ctx.h(tt) + ctx.h(qq)
            ng = g + c
            heapq.heappush(heap, (ng + w * (nh + 3 * aa), next(tie), ng, nh,
                                  aa, me, tt, qq, p, False))
    return "search space exhausted"


def _done(res: BilleSolveResult, t0: float) -> BilleSolveResult:
    res.runtime_s = time.perf_counter() - t0
    return res
