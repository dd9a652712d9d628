"""The experiment runner: resumable, verified, same rows in every backend."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from experiments.runner import make_jobs, read_rows, run, run_job
from instances import Instance, Result, Schedule, Status
from instances.generators import generate
from instances.io import write_instances
from solvers import registry

STABLE = ("key", "set", "index", "instance", "algorithm", "cost_model",
          "status", "verified", "counters", "cost", "lower_bound",
          "best_lower_bound")


def _stable(rows):
    return sorted(tuple(json.dumps(r.get(k), sort_keys=True)
                         for k in STABLE) for r in rows)


@pytest.fixture(scope="module")
def small_sets():
    return {"boxy": generate("boxy", 6, 5, tiles=(6, 14)),
            "overlapping": generate("overlapping", 6, 6, tiles=(6, 14))}


def test_resume_after_partial_run(tmp_path, small_sets):
    # Bounds off: resuming is the subject (the dask test keeps them on).
    jobs = make_jobs(small_sets, ["glc", "mwpm"], costs=["unit",
                                                        "pickup=3"],
                     with_bounds=False)
    full = tmp_path / "full.jsonl"
    run(jobs, full, workers=1, progress=False)
    part = tmp_path / "part.jsonl"
    run(jobs[:7], part, workers=1, progress=False)
    # A torn line, as a kill in the middle of a write would leave.
    with part.open("a") as fh:
        fh.write('{"key": "torn", "status": "feas')
    new = run(jobs, part, workers=1, progress=False)
    assert len(new) == len(jobs) - 7
    rows = read_rows(part)
    keys = [r["key"] for r in rows]
    assert len(keys) == len(set(keys)) == len(jobs)
    assert _stable(rows) == _stable(read_rows(full))
    # Rerunning a finished grid adds nothing.
    assert run(jobs, part, workers=1, progress=False) == []


def test_killed_process_then_resume(tmp_path, small_sets):
    sets = tmp_path / "set.jsonl"
    write_instances(sets, small_sets["boxy"] + small_sets["overlapping"])
    out = tmp_path / "killed.jsonl"
    cmd = [sys.executable, "-m", "experiments.cli", "run", "--sets",
           str(sets), "--algorithms", "glc", "mwpm", "ch2c", "--cost",
           "unit", "--workers", "1", "--no-progress", "--no-bounds",
           "-o", str(out)]
    proc = subprocess.Popen(cmd, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 60
    while time.time() < deadline:
        if out.exists() and len(out.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = read_rows(out)
    assert 0 < len(before) < 36
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL, timeout=300)
    rows = read_rows(out)
    keys = [r["key"] for r in rows]
    assert len(keys) == len(set(keys)) == 36
    ref = tmp_path / "ref.jsonl"
    subprocess.run([*cmd[:-1], str(ref)], check=True,
                   stderr=subprocess.DEVNULL, timeout=300)
    assert _stable(rows) == _stable(read_rows(ref))


def test_process_pool_and_dask_agree(tmp_path, small_sets):
    # Two instances whose bounds are quick (flow_lp takes 3-11 s on the
    # others, whose regions are near its 400-cell limit).
    jobs = make_jobs({"boxy": [small_sets["boxy"][i] for i in (2, 5)]},
                     ["glc", "ch2c"])
    a = tmp_path / "pool.jsonl"
    b = tmp_path / "dask.jsonl"
    run(jobs, a, workers=2, progress=False)
    run(jobs, b, workers=2, scheduler="local", progress=False)
    assert _stable(read_rows(a)) == _stable(read_rows(b))
    assert len(read_rows(a)) == len(jobs)


def _bad_algorithm(instance, **_kw):
    # Claims success with a schedule that does nothing.
    return Result("bad", instance.name, Status.FEASIBLE,
                  Schedule(instance.robot, ()))


def test_never_writes_unverified_rows(tmp_path, monkeypatch):
    inst = Instance.from_dict({"name": "t", "start": [[0, 0], [1, 0]],
                               "target": [[0, 0], [0, 1]]})
    monkeypatch.setitem(registry.ALGORITHMS, "bad", registry.AlgorithmSpec(
        "bad", "test_runner:_bad_algorithm", "heuristic", "none"))
    jobs = make_jobs({"t": [inst]}, ["bad"])
    rows = run(jobs, tmp_path / "r.jsonl", workers=1, progress=False)
    assert rows[0]["status"] == "failed"
    assert rows[0]["verified"] is False and rows[0]["counters"] is None
    # Even if solve() itself were bypassed, the runner re-verifies.
    monkeypatch.setattr(registry, "solve", lambda inst, *a, **k:
                        _bad_algorithm(inst))
    row = run_job(jobs[0])
    assert row["status"] == "error" and row["counters"] is None


def _crashing_algorithm(instance, **_kw):
    raise RuntimeError("boom")


def test_crashed_rows_are_retried_on_resume(tmp_path, monkeypatch):
    inst = Instance.from_dict({"name": "t", "start": [[0, 0], [1, 0]],
                               "target": [[0, 0], [0, 1]]})
    spec = registry.AlgorithmSpec("flaky", "test_runner:_crashing_algorithm",
                                  "heuristic", "none")
    monkeypatch.setitem(registry.ALGORITHMS, "flaky", spec)
    jobs = make_jobs({"t": [inst]}, ["flaky", "glc"])
    out = tmp_path / "r.jsonl"
    rows = run(jobs, out, workers=1, progress=False)
    assert sorted(r["status"] for r in rows) == ["error", "feasible"]
    # The bug is fixed: the crashed run is retried, the good one kept.
    monkeypatch.setitem(registry.ALGORITHMS, "flaky", registry.AlgorithmSpec(
        "flaky", "heuristics.glc:glc", "heuristic", "none"))
    new = run(jobs, out, workers=1, progress=False)
    assert [r["algorithm"] for r in new] == ["flaky"]
    final = read_rows(out)
    assert len(final) == 2 and {r["status"] for r in final} == {"feasible"}


def _strict_loads(line):
    def no_constant(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(line, parse_constant=no_constant)


def test_rows_are_strict_json(tmp_path):
    """An infeasible instance (n = 1, S ≠ T) has best_lower_bound = inf;
    the row must still be RFC 8259 JSON (null, not Infinity)."""
    inf_inst = Instance(start={(0, 0)}, target={(3, 0)}, name="one")
    ok_inst = Instance(start={(0, 0), (1, 0)}, target={(0, 2), (1, 2)},
                       name="two")
    jobs = make_jobs({"x": [inf_inst, ok_inst]}, ["glc"])
    out = tmp_path / "rows.jsonl"
    new = run(jobs, out, workers=1, progress=False)
    lines = out.read_text().splitlines()
    assert len(lines) == 2
    rows = [_strict_loads(ln) for ln in lines]
    by = {r["instance"]: r for r in rows}
    assert by["one"]["status"] == "infeasible"
    assert by["one"]["best_lower_bound"] is None
    assert by["two"]["best_lower_bound"] > 0
    assert _stable(new) == _stable(rows)
    with pytest.raises(ValueError):
        _strict_loads('{"a": Infinity}')


def test_read_rows_reads_gzip_and_stops_at_a_torn_end(tmp_path):
    """``.jsonl.gz`` rows read as plain ones; a cut-off archive keeps the
    rows before the cut (and the torn line is dropped)."""
    import gzip
    import json

    rows = [{"i": i, "cost": 10 + i} for i in range(300)]
    text = "".join(json.dumps(r) + "\n" for r in rows)
    plain, gz = tmp_path / "r.jsonl", tmp_path / "r.jsonl.gz"
    plain.write_text(text)
    gz.write_bytes(gzip.compress(text.encode()))
    assert read_rows(plain) == rows == read_rows(gz)
    data = gz.read_bytes()
    cut = tmp_path / "cut.jsonl.gz"
    cut.write_bytes(data[: len(data) // 2])
    part = read_rows(cut)
    assert 0 < len(part) < len(rows) and part == rows[: len(part)]
