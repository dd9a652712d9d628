"""Property tests of the verifier against the networkx reference checker.

Random legal operation sequences (a random walk with random legal pickups
and dropoffs on random polyominoes) must be accepted with the reference's
counters; one mutation that makes a sequence illegal must be rejected at
exactly the mutated index, with the reference agreeing. The verifier's
local 3×3 + lock-step connectivity test is cross-checked against a full
networkx test on thousands of (polyomino, removed tile) pairs.
"""

from __future__ import annotations

import random

import networkx as nx
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from instances import Instance, Schedule
from instances.verify import (
    _ARCS,
    _RING,
    _connected_full,
    _ring_mask,
    _still_connected,
    pack,
    unpack,
    verify,
)

try:  # run as the ``tests`` package or with tests/ on sys.path
    from tests import independent as ind
    from tests.shapes import comb, random_polyomino, ring, spiral, u_shape
except ImportError:
    import independent as ind
    from shapes import comb, random_polyomino, ring, spiral, u_shape

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def _case(seed: int, n: int, length: int, nmax: int = 18,
          lmax: int = 60):
    """A random polyomino and a random legal sequence on it. The sizes
    ``n``, ``length`` are hypothesis's (which favours tiny values) 30% of
    the time, otherwise uniform up to ``nmax``, ``lmax``."""
    rng = random.Random(seed)
    if rng.random() < 0.7:
        n, length = rng.randint(2, nmax), rng.randint(1, lmax)
    start = random_polyomino(n, rng)
    robot = rng.choice(sorted(start))
    ops = ind.random_legal_schedule(start, robot, length, rng)
    return rng, start, robot, ops


def _run(start, target, robot, ops, sched_robot=None, obstacles=()):
    instance = Instance(frozenset(start), frozenset(target), robot,
                        "prop", frozenset(obstacles))
    sched_robot = robot if sched_robot is None else sched_robot
    ref = ind.check(start, target, robot, ops, schedule_robot=sched_robot,
                    obstacles=obstacles)
    verdicts = [verify(instance, Schedule(sched_robot, tuple(ops)),
                       local_check=local) for local in (True, False)]
    return ref, verdicts


seeds = st.integers(0, 2**32 - 1)


@SETTINGS
@given(seed=seeds, n=st.integers(2, 18), length=st.integers(0, 60))
def test_random_legal_sequences_accepted(seed, n, length):
    _rng, start, robot, ops = _case(seed, n, length)
    target = ind.final_tiles(start, ops)
    ref, verdicts = _run(start, target, robot, ops)
    assert ref.ok
    for v in verdicts:
        assert v.ok, v
        assert v.counters == ref.counters
        assert v.cost == ref.counters["makespan"]
    if target != start:  # the same walk against the start as target
        ref, verdicts = _run(start, start, robot, ops)
        assert (ref.index, ref.code) == (len(ops), "shape")
        for v in verdicts:
            assert not v.ok and v.index == len(ops)
            assert "final shape differs" in v.reason


@SETTINGS
@given(seed=seeds, n=st.integers(2, 14), length=st.integers(0, 50))
def test_random_legal_sequences_with_obstacles(seed, n, length):
    rng, start, robot, _ = _case(seed, n, 0)
    ring1 = {c for t in start for c in ind.nbrs(t)} - start
    obstacles = {c for c in ring1 if rng.random() < 0.4}
    ops = ind.random_legal_schedule(start, robot, length, rng,
                                    obstacles=obstacles)
    target = ind.final_tiles(start, ops)
    assert not target & obstacles
    ref, verdicts = _run(start, target, robot, ops, obstacles=obstacles)
    assert ref.ok
    for v in verdicts:
        assert v.ok and v.counters == ref.counters


@SETTINGS
@given(seed=seeds, n=st.integers(1, 10), length=st.integers(0, 40))
def test_random_arbitrary_sequences_agree(seed, n, length):
    """Fuzz: operations of random kinds on random nearby cells, mostly
    illegal somewhere; verifier and reference agree on the verdict."""
    rng = random.Random(seed)
    start = random_polyomino(rng.randint(1, max(1, n)), rng)
    robot = rng.choice(sorted(start))
    near = sorted({(x + dx, y + dy) for x, y in start
                   for dx in (-2, -1, 0, 1, 2) for dy in (-2, -1, 0, 1, 2)})
    obstacles = {c for c in near if c not in start and rng.random() < 0.1}
    # A legal prefix, then random operations (each one often adjacent).
    ops = ind.random_legal_schedule(start, robot, rng.randint(0, length),
                                    rng, obstacles=obstacles)
    sts = ind.states(start, robot, ops)
    r = sts[-1].robot
    for _ in range(rng.randint(0, length)):
        kind = rng.choice(["move", "pickup", "dropoff", "move", "hop"])
        near_robot = rng.random() < 0.8
        c = rng.choice(ind.nbrs(r)) if near_robot else rng.choice(near)
        ops.append((kind, *c))
        if kind == "move":
            r = c
    target = ind.final_tiles(start, ops)
    if target & obstacles or not target or (
            len(target) != len(start)) or not nx.is_connected(
                ind.grid_graph(target)):
        target = set(start)  # keep the instance valid
    ref, verdicts = _run(start, target, robot, ops, obstacles=obstacles)
    for v in verdicts:
        assert v.ok == ref.ok, (v, ref)
        if ref.ok:
            assert v.counters == ref.counters
        else:
            assert v.index == ref.index, (v, ref)
            assert ind.CODES[ref.code] in v.reason, (v.reason, ref)


MUTATIONS = ["move_far", "move_empty", "pickup_cut", "pickup_empty",
             "pickup_carrying", "dropoff_on_tile", "dropoff_not_carrying",
             "dropoff_on_obstacle", "delete_dropoff", "truncate_carrying",
             "unknown_kind", "robot"]


def _mutate(kind, rng, start, robot, ops):
    """Apply mutation ``kind``; returns (ops, schedule robot, obstacles,
    the index it must fail at or None if only the reference knows, and
    the reason code or None) or None when it does not apply."""
    sts = ind.states(start, robot, ops)
    idx = list(range(len(ops)))
    rng.shuffle(idx)
    target = ind.final_tiles(start, ops)
    for i in idx:
        s = sts[i]
        rx, ry = s.robot
        nb = ind.nbrs(s.robot)
        empty = [c for c in nb if c not in s.tiles]
        full = [c for c in nb if c in s.tiles]
        new = list(ops)
        if kind == "move_far" and ops[i][0] == "move":
            dx, dy = rng.choice([(2, 0), (0, -2), (1, 1), (-3, 2), (0, 0)])
            new[i] = ("move", rx + dx, ry + dy)
            return new, robot, (), i, "adjacent"
        if kind == "move_empty" and ops[i][0] == "move" and empty:
            new[i] = ("move", *rng.choice(empty))
            return new, robot, (), i, "move_empty_cell"
        if kind == "pickup_cut" and not s.carrying:
            cuts = [c for c in full if c in ind.cut_tiles(s.tiles)]
            if cuts:
                new[i] = ("pickup", *rng.choice(cuts))
                return new, robot, (), i, "cut"
        if kind == "pickup_empty" and not s.carrying and empty:
            new[i] = ("pickup", *rng.choice(empty))
            return new, robot, (), i, "pickup_empty_cell"
        if kind == "pickup_carrying" and s.carrying:
            new.insert(i, ("pickup", *rng.choice(nb)))
            return new, robot, (), i, "pickup_carrying"
        if kind == "dropoff_on_tile" and ops[i][0] == "dropoff" and full:
            new[i] = ("dropoff", *rng.choice(full))
            return new, robot, (), i, "dropoff_on_tile"
        if kind == "dropoff_not_carrying" and not s.carrying:
            new.insert(i, ("dropoff", *rng.choice(nb)))
            return new, robot, (), i, "dropoff_not_carrying"
        if kind == "dropoff_on_obstacle" and ops[i][0] == "dropoff":
            used = {(x, y) for k, x, y in ops[:i] if k == "dropoff"}
            free = [c for c in empty if c not in start
                    and c not in target and c not in used]
            if free:
                e = rng.choice(free)
                new[i] = ("dropoff", *e)
                return new, robot, (e,), i, "dropoff_on_obstacle"
        if kind == "delete_dropoff" and ops[i][0] == "dropoff":
            del new[i]
            return new, robot, (), None, None
        if kind == "truncate_carrying" and ops[i][0] == "pickup":
            return new[:i + 1], robot, (), i + 1, "ends_carrying"
        if kind == "unknown_kind":
            new[i] = (rng.choice(["jump", "Move", "drop", ""]), *ops[i][1:])
            return new, robot, (), i, "kind"
    if kind == "robot" and len(start) > 1:
        other = rng.choice(sorted(set(start) - {robot}))
        return list(ops), other, (), 0, "robot"
    return None


@SETTINGS
@given(seed=seeds, n=st.integers(2, 16), length=st.integers(1, 60),
       kind=st.sampled_from(MUTATIONS))
def test_single_mutation_rejected_at_its_index(seed, n, length, kind):
    rng, start, robot, ops = _case(seed, n, length, 16, 60)
    target = ind.final_tiles(start, ops)
    mutated = _mutate(kind, rng, start, robot, ops)
    assume(mutated is not None)
    new, srobot, obstacles, index, code = mutated
    ref, verdicts = _run(start, target, robot, new, srobot, obstacles)
    assert not ref.ok
    if index is not None:
        assert (ref.index, ref.code) == (index, code)
    else:  # a deleted dropoff fails at or after its place
        assert ref.index is not None
    for v in verdicts:
        assert not v.ok, (kind, v)
        assert v.index == ref.index, (kind, v, ref)
        assert ind.CODES[ref.code] in v.reason, (kind, v.reason, ref)
        assert "\n" not in v.reason


# ------------------------------------------------------------ connectivity
def _holey(rng: random.Random) -> set:
    """A filled rectangle with random connected-preserving removals:
    gives holes, thin bridges and rings."""
    w, h = rng.randint(3, 9), rng.randint(3, 9)
    cells = {(x, y) for x in range(w) for y in range(h)}
    for _ in range(rng.randint(0, w * h // 2)):
        c = rng.choice(sorted(cells))
        rest = cells - {c}
        if rest and nx.is_connected(ind.grid_graph(rest)):
            cells = rest
    return cells


def _shapes(rng: random.Random) -> list[set]:
    out = [ring(w, h) for w in range(3, 8) for h in range(3, 7)]
    out += [spiral(t) for t in (1, 2, 3)]
    out += [comb(t, k) for t in (2, 3, 4) for k in (1, 3)]
    out += [u_shape(w, h) for w in (3, 5) for h in (2, 4)]
    out += [{(0, 0), (1, 0)}, {(0, 0)}]
    # A ring with spokes and a 2-thick annulus.
    out.append(ring(7, 7) | {(3, y) for y in range(7)})
    out.append({(x, y) for x in range(6) for y in range(6)}
               - {(2, 2), (2, 3), (3, 2), (3, 3)})
    out += [random_polyomino(rng.randint(2, 40), rng) for _ in range(60)]
    out += [_holey(rng) for _ in range(60)]
    return out


def test_local_connectivity_matches_networkx():
    rng = random.Random(2024)
    pairs = local_fail_pass = local_fail_cut = 0
    for cells in _shapes(rng):
        g = ind.grid_graph(cells)
        assert nx.is_connected(g)
        packed = {pack(c) for c in cells}
        assert _connected_full(packed)
        for p in sorted(cells):
            rest = packed - {pack(p)}
            want = (len(cells) == 1
                    or nx.is_connected(g.subgraph(set(cells) - {p})))
            got = _still_connected(rest, pack(p))
            assert got == want, (sorted(cells), p)
            assert _connected_full(rest) == want
            pairs += 1
            if len(_ARCS[_ring_mask(rest, pack(p))]) > 1:
                if want:
                    local_fail_pass += 1
                else:
                    local_fail_cut += 1
    assert pairs >= 3000
    # The interesting cases occur: the local test fails but the tiles
    # stay connected (rings, holes), and real cuts found by the search.
    assert local_fail_pass >= 200 and local_fail_cut >= 200


def test_ring_mask_and_packing():
    rng = random.Random(5)
    for _ in range(2000):
        p = (rng.randint(-2**29, 2**29), rng.randint(-2**29, 2**29))
        assert unpack(pack(p)) == p
        tiles = {pack((p[0] + dx, p[1] + dy))
                 for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                 if rng.random() < 0.5}
        want = sum(1 << i for i, off in enumerate(_RING)
                   if pack(p) + off in tiles)
        assert _ring_mask(tiles, pack(p)) == want
    # Ring offsets are the 8 neighbours in cyclic order E, NE, ..., SE.
    cyc = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1),
           (1, -1)]
    assert [unpack(pack((5, 5)) + off) for off in _RING] == [
        (5 + dx, 5 + dy) for dx, dy in cyc]


def test_arc_table_by_brute_force():
    # Edge neighbours (even ring indices) are locally joined exactly when
    # they are connected through occupied ring cells (ring adjacency).
    for mask in range(256):
        occ = [i for i in range(8) if mask >> i & 1]
        g = nx.Graph()
        g.add_nodes_from(occ)
        g.add_edges_from((i, (i + 1) % 8) for i in occ
                         if (i + 1) % 8 in occ)
        groups = {frozenset(c) for c in nx.connected_components(g)
                  if any(i % 2 == 0 for i in c)}
        reps = _ARCS[mask]
        assert len(reps) == len(groups)
        assert all(r % 2 == 0 and mask >> r & 1 for r in reps)
        assert len({next(gr for gr in groups if r in gr) for r in reps}
                   ) == len(reps)
