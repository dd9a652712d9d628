"""Fuzz the ``tilemover`` command line and file formats (MODEL.md §3, §4).

Random and hand-made instances are written as JSON files in odd shapes
(shuffled lists, offsets up to 10**6 and negative, with and without
``robot``, with ``bille`` start poses, with obstacles) and every
algorithm is run through the console script as an unseen-instance checker
would: ``tilemover solve INST --algorithm A --time-limit T --cost C -o
OUT``. Each output is checked by a small checker written here from
MODEL.md §1 (it imports nothing from ``instances.verify``):

- the schedule file's fields, its ``robot`` (the instance's, or MODEL.md's
  default rule), every operation's legality, connectivity after every
  operation, the final shape and load;
- ``cost`` equals the recomputed counters, ``weighted_cost`` their weighted
  sum under the cost model;
- the exit code matches the status (0 optimal/feasible/timeout with a
  schedule, 3 failed/timeout without, 4 infeasible);
- ``optimal`` is true and ``lower_bound`` ≤ the optimum, for n ≤ 5 against
  ``tests/brute.py`` (an upper estimate of the optimum, so a violation is
  real) or ``solvers.bfs`` with obstacles;
- ``tilemover verify`` agrees with the checker, on the output and on
  tampered copies of it (exit 1 when invalid);
- ``tilemover bound`` prints MODEL.md's JSON with every bound ≤ the
  optimum (≤ the best verified cost otherwise);
- ``--robot bille`` runs are replayed by a gait checker written from
  MODEL.md §2.

Then a battery of bad inputs: each must exit non-zero (2 for bad input,
1 for an invalid schedule) with one line on stderr, no traceback, and no
output file created or clobbered.

Usage::

    python benchmarks/fuzz_cli.py [--count 20] [--seed 0] [--time-limit 2]
        [--algorithms ch2c glc ...] [--no-bad] [--keep DIR]

Prints one line per finding and a summary table; the exit status is 1
when any check failed. Failing inputs are copied to ``--keep`` (default
``/work/probe/fuzz_cases``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter, deque
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from instances import Instance  # noqa: E402
from instances.cost import CostModel  # noqa: E402

Cell = tuple[int, int]
ALGS = ("ch2c", "glc", "mwpm", "rrt", "astar", "cpsat", "ilp")
EXACT_SMALL = ("cpsat", "ilp")  # only for n <= 4
COSTS = ("unit", "lambda=0.5", "pickup=3",
         "move_empty=0.5,move_loaded=2,pickup=1,dropoff=0", "lambda=0")
ADJ = ((1, 0), (0, 1), (-1, 0), (0, -1))
EPS = 1e-6


# ------------------------------------------------------------ CLI
CLI: list[str] = []


def cli_prefix() -> list[str]:
    if CLI:
        return CLI
    exe = shutil.which("tilemover")
    return [exe] if exe else [sys.executable, "-m", "experiments.cli"]


def strict_json(text: str) -> Any:
    """``json.loads`` that rejects NaN/Infinity (not JSON, RFC 8259)."""
    def bad(c: str) -> Any:
        raise ValueError(f"non-standard JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def run_cli(args: list[str], timeout: float = 120.0
            ) -> tuple[int, str, str]:
    env = dict(os.environ)
    env.pop("TILEMOVER_DEBUG", None)
    try:
        r = subprocess.run(cli_prefix() + args, capture_output=True,
                           text=True, timeout=timeout, cwd=str(ROOT),
                           env=env)
    except subprocess.TimeoutExpired:
        return -999, "", "TIMEOUT (process hung)"
    return r.returncode, r.stdout, r.stderr


# ------------------------------------------------------------ checker
def connected(cells: set[Cell]) -> bool:
    if not cells:
        return True
    first = next(iter(cells))
    seen = {first}
    todo = deque([first])
    while todo:
        x, y = todo.popleft()
        for dx, dy in ADJ:
            c = (x + dx, y + dy)
            if c in cells and c not in seen:
                seen.add(c)
                todo.append(c)
    return len(seen) == len(cells)


def is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_schedule(start: set[Cell], target: set[Cell], robot: Cell,
                   obstacles: set[Cell], ops: Any
                   ) -> tuple[bool, dict[str, int] | None, int | None, str]:
    """MODEL.md §1 replay: (valid, counters, failing index, reason)."""
    tiles = set(start)
    pos = robot
    load = False
    cnt = {"move_empty": 0, "move_loaded": 0, "pickup": 0, "dropoff": 0}
    if pos not in tiles:
        return False, None, 0, "robot not on a start tile"
    if not isinstance(ops, list):
        return False, None, 0, "operations not a list"
    for i, op in enumerate(ops):
        if (not isinstance(op, list) or len(op) != 3
                or op[0] not in ("move", "pickup", "dropoff")
                or not is_int(op[1]) or not is_int(op[2])):
            return False, None, i, f"malformed {op!r}"
        kind, c = op[0], (op[1], op[2])
        if abs(c[0] - pos[0]) + abs(c[1] - pos[1]) != 1:
            return False, None, i, "not adjacent"
        if kind == "move":
            if c not in tiles:
                return False, None, i, "move off tiles"
            pos = c
            cnt["move_loaded" if load else "move_empty"] += 1
        elif kind == "pickup":
            if load or c not in tiles:
                return False, None, i, "bad pickup"
            tiles.discard(c)
            if not connected(tiles):
                return False, None, i, "pickup disconnects"
            load = True
            cnt["pickup"] += 1
        else:
            if not load or c in tiles or c in obstacles:
                return False, None, i, "bad dropoff"
            tiles.add(c)
            load = False
            cnt["dropoff"] += 1
    if load:
        return False, None, len(ops), "ends carrying"
    if tiles != target:
        return False, None, len(ops), "final shape != target"
    cnt["makespan"] = sum(cnt.values())
    return True, cnt, None, ""


def weigh(cost: CostModel, cnt: dict[str, int]) -> float:
    return (cost.move_empty * cnt["move_empty"]
            + cost.move_loaded * cnt["move_loaded"]
            + cost.pickup * cnt["pickup"] + cost.dropoff * cnt["dropoff"])


def default_robot(start: set[Cell], target: set[Cell]) -> Cell:
    def key(s: Cell) -> tuple[int, int, int]:
        d = min(abs(s[0] - t[0]) + abs(s[1] - t[1]) for t in target)
        return (d, s[1], s[0])

    return min(start, key=key)


def _rot(h: Cell, cw: bool) -> Cell:
    return (h[1], -h[0]) if cw else (-h[1], h[0])


def _handling(p: Any) -> bool:
    names = ("pickup", "dropoff", "assisted_pickup", "assisted_dropoff")
    if isinstance(p, str):
        return p in names[:2]
    return (isinstance(p, list) and len(p) == 2 and p[0] in names
            and isinstance(p[1], list) and len(p[1]) == 2)


def check_gait(start: set[Cell], target: set[Cell], back: Cell,
               front: Cell, obstacles: set[Cell], prims: Any,
               front_clear: bool = True, reach: str = "sides",
               assist: bool = True) -> tuple[bool, int | None, str]:
    """MODEL.md §2 replay of Bill-E primitives (max_neighbours off):
    named and assisted pickups/dropoffs, reach ``sides`` or ``front``."""
    tiles = set(start)
    b, f = back, front
    load = False
    if not isinstance(prims, list):
        return False, 0, "primitives not a list"
    for i, p in enumerate(prims):
        h = (f[0] - b[0], f[1] - b[1])
        if p in ("forward", "backward", "front_cw", "front_ccw",
                 "forward_cw", "forward_ccw", "turn_cw", "turn_ccw"):
            if p == "forward":
                nb, nf = f, (f[0] + h[0], f[1] + h[1])
                need = nf
            elif p == "backward":
                nb, nf = (b[0] - h[0], b[1] - h[1]), b
                need = nb
            elif p.startswith("front_"):
                r = _rot(h, p.endswith("_cw"))
                nb, nf = b, (b[0] + r[0], b[1] + r[1])
                need = nf
            elif p.startswith("forward_"):
                r = _rot(h, p.endswith("_cw"))
                nb, nf = f, (f[0] + r[0], f[1] + r[1])
                need = nf
            else:
                nb, nf = b, (b[0] - h[0], b[1] - h[1])
                need = nf
            if need not in tiles:
                return False, i, f"{p} needs a tile"
            b, f = nb, nf
        elif _handling(p):
            name = p if isinstance(p, str) else p[0]
            front_q = (f[0] + h[0], f[1] + h[1])
            q = front_q if isinstance(p, str) else tuple(p[1])
            helped = name.startswith("assisted_")
            near = [front_q, (f[0] + h[1], f[1] - h[0]),
                    (f[0] - h[1], f[1] + h[0])]
            if q not in (near if helped or reach == "sides" else near[:1]):
                return False, i, "out of reach"
            if helped and not assist:
                return False, i, "assist off"
            ahead = (q[0] + h[0], q[1] + h[1])
            if front_clear and not helped and ahead in tiles:
                return False, i, "front_clear"
            if name.endswith("pickup"):
                if load or q not in tiles:
                    return False, i, "bad pickup"
                tiles.discard(q)
                if not connected(tiles):
                    return False, i, "pickup disconnects"
                load = True
            else:
                if not load or q in tiles or q in obstacles:
                    return False, i, "bad dropoff"
                tiles.add(q)
                load = False
        else:
            return False, i, f"unknown primitive {p!r}"
    if load:
        return False, len(prims), "ends carrying"
    if tiles != target:
        return False, len(prims), "final shape != target"
    return True, None, ""


# ------------------------------------------------------------ instances
def transform(inst: Instance, rng: random.Random) -> dict[str, Any]:
    """An instance dict with offset, odd list orders and optional fields."""
    off = rng.choice([(0, 0), (0, 0), (-7, 3), (10**6, -10**6),
                      (-(10**6), 10**6 + 5), (123456, 654321)])

    def mv(c: Cell) -> list[int]:
        return [c[0] + off[0], c[1] + off[1]]

    start = [mv(c) for c in inst.start]
    target = [mv(c) for c in inst.target]
    rng.shuffle(start)
    rng.shuffle(target)
    d: dict[str, Any] = {}
    keys = ["start", "target"]
    r = rng.random()
    if r < 0.5:
        d["robot"] = mv(rng.choice(sorted(inst.start)))
        keys.append("robot")
    elif r < 0.6:
        d["robot"] = None
        keys.append("robot")
    if rng.random() < 0.5:
        d["name"] = inst.name + "-" + str(rng.randrange(1000))
        keys.append("name")
    if rng.random() < 0.2:
        d["meta"] = {"fuzz": True, "offset": list(off)}
        keys.append("meta")
    d["start"], d["target"] = start, target
    if rng.random() < 0.2 and inst.n >= 2:
        s = {tuple(c) for c in start}
        pairs = [(a, b) for a in sorted(s) for dx, dy in ADJ
                 if (b := (a[0] + dx, a[1] + dy)) in s]
        a, b = rng.choice(pairs)
        d["bille"] = {"back": list(a), "front": list(b)}
        keys.append("bille")
    if rng.random() < 0.25:
        occ = {tuple(c) for c in start} | {tuple(c) for c in target}
        xs = [c[0] for c in occ]
        ys = [c[1] for c in occ]
        free = [(x, y) for x in range(min(xs) - 2, max(xs) + 3)
                for y in range(min(ys) - 2, max(ys) + 3)
                if (x, y) not in occ]
        obs = rng.sample(free, min(len(free), rng.randint(1, 4)))
        d["obstacles"] = [list(c) for c in obs]
        keys.append("obstacles")
    rng.shuffle(keys)
    return {k: d[k] for k in keys}


def instances(count: int, rng: random.Random) -> list[dict[str, Any]]:
    from shapes import random_instance, special_instances

    out: list[dict[str, Any]] = []
    kinds = ("separated", "bisectors", "overlap", "any")
    for i in range(count):
        n = 2 + i % 8
        inst = random_instance(n, rng, kinds[i % 4])
        if i % 6 == 5:  # far apart: a spread beyond small search windows
            dx, dy = rng.randint(100, 300), rng.randint(-300, 300)
            inst = Instance(inst.start, frozenset(
                (x + dx, y + dy) for x, y in inst.target), inst.robot,
                name=inst.name + "-far")
        elif i % 6 == 4:  # bigger
            inst = random_instance(rng.randint(12, 40), rng, kinds[i % 4])
        out.append(transform(inst, rng))
    for inst in special_instances():
        out.append(transform(inst, rng))
    return out


# ------------------------------------------------------------ fuzz
class Findings:
    def __init__(self, keep: Path | None):
        self.items: list[str] = []
        self.keep = keep
        self.stats: Counter[str] = Counter()

    def bad(self, what: str, files: list[Path] = ()) -> None:
        self.items.append(what)
        print("FAIL", what, flush=True)
        if self.keep is not None:
            self.keep.mkdir(parents=True, exist_ok=True)
            for f in files:
                if f.exists():
                    k = len(self.items)
                    shutil.copy(f, self.keep / f"{k:03d}_{f.name}")


def optimum(inst: Instance, cost: CostModel) -> float | None:
    """An upper estimate of OPT (exact for typical n <= 5), or None."""
    if inst.start == inst.target:
        return 0.0
    cells = inst.start | inst.target
    spread = max(max(c[0] for c in cells) - min(c[0] for c in cells),
                 max(c[1] for c in cells) - min(c[1] for c in cells))
    if inst.n > 5 or spread > 16:
        return None
    try:
        if inst.obstacles:
            from solvers.bfs import bfs_optimum

            return bfs_optimum(inst, cost, max_states=200_000)
        import brute

        return brute.optimum(inst, cost=cost, max_states=400_000)
    except RuntimeError:
        return None


def tamper(ops: list, rng: random.Random) -> list:
    ops = [list(o) for o in ops]
    how = rng.randrange(4)
    if not ops:
        return [["pickup", 0, 0]]
    i = rng.randrange(len(ops))
    if how == 0:
        del ops[i]
    elif how == 1:
        ops[i][1 + rng.randrange(2)] += rng.choice((-1, 1))
    elif how == 2:
        ops[i][0] = rng.choice([k for k in ("move", "pickup", "dropoff")
                                if k != ops[i][0]])
    else:
        ops.insert(i, list(ops[i]))
    return ops


def fuzz_one(k: int, d: dict[str, Any], args: argparse.Namespace,
             work: Path, rng: random.Random, fnd: Findings) -> None:
    inst = Instance.from_dict(d)
    path = work / f"inst{k:03d}.json"
    path.write_text(json.dumps(d))
    start, target = set(inst.start), set(inst.target)
    obstacles = set(inst.obstacles)
    want_robot = (tuple(d["robot"]) if d.get("robot") is not None
                  else default_robot(start, target))
    if inst.robot != want_robot:
        fnd.bad(f"{path.name}: Instance robot {inst.robot} != "
                f"{want_robot}", [path])
    best_unit: float | None = None
    best: dict[str, float] = {}
    opts: dict[str, float | None] = {}
    for alg in args.algorithms:
        if alg in EXACT_SMALL and inst.n > 4:
            continue
        cspec = COSTS[rng.randrange(len(COSTS))] if rng.random() < .5 \
            else "unit"
        cost = CostModel.parse(cspec)
        out = work / f"out{k:03d}_{alg}.json"
        if out.exists():
            out.unlink()
        argv = ["solve", str(path), "--algorithm", alg, "--time-limit",
                str(args.time_limit), "--cost", cspec, "-o", str(out)]
        t0 = time.perf_counter()
        code, _o, err = run_cli(argv, timeout=60 + 20 * args.time_limit)
        dt = time.perf_counter() - t0
        fnd.stats["solve runs"] += 1
        tag = f"{path.name} {alg} --cost {cspec}"
        if "Traceback" in err or code not in (0, 3, 4):
            fnd.bad(f"{tag}: exit {code}, stderr {err.strip()[-300:]!r}",
                    [path])
            continue
        if dt > 2 * args.time_limit + 8:
            fnd.bad(f"{tag}: took {dt:.1f} s with --time-limit "
                    f"{args.time_limit}", [path])
        try:
            res = strict_json(out.read_text())
        except (OSError, ValueError) as e:
            fnd.bad(f"{tag}: no/invalid output file ({e})", [path])
            continue
        st = res.get("status")
        fnd.stats[f"{alg} {st}"] += 1
        if st in ("failed", "timeout", "infeasible"):
            why = str((res.get("meta") or {}).get("reason", ""))[:40]
            fnd.stats[f"  reason {alg}: {why}"] += 1
        ops = res.get("operations")
        if res.get("robot") != list(want_robot):
            fnd.bad(f"{tag}: schedule robot {res.get('robot')} != "
                    f"{list(want_robot)}", [path, out])
        if res.get("algorithm") != alg or res.get("instance") != (
                d.get("name") or ""):
            fnd.bad(f"{tag}: algorithm/instance fields "
                    f"{res.get('algorithm')!r}/{res.get('instance')!r}",
                    [path, out])
        want_code = {"optimal": 0, "feasible": 0, "infeasible": 4,
                     "failed": 3}.get(st, 0 if ops else 3)
        if st not in ("optimal", "feasible", "failed", "timeout",
                      "infeasible"):
            fnd.bad(f"{tag}: unknown status {st!r}", [path, out])
            continue
        if code != want_code:
            fnd.bad(f"{tag}: exit {code} for status {st} "
                    f"({len(ops or [])} ops)", [path, out])
        if st in ("failed", "infeasible") and ops:
            fnd.bad(f"{tag}: {st} with operations", [path, out])
        if st == "failed" and not (res.get("meta") or {}).get("reason"):
            fnd.bad(f"{tag}: failed without meta.reason", [path, out])
        if st == "infeasible" and inst.feasible_trivially \
                and not obstacles:
            fnd.bad(f"{tag}: infeasible claimed for n >= 2 without "
                    "obstacles", [path, out])
        if alg == "glc" and st == "failed" and not obstacles:
            fnd.bad(f"{tag}: glc (complete) failed: "
                    f"{res['meta'].get('reason')}", [path, out])
        has = bool(ops) or (st in ("optimal", "feasible")
                            or (st == "timeout" and ops))
        if not has:
            continue
        ok, cnt, idx, why = check_schedule(start, target, want_robot,
                                           obstacles, ops)
        if not ok:
            fnd.bad(f"{tag}: INVALID schedule at op {idx}: {why}",
                    [path, out])
            continue
        fnd.stats["valid schedules"] += 1
        if res.get("cost") != cnt:
            fnd.bad(f"{tag}: cost {res.get('cost')} != recomputed {cnt}",
                    [path, out])
        wc = weigh(cost, cnt)
        if not isinstance(res.get("weighted_cost"), (int, float)) or abs(
                res["weighted_cost"] - wc) > EPS:
            fnd.bad(f"{tag}: weighted_cost {res.get('weighted_cost')} != "
                    f"{wc}", [path, out])
        if cspec == "unit":
            best_unit = wc if best_unit is None else min(best_unit, wc)
        best[cspec] = min(best.get(cspec, math.inf), wc)
        lb = res.get("lower_bound")
        if lb is not None and lb > wc + EPS:
            fnd.bad(f"{tag}: lower_bound {lb} > cost {wc}", [path, out])
        if inst.n <= 5 and (st == "optimal" or lb is not None):
            if cspec not in opts:
                opts[cspec] = optimum(inst, cost)
                fnd.stats["optimum computations"] += 1
            opt = opts[cspec]
            if opt is not None:
                if st == "optimal" and wc > opt + EPS:
                    fnd.bad(f"{tag}: 'optimal' cost {wc} > brute {opt}",
                            [path, out])
                if lb is not None and lb > opt + EPS:
                    fnd.bad(f"{tag}: lower_bound {lb} > OPT {opt}",
                            [path, out])
                if wc < opt - EPS and not obstacles:
                    fnd.stats["cost below region brute (note)"] += 1
                fnd.stats["optimum checks"] += 1
        # verify agrees, on the file and on a tampered copy
        code, vout, verr = run_cli(["verify", str(path), str(out),
                                    "--cost", cspec])
        fnd.stats["verify runs"] += 1
        try:
            v = strict_json(vout)
        except ValueError:
            v = {}
        vwc = v.get("weighted_cost")
        if code != 0 or not v.get("valid") or not isinstance(
                vwc, (int, float)) or abs(vwc - wc) > EPS:
            fnd.bad(f"{tag}: verify exit {code} on a valid schedule "
                    f"{verr.strip()[-200:]!r}", [path, out])
        for _ in range(args.tamper):
            bad_ops = tamper(ops, rng)
            ok2, _c, idx2, _w = check_schedule(start, target, want_robot,
                                               obstacles, bad_ops)
            bad = work / f"tamper{k:03d}.json"
            bad.write_text(json.dumps({**res, "operations": bad_ops}))
            code, vout, verr = run_cli(["verify", str(path), str(bad)])
            fnd.stats["verify runs (tampered)"] += 1
            lines = [ln for ln in verr.splitlines() if ln.strip()]
            if "Traceback" in verr or code != (0 if ok2 else 1):
                fnd.bad(f"{tag}: verify exit {code} on tampered schedule "
                        f"(checker: {'valid' if ok2 else 'invalid'})",
                        [path, bad])
            elif not ok2:
                vi = json.loads(vout).get("index")
                if vi != idx2 or len(lines) != 1:
                    fnd.bad(f"{tag}: verify index {vi} != checker {idx2}"
                            f" or stderr {len(lines)} lines", [path, bad])
    # bound
    code, bout, berr = run_cli(["bound", str(path), "--tsp-time-limit",
                                "1"])
    fnd.stats["bound runs"] += 1
    try:
        b = strict_json(bout)
        bounds = b["bounds"]
        assert isinstance(bounds, dict) and bounds
        assert abs(b["lower_bound"] - max(bounds.values())) < EPS
        assert "tsp_paper" in b["baselines"]
    except (ValueError, KeyError, AssertionError, TypeError) as e:
        fnd.bad(f"{path.name}: bound exit {code}, bad JSON ({e!r}) "
                f"{berr.strip()[-200:]!r}", [path])
        return
    ref = None
    if inst.n <= 5:
        ref = opts.get("unit") if "unit" in opts else optimum(
            inst, CostModel.unit())
    if ref is None:
        ref = best_unit
    if ref is not None:
        for name, val in bounds.items():
            if val > ref + EPS:
                fnd.bad(f"{path.name}: bound {name} = {val} > "
                        f"optimum/upper {ref}", [path])
    # bound under another cost model: <= every verified cost under it
    other = sorted(c for c in best if c != "unit")
    if other:
        cspec = rng.choice(other)
        ref = best[cspec]
        if opts.get(cspec) is not None:
            ref = min(ref, opts[cspec])
        code, bout, berr = run_cli(["bound", str(path), "--cost", cspec,
                                    "--tsp-time-limit", "1"])
        fnd.stats["bound runs (weighted)"] += 1
        try:
            bounds = strict_json(bout)["bounds"]
            for name, val in bounds.items():
                if val > ref + EPS:
                    fnd.bad(f"{path.name}: bound --cost {cspec} {name} = "
                            f"{val} > optimum/upper {ref}", [path])
        except (ValueError, KeyError, TypeError) as e:
            fnd.bad(f"{path.name}: bound --cost {cspec} exit {code} "
                    f"({e!r}) {berr.strip()[-200:]!r}", [path])
    # Bill-E
    if rng.random() < args.bille_rate:
        fuzz_bille(k, path, inst, d, args, work, rng, fnd)


def fuzz_bille(k: int, path: Path, inst: Instance, d: dict[str, Any],
               args: argparse.Namespace, work: Path,
               rng: random.Random, fnd: Findings) -> None:
    alg = rng.choice(["glc", "astar", "ch2c"])
    out = work / f"bille{k:03d}.json"
    if out.exists():
        out.unlink()
    code, _o, err = run_cli(["solve", str(path), "-a", alg, "--robot",
                             "bille", "--time-limit", str(args.time_limit),
                             "-o", str(out)],
                            timeout=60 + 20 * args.time_limit)
    fnd.stats["bille runs"] += 1
    tag = f"{path.name} {alg} --robot bille"
    if "Traceback" in err or code not in (0, 3, 4):
        fnd.bad(f"{tag}: exit {code} {err.strip()[-300:]!r}", [path])
        return
    try:
        res = strict_json(out.read_text())
    except (OSError, ValueError) as e:
        fnd.bad(f"{tag}: no output ({e})", [path])
        return
    st = res.get("status")
    fnd.stats[f"bille {alg} {st}"] += 1
    if st in ("failed", "timeout", "infeasible"):
        why = str((res.get("meta") or {}).get("reason", ""))[:40]
        fnd.stats[f"  reason bille {alg}: {why}"] += 1
    if st in ("failed", "infeasible") or (
            not res.get("operations") and inst.start != inst.target):
        if code not in (3, 4):
            fnd.bad(f"{tag}: exit {code} for status {st}", [path, out])
        return
    if code != 0:
        fnd.bad(f"{tag}: exit {code} for status {st}", [path, out])
    blk = res.get("bille")
    if inst.start == inst.target and not blk:
        return
    if not isinstance(blk, dict):
        fnd.bad(f"{tag}: status {st} without a bille block", [path, out])
        return
    if d.get("bille"):
        want = (tuple(d["bille"]["back"]), tuple(d["bille"]["front"]))
    else:
        r = inst.robot
        want = (r, next(((r[0] + dx, r[1] + dy) for dx, dy in ADJ
                         if (r[0] + dx, r[1] + dy) in inst.start), r))
    got = (tuple(blk.get("back", ())), tuple(blk.get("front", ())))
    if got != want:
        fnd.bad(f"{tag}: start pose {got} != {want}", [path, out])
    ok, idx, why = check_gait(set(inst.start), set(inst.target), got[0],
                              got[1], set(inst.obstacles),
                              blk.get("primitives"))
    if not ok:
        fnd.bad(f"{tag}: INVALID gait at {idx}: {why}", [path, out])
        return
    fnd.stats["valid bille schedules"] += 1
    code, _vo, verr = run_cli(["verify", str(path), str(out), "--robot",
                               "bille"])
    if code != 0:
        fnd.bad(f"{tag}: verify --robot bille exit {code} "
                f"{verr.strip()[-200:]!r}", [path, out])


# ------------------------------------------------------------ bad input
GOOD = {"start": [[0, 0], [1, 0]], "target": [[0, 0], [0, 1]],
        "robot": [0, 0]}


def _inst(**kw: Any) -> str:
    d = dict(GOOD)
    d.update(kw)
    return json.dumps({k: v for k, v in d.items() if v is not ...})


BAD_INSTANCES: dict[str, str] = {
    "malformed": '{"start": [[0,0],[1,0]], "target": ',
    "empty_file": "",
    "top_list": "[1, 2]",
    "top_string": '"x"',
    "top_null": "null",
    "no_start": _inst(start=...),
    "no_target": _inst(target=...),
    "duplicate": _inst(start=[[0, 0], [0, 0]]),
    "disc_start": _inst(start=[[0, 0], [2, 0]]),
    "disc_target": _inst(target=[[0, 0], [0, 2]]),
    "counts": _inst(start=[[0, 0], [1, 0], [2, 0]]),
    "robot_off": _inst(robot=[5, 5]),
    "robot_3": _inst(robot=[0, 0, 0]),
    "obst_start": _inst(obstacles=[[1, 0]]),
    "obst_target": _inst(obstacles=[[0, 1]]),
    "float": _inst(start=[[0, 0.5], [1, 0]]),
    "float_int": _inst(start=[[0, 0.0], [1, 0]]),
    "bool": _inst(start=[[0, True], [1, 0]]),
    "string": _inst(start=[[0, "0"], [1, 0]]),
    "nan": '{"start": [[0, NaN], [1, 0]], "target": [[0,0],[0,1]]}',
    "inf": '{"start": [[0, Infinity], [1, 0]], "target": [[0,0],[0,1]]}',
    "three": _inst(start=[[0, 0, 0], [1, 0]]),
    "one": _inst(start=[[0], [1, 0]]),
    "cell_obj": _inst(start=[{"x": 0, "y": 0}, [1, 0]]),
    "empty_lists": _inst(start=[], target=[], robot=...),
    "start_obj": _inst(start={"a": 1}),
    "huge": _inst(target=[[0, 0], [0, 10**20]]),
    "unknown_field": _inst(colour="red"),
    "name_int": _inst(name=3),
    "meta_list": _inst(meta=[1]),
    "bille_far": _inst(bille={"back": [0, 0], "front": [5, 0]}),
    "bille_str": _inst(bille="x"),
    "deep": "[" * 100000,
    "bad_utf8": b'{"name": "\xff", "start": [[0,0],[1,0]],'
                b' "target": [[0,0],[0,1]]}'.decode("latin-1"),
}
# The last one is written as raw bytes below.


def check_error(name: str, code: int, err: str, want: int,
                fnd: Findings, files: list[Path] = ()) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    fnd.stats["bad-input runs"] += 1
    if code != want or "Traceback" in err or len(lines) != 1 or \
            not lines[0].startswith("tilemover"):
        fnd.bad(f"bad input {name}: exit {code} (want {want}), "
                f"{len(lines)} stderr lines: {err.strip()[-300:]!r}",
                files)


def bad_inputs(work: Path, fnd: Findings) -> None:
    good = work / "good.json"
    good.write_text(json.dumps(GOOD))
    okfile = work / "ok_sched.json"
    okfile.write_text(json.dumps({"robot": [0, 0], "operations": [
        ["pickup", 1, 0], ["dropoff", 0, 1]]}))
    for name, text in BAD_INSTANCES.items():
        p = work / f"bad_{name}.json"
        if name == "bad_utf8":
            p.write_bytes(text.encode("latin-1"))
        else:
            p.write_text(text)
        for cmd in ("solve", "verify", "bound", "show"):
            out = work / f"bad_out_{name}_{cmd}.json"
            argv = {"solve": ["solve", str(p), "-a", "glc", "-o", str(out)],
                    "verify": ["verify", str(p), str(okfile)],
                    "bound": ["bound", str(p)],
                    "show": ["show", str(p)]}[cmd]
            code, _o, err = run_cli(argv)
            check_error(f"{name}/{cmd}", code, err, 2, fnd, [p])
            if out.exists():
                fnd.bad(f"bad input {name}/{cmd}: output written", [p])
    # n = 1: feasible when S == T (exit 0), infeasible otherwise (exit 4)
    for name, d, want in (("n1_same", {"start": [[4, 4]],
                                       "target": [[4, 4]]}, 0),
                          ("n1_diff", {"start": [[4, 4]],
                                       "target": [[4, 5]]}, 4)):
        p = work / f"{name}.json"
        p.write_text(json.dumps(d))
        for alg in ALGS:
            out = work / f"{name}_{alg}.json"
            code, _o, err = run_cli(["solve", str(p), "-a", alg, "-o",
                                     str(out)])
            fnd.stats["n=1 runs"] += 1
            if code != want or "Traceback" in err:
                fnd.bad(f"{name} {alg}: exit {code} (want {want}) "
                        f"{err.strip()[-200:]!r}", [p])
            elif want == 0:
                r = json.loads(out.read_text())
                if r["operations"] or r["status"] != "optimal":
                    fnd.bad(f"{name} {alg}: {r['status']} "
                            f"{r['operations']}", [p])
        for alg in ("glc", "astar"):
            code, _o, err = run_cli(["solve", str(p), "-a", alg, "--robot",
                                     "bille", "-o", str(out)])
            fnd.stats["n=1 runs"] += 1
            if code != want or "Traceback" in err:
                fnd.bad(f"{name} {alg} --robot bille: exit {code} (want "
                        f"{want}) {err.strip()[-200:]!r}", [p])
        code, _o, err = run_cli(["bound", str(p)])
        if code != 0 or "Traceback" in err:
            fnd.bad(f"{name} bound: exit {code} {err.strip()[-200:]!r}",
                    [p])
    # command-line errors with an existing output file that must survive
    keep = work / "existing.json"
    for name, extra in (("unknown_alg", ["-a", "nope"]),
                        ("unknown_cost", ["-a", "glc", "--cost", "x=1"]),
                        ("bad_lambda", ["-a", "glc", "--cost",
                                        "lambda=2"]),
                        ("neg_cost", ["-a", "glc", "--cost",
                                      "pickup=-1"]),
                        ("nan_cost", ["-a", "glc", "--cost",
                                      "pickup=nan"]),
                        ("neg_time", ["-a", "glc", "--time-limit", "-1"]),
                        ("nan_time", ["-a", "glc", "--time-limit", "nan"]),
                        ("str_time", ["-a", "glc", "--time-limit", "x"]),
                        ("bad_param", ["-a", "glc", "--param", "zzz"]),
                        ("unknown_param", ["-a", "glc", "--param",
                                           "zzz=1"]),
                        ("bad_index", ["-a", "glc", "--index", "3"])):
        keep.write_text("precious\n")
        code, _o, err = run_cli(["solve", str(good), *extra, "-o",
                                 str(keep)])
        check_error(name, code, err, 2, fnd, [good])
        if keep.read_text() != "precious\n":
            fnd.bad(f"bad input {name}: existing output clobbered")
    # output paths: a missing directory is created; unwritable ones fail
    nd = work / "missing_dir" / "sub" / "out.json"
    code, _o, err = run_cli(["solve", str(good), "-a", "glc", "-o",
                             str(nd)])
    if code != 0 or not nd.exists():
        fnd.bad(f"output in a missing directory: exit {code} "
                f"{err.strip()[-200:]!r}")
    afile = work / "afile"
    afile.write_text("x")
    adir = work / "adir"
    adir.mkdir(exist_ok=True)
    for name, target in (("out_under_file", afile / "o.json"),
                         ("out_is_dir", adir),
                         ("out_in_proc", Path("/proc/nonexistent/o.json"))):
        code, _o, err = run_cli(["solve", str(good), "-a", "glc", "-o",
                                 str(target)])
        check_error(name, code, err, 2, fnd)
    if afile.read_text() != "x" or list(adir.iterdir()):
        fnd.bad("output errors left files behind")
    huge = work / "huge_apart.json"
    huge.write_text(json.dumps({"start": [[0, 0], [1, 0]], "target": [
        [10**6, 10**6], [10**6 + 1, 10**6]]}))
    code, _o, err = run_cli(["show", str(huge)], timeout=60)
    check_error("show_huge_map", code, err, 2, fnd, [huge])
    # missing input files and directories
    for name, p in (("no_file", work / "nope.json"), ("dir_input", adir)):
        code, _o, err = run_cli(["solve", str(p), "-a", "glc"])
        check_error(name, code, err, 2, fnd)
    # schedule files for verify
    scheds = {
        "s_malformed": "{",
        "s_list": "[]",
        "s_no_ops": json.dumps({"robot": [0, 0]}),
        "s_no_robot": json.dumps({"operations": []}),
        "s_ops_obj": json.dumps({"robot": [0, 0], "operations": {}}),
        "s_kind": json.dumps({"robot": [0, 0],
                              "operations": [["jump", 1, 0]]}),
        "s_short": json.dumps({"robot": [0, 0],
                               "operations": [["move", 1]]}),
        "s_float": json.dumps({"robot": [0, 0],
                               "operations": [["move", 1.0, 0]]}),
        "s_bool": json.dumps({"robot": [0, 0],
                              "operations": [["move", True, 0]]}),
        "s_str": json.dumps({"robot": [0, 0],
                             "operations": [["move", "1", 0]]}),
        "s_robot_bad": json.dumps({"robot": [0], "operations": []}),
        "s_deep": "[" * 100000,
    }
    for name, text in scheds.items():
        s = work / f"{name}.json"
        s.write_text(text)
        code, _o, err = run_cli(["verify", str(good), str(s)])
        check_error(name, code, err, 2, fnd, [s])
        code, _o, err = run_cli(["show", str(good), str(s)])
        check_error(name + "/show", code, err, 2, fnd, [s])
    # invalid but well-formed schedules: exit 1 with the index
    invalid = {
        "v_nonadjacent": [["pickup", 1, 0], ["dropoff", 0, 2]],
        "v_own_tile": [["pickup", 0, 0]],
        "v_carrying_end": [["pickup", 1, 0]],
        "v_not_target": [],
        "v_robot_other": None,
    }
    for name, ops in invalid.items():
        s = work / f"{name}.json"
        robot = [1, 0] if ops is None else [0, 0]
        s.write_text(json.dumps({"robot": robot, "operations": (
            [["pickup", 0, 0], ["move", 0, 0]] if ops is None else ops)}))
        code, vout, err = run_cli(["verify", str(good), str(s)])
        check_error(name, code, err, 1, fnd, [s])
        try:
            if json.loads(vout).get("valid") is not False:
                raise ValueError
        except ValueError:
            fnd.bad(f"{name}: verify stdout is not a 'valid: false' JSON")
    # JSONL set for run with a bad line; a .jsonl with --index
    js = work / "set.jsonl"
    js.write_text(json.dumps(GOOD) + "\n" + '{"start": [[0,0]]\n')
    res = work / "res.jsonl"
    code, _o, err = run_cli(["run", "--sets", str(js), "--algorithms",
                             "glc", "--workers", "1", "--no-progress",
                             "-o", str(res)])
    check_error("run_bad_line", code, err, 2, fnd, [js])
    if res.exists():
        fnd.bad("run with a bad line wrote results")
    code, _o, err = run_cli(["run", "--sets", str(js), "--algorithms",
                             "nope", "-o", str(res)])
    check_error("run_unknown_alg", code, err, 2, fnd, [js])
    js.write_text(json.dumps(GOOD) + "\n\n" + json.dumps(GOOD) + "\n")
    code, _o, err = run_cli(["solve", str(js), "--index", "1", "-a",
                             "glc"])
    if code != 0:
        fnd.bad(f"solve set --index 1: exit {code} {err.strip()!r}")
    for idx in ("2", "-1"):
        code, _o, err = run_cli(["solve", str(js), "--index", idx, "-a",
                                 "glc"])
        check_error(f"index_{idx}", code, err, 2, fnd, [js])
    code, _o, err = run_cli(["verify", str(good), str(okfile), "--cost",
                             "nope"])
    check_error("verify_bad_cost", code, err, 2, fnd)


# ------------------------------------------------------------ main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=20,
                    help="random instances (plus the special ones)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=2.0)
    ap.add_argument("--algorithms", nargs="+", default=list(ALGS))
    ap.add_argument("--tamper", type=int, default=1,
                    help="tampered copies verified per schedule")
    ap.add_argument("--bille-rate", type=float, default=0.3)
    ap.add_argument("--no-bad", action="store_true",
                    help="skip the bad-input battery")
    ap.add_argument("--no-special", action="store_true")
    ap.add_argument("--keep", default="/work/probe/fuzz_cases",
                    help="copy failing inputs here ('' to disable)")
    ap.add_argument("--module", action="store_true",
                    help="run 'python -m experiments.cli' from this "
                         "checkout instead of the console script")
    args = ap.parse_args(argv)
    if args.module:
        CLI[:] = [sys.executable, "-m", "experiments.cli"]
    rng = random.Random(args.seed)
    fnd = Findings(Path(args.keep) if args.keep else None)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fuzz_cli_") as tmp:
        work = Path(tmp)
        if not args.no_bad:
            bad_inputs(work, fnd)
            print(f"bad-input battery: {time.perf_counter() - t0:.0f} s",
                  flush=True)
        insts = instances(args.count, rng)
        if args.no_special:
            insts = insts[: args.count]
        for k, d in enumerate(insts):
            try:
                fuzz_one(k, d, args, work, rng, fnd)
            except Exception as e:  # a bug in the fuzzer or the toolkit
                p = work / f"inst{k:03d}.json"
                fnd.bad(f"inst{k:03d}: fuzzer exception {e!r}", [p])
            if (k + 1) % 5 == 0:
                print(f"... {k + 1}/{len(insts)} instances, "
                      f"{time.perf_counter() - t0:.0f} s", flush=True)
    print(f"\n{len(insts)} instances, "
          f"{time.perf_counter() - t0:.0f} s wall")
    for key in sorted(fnd.stats):
        print(f"  {key:40s} {fnd.stats[key]}")
    print(f"findings: {len(fnd.items)}")
    for it in fnd.items:
        print("  -", it)
    return 1 if fnd.items else 0


if __name__ == "__main__":
    sys.exit(main())
