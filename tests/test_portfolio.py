"""``portfolio`` (solvers/portfolio.py) and its neighbourhoods
(solvers/neighbourhoods.py, solvers/walk_plan.py): every schedule
verified, never worse than the cheapest paper algorithm, seeded runs
reproducible, the time limit held (also on 1,000 tiles), accepted
changes always verified."""

from __future__ import annotations

import json
import random

from experiments.cli import main
from experiments.runner import make_jobs, run_job
from instances import CostModel, Instance, Status, verify
from instances.generators import generate_one
from instances.schedule import Schedule
from solvers import neighbourhoods as nb
from solvers.bfs import bfs_optimum
from solvers.registry import ALGORITHMS, solve
from solvers.walk_plan import plan, plan_walks
from tests.shapes import random_instance

KINDS = ("separated", "bisectors", "overlap")
CHEAP = "compact,relay,reassign,resequence,repair"


def _paper_best(inst: Instance, cost: CostModel) -> float:
    costs = []
    for alg, prm in (("ch2c", {}), ("mwpm", {"fallback": "glc"}),
                     ("glc", {})):
        r = solve(inst, alg, cost=cost, **prm)
        if r.cost is not None:
            costs.append(r.cost)
    return min(costs)


def test_registered_verified_and_never_worse() -> None:
    assert ALGORITHMS["portfolio"].obstacles
    rng = random.Random(131)
    gained = 0
    for k in range(6):
        inst = random_instance(rng.randint(14, 30), rng, KINDS[k % 3])
        cost = CostModel.unit() if k % 2 else CostModel.expensive_pickup(3)
        res = solve(inst, "portfolio", cost=cost, time_limit=20,
                    neighbourhoods=CHEAP, max_rounds=12, seed=k)
        assert res.status in (Status.FEASIBLE, Status.OPTIMAL)
        v = verify(inst, res.schedule, cost)
        assert v.ok and abs(v.cost - res.cost) < 1e-9
        best = _paper_best(inst, cost)
        assert res.cost <= best + 1e-9
        gained += res.cost < best - 1e-9
        m = res.meta
        assert m["paper_best"] == best
        assert abs(m["certified_ratio"] - res.cost / res.lower_bound) < 1e-9
        assert set(m["neighbourhoods"]) <= {
            "compact", "relay", "reassign", "resequence", "repair_glc",
            "repair_mwpm", "repair_ch2c"}
    assert gained >= 3  # the search beats the paper algorithms mostly


def test_small_instances_proven_optimal() -> None:
    rng = random.Random(132)
    # compile exact A* outside the timed runs (a cold numba cache takes
    # about 20 s, more than the exact step's 3 s share of the limit)
    solve(random_instance(4, random.Random(0), "separated"), "astar",
          time_limit=300)
    for k in range(4):
        inst = random_instance(rng.randint(3, 5), rng, KINDS[k % 3])
        res = solve(inst, "portfolio", time_limit=10)
        assert res.status == Status.OPTIMAL
        assert res.cost == bfs_optimum(inst)


def test_seeded_runs_are_reproducible() -> None:
    inst = random_instance(24, random.Random(133), "overlap")
    runs = [solve(inst, "portfolio", time_limit=60, seed=5,
                  neighbourhoods=CHEAP, max_rounds=20) for _ in range(2)]
    assert runs[0].schedule == runs[1].schedule
    assert runs[0].meta["neighbourhoods"] == runs[1].meta["neighbourhoods"]


def test_time_limit_holds_with_windows() -> None:
    inst = generate_one("bisector", 3, 0, tiles=120)
    # Import (and compile) every piece first: the limit is the run's,
    # not the seconds Python needs to load numba and scipy the first time.
    # With a cold numba cache (any source edit) a run that compiles a
    # kernel skips what comes later for lack of time, so the next run
    # compiles that: warm up on the timed instance itself until a run
    # holds its limit (at most 4 runs).
    solve(inst, "convoy")  # (its kernels compile here, not in a run)
    for _ in range(4):
        if solve(inst, "portfolio", time_limit=3).runtime_s <= 3 + 0.5:
            break
    res = solve(inst, "portfolio", time_limit=3)
    assert res.runtime_s <= 3 + 1.0
    assert res.schedule is not None
    assert "windows" in res.params["neighbourhoods"]


def test_thousand_tiles_within_limit_and_not_worse_than_ch2c() -> None:
    inst = generate_one("overlapping", 1, 0, tiles=1000)
    res = solve(inst, "portfolio", time_limit=6)
    assert res.runtime_s <= 6 + 2.0  # two replays of ~270k operations
    assert res.cost <= solve(inst, "ch2c").cost
    assert res.cost <= res.meta["paper_best"]


def test_obstacles_supported() -> None:
    rng = random.Random(134)
    inst = random_instance(12, rng, "overlap")
    cells = inst.start | inst.target
    free = sorted((x, y) for x in range(-3, 12) for y in range(-12, 12)
                  if (x, y) not in cells)
    inst = Instance(inst.start, inst.target, inst.robot, name="obs",
                    obstacles=frozenset(rng.sample(free, 6)))
    res = solve(inst, "portfolio", time_limit=20, neighbourhoods=CHEAP,
                max_rounds=8)
    if res.schedule is not None:
        assert verify(inst, res.schedule).ok
    ch2c_row = next(r for r in res.meta["paper"]
                    if r["algorithm"] == "ch2c")
    # CH2C plans only where its histograms avoid the obstacles (here they
    # do); the portfolio's row agrees with a verified standalone run
    alone = solve(inst, "ch2c")
    assert ch2c_row["status"] == alone.status == "feasible"


def test_plan_walks_never_costlier_and_valid() -> None:
    rng = random.Random(135)
    for k in range(12):
        inst = random_instance(rng.randint(5, 40), rng, KINDS[k % 3])
        for alg in ("ch2c", "glc"):
            r = solve(inst, alg)
            ops = plan_walks(inst.start, inst.robot, r.schedule.trips())
            v = verify(inst, Schedule(inst.robot, tuple(ops)))
            assert v.ok and v.cost <= r.cost


def test_plan_cost_is_the_cost_of_its_walks() -> None:
    """``plan`` prices the walks before building them: the price is the
    weighted number of moves of the operations (the tail walk included),
    and the operations are those of ``plan_walks``."""
    rng = random.Random(140)
    for k in range(12):
        inst = random_instance(rng.randint(5, 40), rng, KINDS[k % 3])
        trips = solve(inst, "glc").schedule.trips()
        we, wl = rng.choice([(1.0, 1.0), (1.0, 2.5), (3.0, 1.0)])
        tail = rng.choice(sorted(inst.target))
        wp = plan(inst.start, inst.robot, trips, w_empty=we, w_loaded=wl,
                  tail=tail)
        assert wp is not None
        ops = wp.ops()
        assert ops == plan_walks(inst.start, inst.robot, trips, w_empty=we,
                                 w_loaded=wl, tail=tail)
        assert ops[-1].cell == tail or ops[-1].kind != "move"
        loaded, price = False, 0.0
        for op in ops:
            if op.kind == "move":
                price += wl if loaded else we
            else:
                loaded = op.kind == "pickup"
        assert abs(price - wp.walk_cost) < 1e-9


def test_stored_states_match_a_replay() -> None:
    """The states the trip schedule keeps (tiles before every 16th trip)
    stay those of a replay while moves change the trips."""
    rng = random.Random(141)
    for k in range(3):
        inst = random_instance(rng.randint(25, 40), rng, KINDS[k % 3])
        ts = nb.TripSchedule(inst, solve(inst, "glc").schedule,
                             CostModel.unit())
        ts.slack = 2.0
        for _ in range(4):
            for move in (nb.split, nb.relay, nb.reassign, nb.resequence):
                move(ts, rng)
            tiles = set(inst.start)
            for i, t in enumerate(ts.trips):
                assert ts.state(i)[0] == tiles
                tiles.discard(t.p)
                tiles.add(t.q)
            assert ts.state(len(ts.trips))[0] == tiles == set(inst.target)


def test_unchecked_instance_equals_a_checked_one() -> None:
    rng = random.Random(142)
    inst = random_instance(20, rng, "separated")
    fast = Instance.unchecked(inst.start, inst.target, inst.robot,
                              name=inst.name)
    assert fast == inst and fast.n == inst.n
    assert verify(fast, solve(inst, "glc").schedule).ok


def test_relay_cancels_a_back_and_forth_pair() -> None:
    rng = random.Random(136)
    done = 0
    for _ in range(20):
        inst = random_instance(rng.randint(6, 15), rng, "separated")
        trips = solve(inst, "glc").schedule.trips()
        p = trips[0][0]
        q = next(((p[0] + dx, p[1] + dy) for dx, dy in
                  ((0, 1), (0, -1), (1, 0), (-1, 0))
                  if (p[0] + dx, p[1] + dy) not in inst.start), None)
        if q is None:
            continue
        ops = plan_walks(inst.start, inst.robot, [(p, q), (q, p), *trips])
        if ops is None or not verify(inst, Schedule(inst.robot,
                                                    tuple(ops))).ok:
            continue
        ts = nb.TripSchedule(inst, Schedule(inst.robot, tuple(ops)),
                             CostModel.unit())
        before = ts.total()
        assert nb.relay(ts, random.Random(0))
        assert ts.total() <= before - 4  # two pickups and two dropoffs
        assert len(ts.trips) <= len(trips)
        assert verify(inst, ts.schedule()).ok
        done += 1
    assert done >= 5


def test_try_segment_rejects_a_disconnecting_cheaper_segment() -> None:
    """T shape; the incumbent lifts the stem and puts it back (cost 3); the
    proposal lifts the centre and puts it back (cost 2) but disconnects."""
    t = frozenset({(0, 0), (1, 0), (2, 0), (1, 1)})
    inst = Instance(t, t, (0, 0))
    sched = Schedule((0, 0), (("move", 1, 0), ("pickup", 1, 1),
                              ("dropoff", 1, 1)))
    assert verify(inst, sched).ok
    ts = nb.TripSchedule(inst, sched, CostModel.unit())
    bad = [((1, 0), (1, 0))]
    assert plan_walks(t, (0, 0), bad) is not None  # only the verifier
    assert not ts.try_segment(0, 1, bad, "test")
    assert ts.total() == 3 and ts.stats["test"] == [1, 0]


def test_accepted_moves_keep_the_schedule_valid() -> None:
    rng = random.Random(137)
    for k in range(6):
        inst = random_instance(rng.randint(10, 30), rng, KINDS[k % 3])
        ts = nb.TripSchedule(inst, solve(inst, "ch2c").schedule,
                             CostModel.unit())
        for move in (nb.relay, nb.reassign, nb.resequence, nb.split,
                     nb.compact):
            before = ts.total()
            move(ts, rng)
            assert ts.total() <= before
            v = verify(inst, ts.schedule())
            assert v.ok and abs(v.cost - ts.total()) < 1e-9
        ts.slack = 2.0  # threshold acceptance: uphill changes allowed
        for move in (nb.split, nb.relay, nb.resequence):
            before = ts.total()
            wins = ts.stats.get(move.__name__, [0, 0])[1]
            move(ts, rng)
            won = ts.stats[move.__name__][1] - wins
            assert ts.total() < before + 2.0 * max(won, 1)
            v = verify(inst, ts.schedule())
            assert v.ok and abs(v.cost - ts.total()) < 1e-9


def test_split_pays_on_paper_schedules() -> None:
    """Cutting trips in two (a relay introduced) finds savings on GLC
    schedules that have long carries."""
    rng = random.Random(139)
    wins = gain = 0.0
    for k in range(4):
        inst = random_instance(rng.randint(20, 30), rng, KINDS[k % 3])
        ts = nb.TripSchedule(inst, solve(inst, "glc").schedule,
                             CostModel.unit())
        before = ts.total()
        for _ in range(5):
            nb.split(ts, rng)
        assert verify(inst, ts.schedule()).cost == ts.total() <= before
        wins += ts.stats["split"][1]
        gain += before - ts.total()
    assert wins >= 2 and gain > 0


def test_cli_and_runner(tmp_path, capsys) -> None:
    inst = tmp_path / "i.json"
    inst.write_text(json.dumps(random_instance(
        9, random.Random(138), "overlap").to_dict()))
    out = tmp_path / "s.json"
    assert main(["solve", str(inst), "-a", "portfolio", "--time-limit", "2",
                 "-o", str(out)]) == 0
    assert json.loads(out.read_text())["algorithm"] == "portfolio"
    assert main(["verify", str(inst), str(out)]) == 0
    capsys.readouterr()
    job = make_jobs({"x": [random_instance(8, random.Random(139),
                                           "bisectors")]},
                    ["portfolio"], time_limit=1.0)[0]
    row = run_job(job)
    assert row["verified"] and row["status"] in ("feasible", "optimal")
