"""The experiment runner: algorithms × instance sets × cost models × params.

Every schedule is re-verified here before its row is written; one JSON
Lines row per run; resumable (rows already in the output are skipped, a
torn last line from a killed run is discarded); parallel over processes on
one machine or over a Dask cluster with the same rows.
"""

from __future__ import annotations

import contextlib
import gzip
import hashlib
import json
import os
import platform
import socket
import time
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from instances.cost import CostModel
from instances.instance import Instance

ROW_VERSION = 1


@dataclass(frozen=True)
class Job:
    """One run. ``instance`` travels with the job (no file re-reading)."""

    set_name: str
    index: int
    instance: Instance = field(compare=False, repr=False)
    algorithm: str
    cost: str = "unit"
    params: tuple[tuple[str, Any], ...] = ()
    seed: int = 0
    time_limit: float | None = None
    with_bounds: bool = True
    with_tsp: bool = False
    #: Seconds for the TSP baseline; None: scaled with n
    #: (:func:`lower_bounds.tsp_paper.scaled_time_limit`).
    tsp_time_limit: float | None = None

    @property
    def key(self) -> str:
        """Stable identity of the run, used for resuming."""
        ident = json.dumps([self.set_name, self.index, self.instance.name,
                            self.algorithm, self.cost, list(self.params),
                            self.seed, self.time_limit], sort_keys=True,
                           default=str)
        return hashlib.sha1(ident.encode()).hexdigest()[:16]


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for pkg in ("tilemover", "ortools", "pulp", "highspy", "numpy", "scipy",
                "networkx"):
        with contextlib.suppress(metadata.PackageNotFoundError):
            out[pkg] = metadata.version(pkg)
    return out


def run_job(job: Job) -> dict[str, Any]:
    """Execute one job and return its row (never raises)."""
    from instances.verify import verify
    from solvers.registry import solve

    started = time.time()
    row: dict[str, Any] = {
        "key": job.key, "row_version": ROW_VERSION, "set": job.set_name,
        "index": job.index, "instance": job.instance.name,
        "n": job.instance.n, "algorithm": job.algorithm, "cost_model":
        job.cost, "params": dict(job.params), "seed": job.seed,
        "time_limit": job.time_limit, "host": socket.gethostname(),
        "cpu_count": os.cpu_count(), "started_at": started,
        "pid": os.getpid(), "versions": _versions(),
    }
    cost = CostModel.parse(job.cost)
    t0 = time.perf_counter()
    try:
        res = solve(job.instance, job.algorithm, cost=cost,
                    time_limit=job.time_limit, seed=job.seed,
                    **dict(job.params))
    except Exception as e:  # a crash is a result too, never a lost row
        row.update(status="error", verified=False, counters=None, cost=None,
                   lower_bound=None, runtime_s=time.perf_counter() - t0,
                   meta={"reason": f"{type(e).__name__}: {e}"})
        return _jsonable(row)
    wall = time.perf_counter() - t0
    verified = False
    counters = None
    weighted = None
    if res.schedule is not None:
        v = verify(job.instance, res.schedule, cost)
        verified = v.ok
        if v.ok:
            counters, weighted = v.counters, v.cost
        else:  # cannot happen after solve(); never write it as a success
            res.meta["reason"] = f"unverified schedule: {v.reason}"
    row.update(
        status=str(res.status) if (res.schedule is None or verified)
        else "error",
        verified=verified, counters=counters, cost=weighted,
        lower_bound=res.lower_bound, runtime_s=wall,
        runtime_algorithm_s=res.runtime_s,
        meta=res.meta,
    )
    if job.with_bounds:
        row["best_lower_bound"] = _cached(
            ("lb", job.instance.name, job.cost, _cells_key(job.instance)),
            lambda: _lower_bound(job.instance, cost))
    if job.with_tsp:
        row.update(_cached(
            ("tsp", job.instance.name, job.tsp_time_limit,
             _cells_key(job.instance)),
            lambda: _tsp(job.instance, job.tsp_time_limit)))
    # What is written is what is returned: standard JSON, ``null`` for the
    # ``inf`` bound of an infeasible instance (MODEL.md: a bound "when one
    # is known"; the status says why).
    return _jsonable(row)


# Per-process cache: the bound and the baseline depend on the instance (and
# cost model) only, not on the algorithm, so a group of jobs on one instance
# computes them once.
_CACHE: dict[tuple, Any] = {}


def _cached(key: tuple, fn):
    if key not in _CACHE:
        if len(_CACHE) > 4096:
            _CACHE.clear()
        _CACHE[key] = fn()
    return _CACHE[key]


def _cells_key(inst: Instance) -> int:
    return hash((inst.start, inst.target, inst.robot))


def _lower_bound(inst: Instance, cost: CostModel) -> float:
    import lower_bounds as lb

    return lb.best_lower_bound(inst, cost=cost)


def _tsp(inst: Instance, time_limit: float | None) -> dict[str, Any]:
    """The baseline's value, whether it is proven optimal (``tsp_status``),
    its relative gap and bound, the limit it had and the time it took."""
    import lower_bounds as lb
    from lower_bounds.tsp_paper import scaled_time_limit

    if time_limit is None:
        time_limit = scaled_time_limit(inst.n)
    t0 = time.perf_counter()
    base = lb.tsp_paper(inst, time_limit=time_limit)
    return {"tsp_paper": base.value, "tsp_status": base.status,
            "tsp_gap": base.gap, "tsp_bound": base.bound,
            "tsp_method": base.method, "tsp_time_limit": time_limit,
            "tsp_runtime_s": time.perf_counter() - t0}


def run_group(jobs: Sequence[Job]) -> list[dict[str, Any]]:
    """Run the jobs of one instance in one process (shared cache)."""
    return [run_job(j) for j in jobs]


def _jsonable(obj: Any) -> Any:
    """Plain JSON data: non-finite floats (an infeasible instance's
    ``best_lower_bound`` is ``inf``; a solver's ``meta`` may hold ``±inf``
    or NaN) become ``null``, other objects their ``str``."""
    from instances.io import json_safe

    return json.loads(json.dumps(json_safe(obj), default=str,
                                 allow_nan=False))


# ------------------------------------------------------------ resume
def read_rows(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Complete rows of a results file (``.jsonl``, or ``.jsonl.gz`` as
    the bundled reproduction ships); a torn trailing line is ignored."""
    p = Path(path)
    if not p.exists():
        return []
    rows = []
    opener = gzip.open if p.suffix == ".gz" else open
    with opener(p, "rt", encoding="utf-8") as fh:
        try:
            for line in fh:
                if not line.endswith("\n"):
                    break  # torn write from a killed run
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError:
                    continue
        except EOFError:  # a truncated .gz: keep the complete rows
            pass
    return rows


def _repair_tail(path: Path) -> None:
    """Cut a torn last line so that appends start on a fresh line."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with path.open("rb+") as fh:
        data = fh.read()
        if data.endswith(b"\n"):
            return
        cut = data.rfind(b"\n") + 1
        fh.truncate(cut)


def _drop_errors(path: Path) -> None:
    """Remove rows of crashed runs (status ``error``) so that a resumed run
    retries them; results (including ``failed``) are kept."""
    if not path.exists():
        return
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    keep = [ln for ln in lines if _status(ln) != "error"]
    if len(keep) != len(lines):
        from instances.io import write_atomic

        write_atomic(path, "".join(keep))


def _status(line: str) -> Any:
    try:
        return json.loads(line).get("status")
    except (json.JSONDecodeError, AttributeError):
        return None


def row_to_json(row: dict[str, Any]) -> str:
    """One row as standard JSON (RFC 8259: no ``NaN``/``Infinity``; every
    non-finite number is written as ``null``)."""
    from instances.io import json_safe

    return json.dumps(json_safe(row), separators=(",", ":"), default=str,
                      allow_nan=False)


def _append(fh, row: dict[str, Any]) -> None:
    fh.write(row_to_json(row) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


# ------------------------------------------------------------ jobs
def make_jobs(sets: dict[str, Sequence[Instance]], algorithms: Sequence[str],
              costs: Sequence[str] = ("unit",),
              params: dict[str, dict[str, Any]] | None = None,
              seeds: Sequence[int] = (0,), time_limit: float | None = None,
              with_bounds: bool = True, with_tsp: bool = False,
              tsp_time_limit: float | None = None) -> list[Job]:
    """The cross product, in a deterministic order."""
    jobs = []
    for set_name, insts in sets.items():
        for i, inst in enumerate(insts):
            for alg in algorithms:
                p = tuple(sorted((params or {}).get(alg, {}).items()))
                for c in costs:
                    for s in seeds:
                        jobs.append(Job(set_name, i, inst, alg, c, p, s,
                                        time_limit, with_bounds, with_tsp,
                                        tsp_time_limit))
    return jobs


def _executor(workers: int, scheduler: str | None) -> tuple[Executor, Any]:
    if scheduler is None:
        return ProcessPoolExecutor(max_workers=workers), None
    from dask.distributed import Client, LocalCluster

    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        cluster = None
        client = Client(scheduler)
    return client.get_executor(), (client, cluster)


def run(jobs: Iterable[Job], out: str | os.PathLike, *, workers: int = 0,
        scheduler: str | None = None, progress: bool = True
        ) -> list[dict[str, Any]]:
    """Run the jobs not yet in ``out`` and append one row each.

    ``workers`` 0 means the core count; 1 runs in-process (easy
    debugging). ``scheduler`` is a Dask address or ``"local"``.
    Returns the new rows (in completion order).
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    _repair_tail(out)
    _drop_errors(out)
    done = {r.get("key") for r in read_rows(out)}
    todo = [j for j in jobs if j.key not in done]
    workers = workers or os.cpu_count() or 1
    threads = max((int(dict(j.params).get("num_workers", 1)) for j in todo),
                  default=1)
    cores = os.cpu_count() or 1
    if workers * threads > cores and scheduler is None:
        # solver threads × workers never above the cores
        workers = max(1, cores // threads)
    new_rows: list[dict[str, Any]] = []
    bar = _bar(len(todo), progress)
    failures = 0
    with out.open("a", encoding="utf-8") as fh:
        for row in _execute(todo, workers, scheduler):
            _append(fh, row)
            new_rows.append(row)
            if row["status"] in ("failed", "error", "timeout"):
                failures += 1
            if bar is not None:
                bar.update(1)
                bar.set_postfix(failures=failures, refresh=False)
    if bar is not None:
        bar.close()
    return new_rows


def _execute(todo: list[Job], workers: int,
             scheduler: str | None) -> Iterator[dict[str, Any]]:
    if not todo:
        return
    if workers == 1 and scheduler is None:
        for j in todo:
            yield run_job(j)
        return
    groups: dict[tuple[str, int], list[Job]] = {}
    for j in todo:
        groups.setdefault((j.set_name, j.index), []).append(j)
    ex, dask_handles = _executor(workers, scheduler)
    try:
        futures = [ex.submit(run_group, g) for g in groups.values()]
        for f in as_completed(futures):
            yield from f.result()
    finally:
        ex.shutdown(wait=True)
        if dask_handles is not None:
            client, cluster = dask_handles
            client.close()
            if cluster is not None:
                cluster.close()


def _bar(total: int, progress: bool):
    if not progress or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", dynamic_ncols=True)


def job_summary(job: Job) -> dict[str, Any]:
    d = asdict(job)
    d.pop("instance")
    return d
