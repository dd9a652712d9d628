"""Reading and writing the file formats of MODEL.md §3.

Readers raise :class:`~instances.instance.InstanceError` with a one-line
message for any malformed input. Nothing is evaluated or unpickled. Writers
render the whole text first and replace the file atomically, so a failure
never leaves a half-written file.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from instances.instance import Instance, InstanceError, as_cell
from instances.result import Result, Status
from instances.schedule import KINDS, Op, Schedule


def _load_json(text: str, where: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InstanceError(f"{where}: malformed JSON ({e.msg} at line "
                            f"{e.lineno} column {e.colno})") from None
    except RecursionError:
        raise InstanceError(f"{where}: malformed JSON (nested too "
                            "deeply)") from None


def _read_text(path: str | os.PathLike) -> str:
    """The file's text; UTF-8, with a leading byte-order mark ignored
    (Windows editors write one)."""
    try:
        return Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InstanceError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InstanceError(f"{path}: cannot read ({e})") from None


def write_atomic(path: str | os.PathLike, text: str | bytes) -> None:
    """Write ``text`` (or bytes) to ``path`` via a temporary file and
    rename."""
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent or ".", prefix=".tmp-")
    try:
        if isinstance(text, bytes):
            with os.fdopen(fd, "wb") as fb:
                fb.write(text)
        else:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


# ------------------------------------------------------------ instances
def instance_from_json(text: str, where: str = "instance") -> Instance:
    d = _load_json(text, where)
    try:
        return Instance.from_dict(d)
    except InstanceError as e:
        raise InstanceError(f"{where}: {e}") from None


def instance_to_json(inst: Instance) -> str:
    return json.dumps(inst.to_dict(), separators=(",", ":"))


_MAP_CHARS = frozenset(".SBTR#\n\r\t ")


def is_ascii_map(text: str) -> bool:
    """Does ``text`` look like a MODEL.md §3 ASCII map (only map
    characters, starting with one) rather than JSON?"""
    head = text.lstrip()
    return bool(head) and head[0] in "SBTR.#" and set(text) <= _MAP_CHARS


def read_instance(path: str | os.PathLike) -> Instance:
    """Read one instance from a ``.json`` file (or the only line of a
    ``.jsonl`` file, or an ASCII map of MODEL.md §3: ``.`` empty, ``S``,
    ``T``, ``B`` both, ``R`` the robot on a start cell, ``#`` obstacle;
    see :func:`instances.ascii.parse`)."""
    text = _read_text(path)
    if is_ascii_map(text):
        from instances.ascii import parse

        try:
            return parse(text, Path(path).stem)
        except InstanceError as e:
            raise InstanceError(f"{path}: {e}") from None
    if str(path).endswith(".jsonl"):
        insts = list(iter_instance_lines(text, str(path)))
        if len(insts) != 1:
            raise InstanceError(f"{path}: expected one instance, found "
                                f"{len(insts)} (use a set command)")
        return insts[0]
    return instance_from_json(text, str(path))


def iter_instance_lines(text: str, where: str = "set") -> Iterator[Instance]:
    for lineno, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        yield instance_from_json(line, f"{where}:{lineno}")


def read_instances(path: str | os.PathLike) -> list[Instance]:
    """Read a JSON Lines set, or a single-instance ``.json`` file."""
    text = _read_text(path)
    if str(path).endswith(".json"):
        return [instance_from_json(text, str(path))]
    out = list(iter_instance_lines(text, str(path)))
    if not out:
        raise InstanceError(f"{path}: no instances")
    return out


def write_instance(path: str | os.PathLike, inst: Instance) -> None:
    write_atomic(path, json.dumps(inst.to_dict(), indent=None) + "\n")


def write_instances(path: str | os.PathLike,
                    insts: Iterable[Instance]) -> None:
    text = "".join(instance_to_json(i) + "\n" for i in insts)
    write_atomic(path, text)


# ------------------------------------------------------------ schedules
def _as_op(v: Any, i: int) -> Op:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise InstanceError(f"operation {i} must be [kind, x, y], got {v!r}")
    kind = v[0]
    if kind not in KINDS:
        raise InstanceError(f"operation {i} has unknown kind {kind!r}")
    x, y = as_cell(list(v[1:]), f"operation {i} cell")
    return Op(kind, x, y)


def schedule_from_dict(d: Any, where: str = "schedule") -> tuple[Schedule,
                                                                 dict]:
    """Parse a schedule file's object; returns the schedule and the
    remaining fields (status, cost, ...) as given."""
    if not isinstance(d, dict):
        raise InstanceError(f"{where}: a schedule must be a JSON object")
    if "operations" not in d:
        raise InstanceError(f"{where}: schedule has no 'operations'")
    ops_raw = d["operations"]
    if not isinstance(ops_raw, list):
        raise InstanceError(f"{where}: 'operations' must be a list")
    try:
        ops = tuple(_as_op(v, i) for i, v in enumerate(ops_raw))
        robot = as_cell(d["robot"], "robot") if "robot" in d else None
    except InstanceError as e:
        raise InstanceError(f"{where}: {e}") from None
    if robot is None:
        raise InstanceError(f"{where}: schedule has no 'robot'")
    rest = {k: v for k, v in d.items() if k not in ("operations", "robot")}
    return Schedule(robot, ops), rest


def read_schedule(path: str | os.PathLike) -> tuple[Schedule, dict]:
    text = _read_text(path)
    return schedule_from_dict(_load_json(text, str(path)), str(path))


def result_to_dict(res: Result, instance: Instance | None = None) -> dict:
    """The MODEL.md schedule file object for a result."""
    sched = res.schedule
    robot = (sched.robot if sched is not None else
             (instance.robot if instance is not None else None))
    ops = [list(o) for o in sched.operations] if sched is not None else []
    d: dict[str, Any] = {
        "instance": res.instance,
        "algorithm": res.algorithm,
        "robot": list(robot) if robot is not None else None,
        "operations": ops,
        "status": str(res.status),
        "cost": (None if res.counters is None else
                 {k: res.counters[k] for k in
                  ("move_empty", "move_loaded", "pickup", "dropoff",
                   "makespan")}),
        "weighted_cost": res.cost,
        "lower_bound": res.lower_bound,
        "runtime_s": round(res.runtime_s, 6),
        "params": res.params,
        "meta": res.meta,
    }
    if "bille" in res.meta and isinstance(res.meta["bille"], dict):
        d["bille"] = res.meta["bille"]
    return d


def json_safe(obj: Any) -> Any:
    """``obj`` with every NaN or infinite float replaced by ``None``, and
    tuples/sets/numpy scalars made plain, so that ``json.dumps(...,
    allow_nan=False)`` writes standard JSON (RFC 8259 has no ``NaN`` or
    ``Infinity``; a solver's ``meta`` may hold ``-inf`` bounds)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k if isinstance(k, str) else str(k): json_safe(v)
                for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, Status):
        return obj.value
    if obj is None or isinstance(obj, (str, int)):
        return obj
    if hasattr(obj, "item"):  # numpy scalar
        return json_safe(obj.item())
    return obj


def schedule_to_json(res: Result, instance: Instance | None = None) -> str:
    """The schedule file's text: standard JSON (non-finite numbers become
    ``null``), operations on one line."""
    d = json_safe(result_to_dict(res, instance))
    ops = d.pop("operations")
    body = json.dumps(d, default=_json_default, allow_nan=False)
    # Keep one operation per line-ish compactness: operations inline.
    ops_text = json.dumps(ops, separators=(",", ":"))
    return body[:-1] + ', "operations": ' + ops_text + "}\n"


def write_schedule(path: str | os.PathLike, res: Result,
                   instance: Instance | None = None) -> None:
    write_atomic(path, schedule_to_json(res, instance))


def _json_default(o: Any) -> Any:
    if isinstance(o, Status):
        return o.value
    if isinstance(o, (set, frozenset, tuple)):
        return list(o)
    if hasattr(o, "item"):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
