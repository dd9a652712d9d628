"""Gait-aware GLC-like planner for the Bill-E model (ALGORITHMS.md §8,
gait-aware idea 1).

Each step is one transfer ``t → g``, chosen by GLC's phases (ALGORITHMS.md
§3.2), each with a strict progress measure ``P``:

1. *bridge* (``C ∩ T = ∅``): drop cells one step nearer to T than the
   current gap, any removable tile (the gap shrinks by one);
2. *growth*: K the largest component of ``C ∩ T``, N the empty target cells
   touching K, L the removable tiles outside K (``|K|`` grows);
3. *place* (when no growth pair is gait-feasible): removable tiles outside
   T onto any empty target cell touching ``C ∖ {t}`` (``|C ∩ T|`` grows);
4. *escape* (when 1–3 are stuck): a bounded best-first search over
   gait-feasible transfers (:func:`best_first`) for the cheapest-looking
   sequence that reaches a configuration with larger ``P``.

``P = (0, −gap)`` before the overlap, ``(1, |K|, |C ∩ T|)`` after, so it
grows with every step and the planner terminates. Candidates of 1–3 are
ranked by Manhattan distance ``d(t, g)`` (ties: smallest ``(y, x)`` of g,
then t); the first ``k`` gait-feasible ones are priced by the two-layer
search of ALGORITHMS.md §8 from the current pose (walk + pickup + carry +
dropoff; one layer-0 Dijkstra per step, one layer-1 Dijkstra per candidate
tile), and the cheapest is applied. So the planner only ever applies
operations the robot can do. At the end the whole trip sequence is
converted exactly (:func:`instances.bille.convert_trips`, a DP over end
poses) and replayed by :func:`instances.bille.verify_gait`.

It is incomplete under the hardware rules (GLC's completeness proof does
not survive them, and many instances are gait-infeasible) and reports
``failed`` with ``meta["reason"]`` when stuck. ``mode="search"`` runs
:func:`best_first` to the target directly.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections import deque
from collections.abc import Callable, Collection

from instances.bille import (
    DROPOFF,
    PICKUP,
    BilleRules,
    BilleSolveResult,
    Pose,
    convert_trips,
    default_pose,
    handling_check,
    infeasibility_certificate,
    pose_distances,
    poses_facing,
    zero_counters,
)
from instances.config import components, removable_tiles
from instances.geometry import Cell, bounding_box, manhattan, neighbours
from instances.instance import Instance, InstanceError
from instances.result import Status

Trip = tuple[Cell, Cell]


class _Step:
    """Gait pricing of candidate transfers from one state."""

    def __init__(self, tiles: set[Cell], pose: Pose, rules: BilleRules,
                 obstacles: Collection[Cell]):
        self.tiles = tiles
        self.rules = rules
        self.obstacles = obstacles
        self.d0, self.par0 = pose_distances(tiles, {pose: 0.0}, rules)
        self.layer1: dict[Cell, tuple | None] = {}
        self.evaluated = 0

    def _layer1(self, t: Cell):
        if t in self.layer1:
            return self.layer1[t]
        rest = set(self.tiles)
        rest.discard(t)
        wp = self.rules.weight(PICKUP)
        src = {}
        for pose in poses_facing(rest, t):
            if pose in self.d0 and handling_check(
                    self.tiles, pose, self.rules, pickup=True,
                    check_connected=False)[0] is None:
                src[pose] = self.d0[pose] + wp
        out = None
        if src:
            d1, par1 = pose_distances(rest, src, self.rules)
            out = (rest, d1, par1)
        self.layer1[t] = out
        return out

    def price(self, t: Cell, g: Cell) -> tuple[float, Pose] | None:
        """Cheapest gait cost of transfer ``t → g`` and its end pose."""
        self.evaluated += 1
        lay = self._layer1(t)
        if lay is None:
            return None
        rest, d1, _par = lay
        wd = self.rules.weight(DROPOFF)
        best = None
        for pose in poses_facing(rest, g):
            if pose in d1 and handling_check(
                    rest, pose, self.rules, pickup=False,
                    obstacles=self.obstacles)[0] is None:
                c = d1[pose] + wd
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
               max_expansions: int | None = None) -> BilleSolveResult:
    """Plan a Bill-E primitive sequence (see module docstring).

    Parameters
    ----------
    instance : Instance
    cost : ignored (the gait weights are ``rules.weights``)
    rules : BilleRules, default ``BilleRules()``
    time_limit : float, optional
        Seconds; on expiry ``failed`` with reason ``time_limit``.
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

    Returns
    -------
    BilleSolveResult
        ``feasible`` with verified primitives, trips, counters and
        ``meta`` (phase counts, hard locations); or ``failed`` with
        ``meta["reason"]`` (``gait_stuck``, ``time_limit``, ``no_pose``,
        ``expansion_limit``); ``infeasible`` when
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
    try:
        pose0 = default_pose(instance)
    except InstanceError as e:
        res.meta["reason"] = f"no_pose: {e}"
        return _done(res, t0)
    res.start = pose0
    cert = infeasibility_certificate(instance, rules)
    if cert is not None:
        res.status = Status.INFEASIBLE
        res.meta["reason"] = f"gait_infeasible: {cert}"
        return _done(res, t0)
    ctx = _Context(instance, rules, t0, time_limit, weight)
    if mode == "search":
        budget = 50 * instance.n + 200 if max_expansions is None else (
            max_expansions)
        out = best_first(ctx, frozenset(instance.start), pose0,
                         lambda c: c == target, budget)
        trips = out[0] if isinstance(out, tuple) else None
        if trips is None:
            res.meta["reason"] = out
    else:
        trips = _greedy(ctx, pose0, k, max_eval, escape_budget, res.meta)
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
    from solvers.bille_astar import gait_lower_bound
    res.lower_bound = gait_lower_bound(instance, rules)
    return _done(res, t0)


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
        fc = self.rules.front_clear
        v = 0
        for q in self.target - tiles:
            if not any(not fc or p.target_ahead() not in tiles
                       for p in poses_facing(tiles, q)):
                v += 1
        for c in tiles - self.target:
            rest = tiles - {c}
            if not any(not fc or p.target_ahead() not in tiles
                       for p in poses_facing(rest, c)):
                v += 1
        self._pen[tiles] = v
        return v

    def h(self, c: Cell) -> float:
        """Guide term of a tile: 0 on T, else 3 + distance to T."""
        return 0.0 if c in self.target else 3.0 + self.phi[c]


def _progress(tiles: Collection[Cell], target: frozenset[Cell]) -> tuple:
    overlap = set(tiles) & target
    if not overlap:
        return (0, -min(manhattan(c, t) for c in tiles for t in target))
    return (1, len(components(overlap)[0]), len(overlap))


def _greedy(ctx: _Context, pose: Pose, k: int, max_eval: int,
            escape_budget: int, meta: dict) -> list[Trip] | None:
    """Phases 1–4; returns the trips or ``None`` (reason in ``meta``)."""
    tiles = set(ctx.start)
    target = ctx.target
    trips: list[Trip] = []
    phases = {"bridge": 0, "growth": 0, "place": 0, "escape": 0,
              "escape_trips": 0}
    meta["phases"] = phases
    while tiles != target:
        if ctx.late():
            meta["reason"] = "time_limit"
            return None
        step = _Step(tiles, pose, ctx.rules, ctx.obstacles)
        rem = removable_tiles(tiles)
        chosen = None
        for phase, cands in _phases(tiles, target, rem, ctx.obstacles):
            chosen = _pick(step, cands, k, max_eval)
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
        p0 = _progress(tiles, target)
        out = best_first(ctx, frozenset(tiles), pose,
                         lambda c, p0=p0: _progress(c, target) > p0,
                         escape_budget)
        if not isinstance(out, tuple):
            meta["reason"] = (f"gait_stuck: no gait-feasible progress "
                              f"after {len(trips)} transfers ({out})")
            meta["transfers_before_failure"] = len(trips)
            return None
        more, end_tiles, pose = out
        phases["escape"] += 1
        phases["escape_trips"] += len(more)
        trips.extend(more)
        tiles = set(end_tiles)
    return trips


def _phases(tiles: set[Cell], target: frozenset[Cell], rem: set[Cell],
            obstacles: frozenset[Cell]):
    """Yield ``(phase, candidate pairs sorted by rank)`` in phase order."""
    overlap = tiles & target
    if not overlap:
        dmin = min(manhattan(c, t) for c in tiles for t in target)
        drops = {p for c in tiles for p in neighbours(c)
                 if p not in tiles and p not in obstacles
                 and min(manhattan(p, t) for t in target) == dmin - 1}
        yield "bridge", _pairs(tiles, rem, drops)
        return
    kset = components(overlap)[0]
    empty_t = target - tiles
    grow = {g for g in empty_t if any(nb in kset for nb in neighbours(g))}
    yield "growth", _pairs(tiles, rem - kset, grow)
    yield "place", _pairs(tiles, rem - target, set(empty_t))


def _pairs(tiles: set[Cell], src: Collection[Cell], dst: Collection[Cell]
           ) -> list[Trip]:
    out = []
    for t in src:
        for g in dst:
            if g != t and any(nb in tiles and nb != t
                              for nb in neighbours(g)):
                out.append((t, g))
    out.sort(key=lambda tg: (manhattan(*tg), _yx(tg[1]), _yx(tg[0])))
    return out


def _pick(step: _Step, cands: list[Trip], k: int, max_eval: int):
    best = None
    found = 0
    for i, (t, g) in enumerate(cands):
        if i >= max_eval or found >= k:
            break
        priced = step.price(t, g)
        if priced is None:
            continue
        found += 1
        after = (step.tiles - {t}) | {g}
        stuck = mobility(after, step.rules, 2) < 2
        key = (stuck, priced[0], manhattan(t, g), _yx(g), _yx(t))
        if best is None or key < best[0]:
            best = (key, (t, g), priced[1])
    if best is None:
        return None
    return best[1], best[2]


def mobility(tiles: Collection[Cell], rules: BilleRules,
             enough: int | None = None) -> int:
    """Number of removable tiles some pose could pick up front-on under
    ``rules`` (reachability ignored); stops counting at ``enough``. The
    greedy avoids transfers that leave fewer than 2 (a cheap guard against
    gait dead ends)."""
    tiles = set(tiles)
    count = 0
    for t in removable_tiles(tiles):
        rest = tiles - {t}
        if any(handling_check(tiles, p, rules, pickup=True,
                              check_connected=False)[0] is None
               for p in poses_facing(rest, t)):
            count += 1
            if enough is not None and count >= enough:
                break
    return count


def transfers(tiles: frozenset[Cell], pose: Pose, rules: BilleRules,
              obstacles: Collection[Cell] = (),
              inside: Callable[[Cell], bool] | None = None
              ) -> list[tuple[Cell, Cell, float, Pose]]:
    """Every gait-feasible transfer from ``(tiles, pose)``: tuples
    ``(t, q, cost, end pose)`` with the cheapest cost per ``(t, q)``.
    One layer-0 Dijkstra, then one layer-1 Dijkstra per pickable tile."""
    d0, _p0 = pose_distances(tiles, {pose: 0.0}, rules)
    wp, wd = rules.weight(PICKUP), rules.weight(DROPOFF)
    out = []
    for tt in sorted(removable_tiles(tiles), key=_yx):
        rest = set(tiles)
        rest.discard(tt)
        src = {}
        for p in poses_facing(rest, tt):
            if p in d0 and handling_check(tiles, p, rules, pickup=True,
                                          check_connected=False)[0] is None:
                src[p] = d0[p] + wp
        if not src:
            continue
        d1, _p1 = pose_distances(rest, src, rules)
        best: dict[Cell, tuple[float, Pose]] = {}
        for p, dist in d1.items():
            qq = p.target
            if (qq == tt or qq in rest or qq in obstacles
                    or (inside is not None and not inside(qq))):
                continue
            c = dist + wd
            if qq in best and best[qq][0] <= c:
                continue
            if handling_check(rest, p, rules, pickup=False)[0] is None:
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
