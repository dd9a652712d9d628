"""The ``tilemover`` command line (MODEL.md §4).

Exit codes: 0 success (``optimal``/``feasible``, or ``timeout`` with a
schedule), 1 invalid schedule (``verify``), 2 bad input (including bad
options and unusable output paths), 3 ``failed`` or ``timeout`` without a
schedule, 4 ``infeasible``, 70 an internal error outside ``solve``. Every
error is one line on stderr (``TILEMOVER_DEBUG=1`` shows the traceback).
An algorithm that raises is reported as ``failed`` (exit 3) with the
exception in ``meta.reason``, so ``solve`` always writes a schedule file
once its inputs were accepted; nothing is written on bad input.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from instances.cost import CostModel
from instances.instance import Instance, InstanceError

EXIT_OK, EXIT_INVALID, EXIT_BAD_INPUT, EXIT_NO_SCHEDULE, EXIT_INFEASIBLE = (
    0, 1, 2, 3, 4)
EXIT_INTERNAL = 70
#: ``show`` refuses ASCII maps larger than this many cells.
MAX_ASCII_CELLS = 4_000_000
#: When the command started (``solve --robot bille`` counts its
#: ``--time-limit`` from here, start-up and loading included).
_T0 = time.perf_counter()
#: Seconds kept back from a Bill-E time limit for what the clock above
#: does not see (interpreter start-up before it, writing, exit).
BILLE_EXIT_MARGIN = 2.0


class CLIError(Exception):
    """A one-line error for the user; exit code attached."""

    def __init__(self, msg: str, code: int = EXIT_BAD_INPUT):
        super().__init__(msg)
        self.code = code


# ------------------------------------------------------------ helpers
def _load_instance(path: str, index: int | None = None) -> Instance:
    from instances.io import read_instance, read_instances

    if index is None:
        return read_instance(path)
    insts = read_instances(path)
    if not 0 <= index < len(insts):
        raise CLIError(f"{path}: index {index} out of range "
                       f"(set has {len(insts)} instances)")
    return insts[index]


def _cost(spec: str | None) -> CostModel:
    try:
        return CostModel.parse(spec or "unit")
    except ValueError as e:
        raise CLIError(str(e)) from None


def _params(items: Sequence[str] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items or ():
        if "=" not in item:
            raise CLIError(f"--param expects key=value, got {item!r}")
        k, v = item.split("=", 1)
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out


def _seconds(text: str) -> float | None:
    """argparse type of time limits: seconds >= 0; ``inf`` means none."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected seconds, got {text!r}") from None
    if math.isnan(v) or v < 0:
        raise argparse.ArgumentTypeError(
            f"expected seconds >= 0, got {text!r}")
    return None if math.isinf(v) else v


def _tsp_seconds(text: str) -> float:
    """Like :func:`_seconds` for CP-SAT limits (``inf``: 10**9 s)."""
    v = _seconds(text)
    return 1e9 if v is None else v


def _positive_seconds(text: str) -> float:
    """A finite time limit > 0 (seconds)."""
    v = _seconds(text)
    if v is None or v <= 0:
        raise argparse.ArgumentTypeError(
            f"expected finite seconds > 0, got {text!r}")
    return v


def _check_output(path: str | None) -> None:
    """Fail early (before any solving) on an output path that cannot be
    written; missing parent directories are created."""
    if not path:
        return
    p = Path(path)
    if p.is_dir():
        raise CLIError(f"{path}: output path is a directory")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CLIError(f"{path}: cannot create the output directory "
                       f"({e.strerror or e})") from None
    if not os.access(p.parent, os.W_OK | os.X_OK):
        raise CLIError(f"{path}: output directory is not writable")


def _check_params(fn: Any, params: dict[str, Any], algorithm: str) -> None:
    """Reject parameters that ``fn`` does not take (one-line error)."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return
    ps = sig.parameters.values()
    if any(p.kind is p.VAR_KEYWORD for p in ps):
        return
    known = {p.name for p in ps if p.kind is p.KEYWORD_ONLY} - {
        "cost", "time_limit", "seed"}
    unknown = sorted(set(params) - known)
    if unknown:
        raise CLIError(f"unknown parameter(s) {', '.join(unknown)} for "
                       f"{algorithm}; it takes {', '.join(sorted(known))}")


def _crashed(inst: Instance, algorithm: str, e: BaseException,
             params: dict[str, Any]):
    """A ``failed`` result for an algorithm that raised."""
    from instances.result import Result, Status

    if os.environ.get("TILEMOVER_DEBUG"):
        raise e
    msg = " ".join(str(e).split())[:300]
    return Result(algorithm, inst.name, Status.FAILED, params=dict(params),
                  meta={"reason": f"internal error: {type(e).__name__}: "
                                  f"{msg}"})


def _print_json(obj: Any) -> None:
    """Standard JSON on stdout (non-finite numbers as ``null``)."""
    from instances.io import json_safe

    sys.stdout.write(json.dumps(json_safe(obj), indent=2, default=str)
                     + "\n")


# ------------------------------------------------------------ commands
def cmd_generate(a: argparse.Namespace) -> int:
    from instances import generators
    from instances.io import write_instances

    if a.preset:
        if a.preset not in generators.DEFAULT_SETS:
            raise CLIError(f"unknown preset {a.preset!r}; choose from "
                           f"{', '.join(generators.DEFAULT_SETS)}")
        spec = dict(generators.DEFAULT_SETS[a.preset])
        family = spec.pop("family")
        insts = generators.generate(family, **spec, **_obstacle_kw(a))
    else:
        if a.family is None or a.count is None or a.seed is None:
            raise CLIError("generate needs FAMILY, --count and --seed "
                           "(or --preset NAME)")
        if a.family not in generators.FAMILIES:
            raise CLIError(f"unknown family {a.family!r}; choose from "
                           f"{', '.join(generators.FAMILIES)}")
        kw: dict[str, Any] = {}
        if a.tiles:
            if len(a.tiles) > 2:
                raise CLIError("--tiles takes n or LO HI")
            kw["tiles"] = a.tiles[0] if len(a.tiles) == 1 else tuple(a.tiles)
        if a.gap:
            if len(a.gap) > 2:
                raise CLIError("--gap takes g or LO HI")
            kw["gap"] = (a.gap[0], a.gap[-1])
        if a.scaled:
            kw["scaled"] = a.scaled
        if a.robot != "default":
            kw["robot"] = a.robot
        kw.update(_obstacle_kw(a))
        try:
            insts = generators.generate(a.family, a.count, a.seed, **kw)
        except ValueError as e:
            raise CLIError(str(e)) from None
    write_instances(a.output, insts)
    print(f"wrote {len(insts)} instances to {a.output}", file=sys.stderr)
    return EXIT_OK


def _obstacle_kw(a: argparse.Namespace) -> dict[str, Any]:
    """``generate``'s obstacle options, checked before anything runs."""
    d, m = a.obstacles, a.obstacle_margin
    if d is None:
        if m is not None:
            raise CLIError("--obstacle-margin needs --obstacles DENSITY")
        return {}
    if not (0 <= d < 1):
        raise CLIError(f"--obstacles takes a density in [0, 1), got {d:g}")
    if m is not None and m < 0:
        raise CLIError(f"--obstacle-margin must be >= 0, got {m}")
    if d == 0:
        return {}
    from experiments.study_obstacles import check_solvable
    from instances.generators import DEFAULT_OBSTACLE_MARGIN

    return {"obstacles": d, "check": check_solvable,
            "obstacle_margin": DEFAULT_OBSTACLE_MARGIN if m is None else m}


def cmd_solve(a: argparse.Namespace) -> int:
    from instances.io import schedule_to_json, write_atomic
    from instances.result import Status
    from solvers.registry import ALGORITHMS, solve

    inst = _load_instance(a.instance, a.index)
    cost = _cost(a.cost)
    params = _params(a.param)
    if a.algorithm not in ALGORITHMS:
        raise CLIError(f"unknown algorithm {a.algorithm!r}; choose from "
                       f"{', '.join(ALGORITHMS)}")
    try:
        fn = ALGORITHMS[a.algorithm].load()
    except (ImportError, AttributeError) as e:
        raise CLIError(f"algorithm {a.algorithm!r} is not available: "
                       f"{e}") from None
    if a.robot != "bille":
        _check_params(fn, params, a.algorithm)
    _check_output(a.output)
    try:
        if a.robot == "bille":
            from solvers.bille_solve import solve_bille

            limit = a.time_limit
            if limit is not None and math.isfinite(limit):
                # the limit holds for the whole command
                limit = max(0.0, limit - (time.perf_counter() - _T0)
                            - BILLE_EXIT_MARGIN)
            res = solve_bille(inst, a.algorithm, cost=cost,
                              time_limit=limit, seed=a.seed,
                              rules=_rules(a), **params)
        else:
            res = solve(inst, a.algorithm, cost=cost,
                        time_limit=a.time_limit, seed=a.seed, **params)
    except KeyboardInterrupt:
        raise
    except (TypeError, ValueError) as e:
        if not params or os.environ.get("TILEMOVER_DEBUG"):
            res = _crashed(inst, a.algorithm, e, params)
        else:  # most likely a bad --param value
            raise CLIError(f"bad parameter for {a.algorithm}: "
                           f"{' '.join(str(e).split())}") from None
    except Exception as e:  # never a traceback; report as failed
        res = _crashed(inst, a.algorithm, e, params)
    text = schedule_to_json(res, inst)
    if a.output:
        write_atomic(a.output, text)
    else:
        sys.stdout.write(text)
    print(res.summary(), file=sys.stderr)
    if res.status == Status.INFEASIBLE:
        print(f"tilemover: infeasible: {res.meta.get('reason', '')}",
              file=sys.stderr)
        return EXIT_INFEASIBLE
    if res.schedule is None:
        return EXIT_NO_SCHEDULE
    return EXIT_OK


def cmd_verify(a: argparse.Namespace) -> int:
    from instances.io import read_schedule
    from instances.verify import verify

    inst = _load_instance(a.instance, a.index)
    cost = _cost(a.cost)
    if a.robot == "bille":
        return _verify_bille(inst, a.schedule, _rules(a))
    sched, _rest = read_schedule(a.schedule)
    v = verify(inst, sched, cost)
    _print_json(v.to_dict())
    if not v.ok:
        print(f"tilemover: invalid schedule: operation {v.index}: "
              f"{v.reason}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def _rules(a: argparse.Namespace):
    from instances.bille import BilleRules

    try:
        return BilleRules(front_clear=not a.no_front_clear,
                          max_neighbours=a.max_neighbours,
                          assist=not a.no_assist,
                          assist_cost=a.assist_cost, reach=a.reach)
    except ValueError as e:
        raise CLIError(f"bad Bill-E rules: {e}") from None


def _assist_cost(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = -1.0
    if not (v >= 0 and v != float("inf")):
        raise argparse.ArgumentTypeError(
            f"must be a finite number >= 0, not {text!r}")
    return v


def _verify_bille(inst: Instance, path: str, rules) -> int:
    from instances import bille
    from instances.io import _load_json, _read_text

    d = _load_json(_read_text(path), path)
    if isinstance(d, dict) and "bille" not in d and d.get("operations") == []:
        # A run without a schedule (failed, infeasible): the empty
        # sequence from the instance's pose, which verifies iff S = T.
        try:
            pose = bille.default_pose(inst)
        except InstanceError:
            pose = bille.Pose(inst.robot, inst.robot)
        prims: list[str] = []
    elif not isinstance(d, dict) or "bille" not in d:
        raise CLIError(f"{path}: no 'bille' block (run solve --robot "
                       "bille)")
    else:
        pose, prims = bille.from_dict(d["bille"])
    v = bille.verify_gait(inst, pose.back, pose.front, prims, rules)
    _print_json(v.to_dict())
    if not v.ok:
        print(f"tilemover: invalid Bill-E schedule: primitive {v.index}: "
              f"{v.reason}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def cmd_bound(a: argparse.Namespace) -> int:
    import lower_bounds as lb
    from solvers.certify import certified_bound

    inst = _load_instance(a.instance, a.index)
    cost = _cost(a.cost)
    cb = certified_bound(inst, cost, time_limit=a.time_limit)
    out: dict[str, Any] = {
        "bounds": cb.bounds,
        "lower_bound": cb.value,
        "source": cb.source,
    }
    if cb.search is not None:
        out["search"] = cb.search
    base = lb.tsp_paper(inst, time_limit=a.tsp_time_limit)
    out["baselines"] = {"tsp_paper": base.value}
    details = base.to_dict()
    details.pop("pairs", None)
    out["baseline_details"] = {"tsp_paper": details}
    _print_json(out)
    return EXIT_OK


def cmd_show(a: argparse.Namespace) -> int:
    from instances.ascii import render

    inst = _load_instance(a.instance, a.index)
    sched = None
    if a.schedule:
        from instances.io import read_schedule
        from instances.verify import verify

        sched, _rest = read_schedule(a.schedule)
        v = verify(inst, sched)
        if not v.ok:
            raise CLIError(f"invalid schedule: operation {v.index}: "
                           f"{v.reason}", EXIT_INVALID)
    pose = None
    gait = None
    if a.robot == "bille":
        from instances.bille import default_pose, from_dict, verify_gait

        p = default_pose(inst)
        if a.schedule:
            from instances.io import _load_json, _read_text

            d = _load_json(_read_text(a.schedule), a.schedule)
            if isinstance(d, dict) and "bille" in d:
                p, prims = from_dict(d["bille"])
                gait = verify_gait(inst, p.back, p.front, prims, _rules(a))
                if not gait.ok:
                    raise CLIError(f"invalid Bill-E schedule: primitive "
                                   f"{gait.index}: {gait.reason}",
                                   EXIT_INVALID)
        pose = (p.back, p.front)
    if a.output:
        from experiments.animate import save

        save(inst, sched, a.output, pose=pose,
             cost=_cost(a.cost) if a.cost else None)
        print(f"wrote {a.output}", file=sys.stderr)
        return EXIT_OK
    cells = inst.start | inst.target | inst.obstacles
    w = max(c[0] for c in cells) - min(c[0] for c in cells) + 1
    h = max(c[1] for c in cells) - min(c[1] for c in cells) + 1
    if w * h > MAX_ASCII_CELLS:
        raise CLIError(f"{a.instance}: a {w} x {h} map is too large for "
                       "ASCII; use -o FILE.png")
    name = inst.name or Path(a.instance).stem
    print(f"{name}: n = {inst.n}, robot at {list(inst.robot)}")
    if pose is not None:
        print(f"Bill-E: back foot {list(pose[0])}, front foot "
              f"{list(pose[1])}")
    print(render(inst))
    if sched is not None:
        from experiments.plots import replay

        tiles, robot = replay(inst, sched)
        print(f"after {len(sched)} operations:")
        print(render(inst, tiles, robot))
    if gait is not None:
        _show_assists(inst, gait)
    return EXIT_OK


def _show_assists(inst: Instance, gait) -> None:
    """Print the gait counts, list the assisted operations and mark their
    cells ``A`` on the start map (cells outside it are only listed)."""
    from instances.ascii import render

    c = gait.counters
    print(f"Bill-E: {c['primitives']} primitives, {gait.assists} assisted, "
          f"{gait.hard_locations} hard, gait makespan "
          f"{gait.gait_makespan:g}")
    if not gait.assisted:
        return
    for i, kind, q in gait.assisted:
        print(f"  primitive {i}: {kind} at {list(q)}")
    rows = [list(r) for r in render(inst).splitlines()]
    cells = inst.start | inst.target | inst.obstacles
    x0 = min(x for x, _ in cells)
    y1 = max(y for _, y in cells)
    for _i, _k, (x, y) in gait.assisted:
        r, col = y1 - y, x - x0
        if 0 <= r < len(rows) and 0 <= col < len(rows[r]):
            rows[r][col] = "A"
    print("assisted cells (A) on the start map:")
    print("\n".join("".join(r) for r in rows))


def cmd_run(a: argparse.Namespace) -> int:
    from experiments.runner import make_jobs, run
    from instances.io import read_instances
    from solvers.registry import ALGORITHMS

    sets: dict[str, list[Instance]] = {}
    for name in a.sets or ():
        if name.endswith((".jsonl", ".json")):
            sets[Path(name).stem] = read_instances(name)
        else:
            from instances.generators import load_bundled

            try:
                sets[name] = load_bundled(name)
            except (KeyError, FileNotFoundError, ValueError):
                raise CLIError(f"unknown bundled set {name!r}") from None
    if not sets:
        raise CLIError("run needs --sets (bundled names or .jsonl files)")
    if a.limit:
        sets = {k: v[: a.limit] for k, v in sets.items()}
    for alg in a.algorithms:
        if alg not in ALGORITHMS:
            raise CLIError(f"unknown algorithm {alg!r}")
    costs = a.cost or ["unit"]
    for c in costs:
        _cost(c)
    params: dict[str, dict[str, Any]] = {}
    for item in a.param or ():
        if ":" not in item:
            raise CLIError("--param for run is ALGORITHM:KEY=VALUE")
        alg, kv = item.split(":", 1)
        params.setdefault(alg, {}).update(_params([kv]))
    jobs = make_jobs(sets, a.algorithms, costs, params, a.seeds,
                     a.time_limit, with_bounds=not a.no_bounds,
                     with_tsp=a.tsp, tsp_time_limit=a.tsp_time_limit)
    rows = run(jobs, a.output, workers=a.workers, scheduler=a.scheduler,
               progress=not a.no_progress)
    print(f"{len(rows)} new rows in {a.output} ({len(jobs)} jobs in all)",
          file=sys.stderr)
    return EXIT_OK


def cmd_reproduce(a: argparse.Namespace) -> int:
    from experiments.reproduce import reproduce

    out = reproduce(a.output, quick=a.quick, workers=a.workers,
                    scheduler=a.scheduler, progress=not a.no_progress,
                    limit=a.limit, tsp_time_limit=a.tsp_time_limit,
                    portfolio_time=a.portfolio_time, skip=a.skip)
    print(f"figures and summary.md written to {out}", file=sys.stderr)
    return EXIT_OK


def cmd_best_known(a: argparse.Namespace) -> int:
    from experiments import best_known as bk
    from solvers.registry import ALGORITHMS

    sets = a.sets or ([a.set] if getattr(a, "set", None) else
                      list(bk.SETS))
    for s in sets:
        if s not in bk.SETS:
            raise CLIError(f"unknown bundled set {s!r}; choose from "
                           f"{', '.join(bk.SETS)}")
    if a.action == "extract":
        if a.index is None or not a.output or len(sets) != 1:
            raise CLIError("best-known extract needs --set, --index and "
                           "-o DIR")
        ip, sp = bk.extract(sets[0], a.index, a.output, directory=a.dir)
        print(f"{ip}\n{sp}")
        print(f"check with: tilemover verify {ip} {sp}", file=sys.stderr)
        return EXIT_OK
    if a.action == "table":
        text = bk.table_markdown(a.dir, sets)
        if a.output:
            _check_output(a.output)
            from instances.io import write_atomic

            write_atomic(a.output, text)
        else:
            sys.stdout.write(text)
        return EXIT_OK
    # run
    if a.algorithm not in ALGORITHMS:
        raise CLIError(f"unknown algorithm {a.algorithm!r}")
    if a.first < 0:
        raise CLIError("--first must be >= 0")
    if a.time_limit is None:
        raise CLIError("best-known run needs a finite --time-limit")
    stop_at = None
    if a.stop_after is not None:
        stop_at = time.time() + a.stop_after
    n = bk.update(sets, first=a.first,
                  indices=(None if a.index is None else [a.index]),
                  directory=a.dir, algorithm=a.algorithm,
                  time_limit=a.time_limit,
                  seed=a.seed, bound_time=a.bound_time,
                  params=_params(a.param), paper_rows=a.paper_rows,
                  force=a.force, stop_at=stop_at,
                  progress=not a.no_progress)
    print(f"{n} runs; files in {a.dir}", file=sys.stderr)
    return EXIT_OK


def cmd_demo(a: argparse.Namespace) -> int:
    from experiments.demo import run_demo

    return run_demo(a.set, a.index, a.time_limit)


# ------------------------------------------------------------ parser
class _Parser(argparse.ArgumentParser):
    """argparse with MODEL.md §4's one-line errors (exit 2, no usage
    block; ``--help`` still prints the usage)."""

    def error(self, message: str) -> NoReturn:
        msg = " ".join(message.split())
        self.exit(EXIT_BAD_INPUT,
                  f"{self.prog}: error: {msg} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="tilemover",
        description="Reconfigure connected tile arrangements with a single "
                    "robot: generate, solve, verify, bound, show.")
    sub = p.add_subparsers(dest="command", required=True)

    g = sub.add_parser("generate", help="generate an instance set (JSONL)")
    g.add_argument("family", nargs="?",
                   help="boxy, snakey, overlapping or bisector")
    g.add_argument("--count", type=int)
    g.add_argument("--seed", type=int)
    g.add_argument("--tiles", type=int, nargs="+", metavar="N",
                   help="tile count n, or a range LO HI")
    g.add_argument("--gap", type=int, nargs="+", metavar="G",
                   help="bounding-box gap, or a range LO HI")
    g.add_argument("--scaled", type=int, choices=[2],
                   help="generate 2-scaled shapes")
    g.add_argument("--robot", choices=["default", "random"],
                   default="default",
                   help="robot start: MODEL.md's default rule or a random "
                        "start tile")
    g.add_argument("--preset", help="reproduce a bundled set by name")
    g.add_argument("--obstacles", type=float, metavar="DENSITY",
                   help="obstacle cells: this share of the free cells of "
                        "the bounding box of S and T grown by the margin, "
                        "drawn at random (seeded); kept only when GLC or "
                        "exact A* (n <= 10) solves the instance, or when "
                        "one proves it infeasible (meta.feasible)")
    g.add_argument("--obstacle-margin", type=int, metavar="M",
                   help="cells added around the bounding box (default 2)")
    g.add_argument("-o", "--output", required=True)
    g.set_defaults(func=cmd_generate)

    def add_instance(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("instance", help="instance .json (or .jsonl set "
                                         "with --index)")
        sp.add_argument("--index", type=int,
                        help="pick instance K of a .jsonl set")

    def add_bille_rules(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--no-front-clear", action="store_true",
                        help="Bill-E: allow a tile in front of the "
                             "pickup/dropoff location")
        sp.add_argument("--max-neighbours", action="store_true",
                        help="Bill-E: forbid hard locations (>= 2 "
                             "occupied neighbours)")
        sp.add_argument("--no-assist", action="store_true",
                        help="Bill-E: forbid assisted (manual) pickups "
                             "and dropoffs")
        sp.add_argument("--assist-cost", type=_assist_cost, default=10.0,
                        metavar="K",
                        help="Bill-E: weight of one assisted operation "
                             "(default 10)")
        sp.add_argument("--reach", choices=["sides", "front"],
                        default="sides",
                        help="Bill-E: cells the gripper handles: front, "
                             "left and right of the front foot (sides, "
                             "default) or only in front")

    s = sub.add_parser("solve", help="run an algorithm, write a schedule")
    add_instance(s)
    s.add_argument("--algorithm", "-a", required=True)
    s.add_argument("--time-limit", type=_seconds,
                   help="seconds (>= 0; inf for none)")
    s.add_argument("--cost", help="unit | lambda=L | pickup=K | "
                                  "move_empty=a,move_loaded=b,pickup=c,"
                                  "dropoff=d")
    s.add_argument("--robot", choices=["abstract", "bille"],
                   default="abstract")
    s.add_argument("--seed", type=int, default=0)
    add_bille_rules(s)
    s.add_argument("--param", action="append", metavar="KEY=VALUE",
                   help="algorithm parameter (repeatable)")
    s.add_argument("-o", "--output", help="schedule file (stdout if "
                                          "omitted)")
    s.set_defaults(func=cmd_solve)

    v = sub.add_parser("verify", help="check a schedule, print its cost")
    add_instance(v)
    v.add_argument("schedule")
    v.add_argument("--robot", choices=["abstract", "bille"],
                   default="abstract")
    v.add_argument("--cost")
    add_bille_rules(v)
    v.set_defaults(func=cmd_verify)

    b = sub.add_parser("bound", help="lower bounds and the TSP baseline")
    add_instance(b)
    b.add_argument("--cost")
    b.add_argument("--tsp-time-limit", type=_tsp_seconds, default=10.0)
    b.add_argument("--time-limit", type=_tsp_seconds, default=30.0,
                   help="seconds for the bounds; with time left after the "
                        "closed-form ones, exact A* (n <= 16) may raise "
                        "the bound (0: closed-form only)")
    b.set_defaults(func=cmd_bound)

    sh = sub.add_parser("show", help="ASCII map, or a picture with -o")
    add_instance(sh)
    sh.add_argument("schedule", nargs="?")
    sh.add_argument("-o", "--output",
                    help="picture (.png) or animation (.gif, .html)")
    sh.add_argument("--robot", choices=["abstract", "bille"],
                    default="abstract",
                    help="bille: draw the two feet and the heading")
    sh.add_argument("--cost", help="cost model of the HTML player's "
                    "'cost so far' counter (default unit)")
    add_bille_rules(sh)
    sh.set_defaults(func=cmd_show)

    def add_parallel(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--workers", type=int, default=0,
                        help="processes (default: the core count)")
        sp.add_argument("--scheduler",
                        help="Dask scheduler address, or 'local' for a "
                             "local Dask cluster")
        sp.add_argument("--no-progress", action="store_true")

    r = sub.add_parser("run", help="run an experiment grid (resumable)")
    r.add_argument("--sets", nargs="+",
                   help="bundled set names or .jsonl files")
    r.add_argument("--algorithms", nargs="+", default=["ch2c", "glc",
                                                       "mwpm"])
    r.add_argument("--cost", action="append",
                   help="cost model (repeatable)")
    r.add_argument("--param", action="append",
                   metavar="ALG:KEY=VALUE")
    r.add_argument("--seeds", type=int, nargs="+", default=[0])
    r.add_argument("--time-limit", type=_seconds)
    r.add_argument("--limit", type=int, help="first N instances per set")
    r.add_argument("--tsp", action="store_true",
                   help="also compute the paper's TSP baseline per row")
    r.add_argument("--tsp-time-limit", type=_tsp_seconds, default=None,
                   help="seconds per TSP baseline (default: scaled with "
                        "n, n²/400 in [2, 60])")
    r.add_argument("--no-bounds", action="store_true")
    add_parallel(r)
    r.add_argument("-o", "--output", required=True,
                   help="results .jsonl (appended; existing rows skipped)")
    r.set_defaults(func=cmd_run)

    rp = sub.add_parser("reproduce", help="the seed's figures + summary")
    rp.add_argument("--quick", action="store_true",
                    help="small subset, a few minutes")
    rp.add_argument("--limit", type=int,
                    help="instances per set (default: all, or 25 quick)")
    rp.add_argument("--tsp-time-limit", type=_tsp_seconds, default=None,
                    help="seconds per TSP baseline (default: scaled with "
                         "n, n²/400 in [2, 60]; status and gap recorded)")
    rp.add_argument("--portfolio-time", type=_positive_seconds,
                    default=None,
                    help="seconds per portfolio run on the first 100 "
                         "instances per set and the small ones (default "
                         "10, quick 1)")
    from experiments.reproduce import SKIPPABLE

    rp.add_argument("--skip", nargs="+", default=[],
                    choices=list(SKIPPABLE),
                    help="studies to leave out (their section says so)")
    add_parallel(rp)
    rp.add_argument("-o", "--output", required=True, help="directory")
    rp.set_defaults(func=cmd_reproduce)

    bkp = sub.add_parser(
        "best-known", help="best-known schedules of the bundled sets: "
                           "extract, table, run (resumable)",
        description="Best-known schedules (docs/best_known/<set>.jsonl.gz)."
                    " extract: write an instance and its schedule file for "
                    "'tilemover verify'; table: the markdown table; run: "
                    "run an algorithm and keep the cheaper verified "
                    "schedule (resumable, never replaces a cheaper one).")
    bkp.add_argument("action", choices=["extract", "table", "run"])
    bkp.add_argument("--set", help="one bundled set")
    bkp.add_argument("--sets", nargs="+", help="bundled sets (default all)")
    bkp.add_argument("--index", type=int,
                     help="instance index (extract; run: only this one)")
    bkp.add_argument("--dir", default="docs/best_known",
                     help="directory of the <set>.jsonl.gz files")
    bkp.add_argument("-o", "--output",
                     help="extract: directory; table: markdown file")
    bkp.add_argument("--first", type=int, default=100,
                     help="run: the first N instances per set")
    bkp.add_argument("--algorithm", default="portfolio")
    bkp.add_argument("--time-limit", type=_seconds, default=10.0)
    bkp.add_argument("--seed", type=int, default=0)
    bkp.add_argument("--param", action="append", metavar="KEY=VALUE")
    bkp.add_argument("--bound-time", type=_tsp_seconds, default=3.0,
                     help="seconds for the expensive lower bounds")
    bkp.add_argument("--paper-rows",
                     help="results .jsonl[.gz] with ch2c/glc/mwpm rows "
                          "(cheapest paper cost per instance)")
    bkp.add_argument("--stop-after", type=_seconds,
                     help="start no new instance after this many seconds")
    bkp.add_argument("--force", action="store_true",
                     help="rerun instances that have a run with these "
                          "settings")
    bkp.add_argument("--no-progress", action="store_true")
    bkp.set_defaults(func=cmd_best_known)

    d = sub.add_parser("demo", help="run the algorithms on a bundled "
                                    "instance and compare them")
    d.add_argument("--set", default="boxy")
    d.add_argument("--index", type=int,
                   help="instance of the set (default: the first with "
                        "n <= 40)")
    d.add_argument("--time-limit", type=_tsp_seconds, default=10.0)
    d.set_defaults(func=cmd_demo)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    a = parser.parse_args(argv)
    try:
        return a.func(a)
    except CLIError as e:
        print(f"tilemover: error: {e}", file=sys.stderr)
        return e.code
    except (InstanceError, ValueError, KeyError, TypeError) as e:
        if os.environ.get("TILEMOVER_DEBUG"):
            raise
        msg = " ".join(str(e).split())
        print(f"tilemover: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:  # unwritable output, broken pipe, ...
        if os.environ.get("TILEMOVER_DEBUG"):
            raise
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        print(f"tilemover: error: {where}{e.strerror or e}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("tilemover: interrupted", file=sys.stderr)
        return 130
    except Exception as e:
        if os.environ.get("TILEMOVER_DEBUG"):
            raise
        msg = " ".join(str(e).split())[:300]
        print(f"tilemover: internal error: {type(e).__name__}: {msg}",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
