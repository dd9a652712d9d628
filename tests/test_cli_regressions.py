"""Regressions for command-line bugs found by ``benchmarks/fuzz_cli.py``.

Each test names the input that used to fail and the symptom. Every error
must be one line on stderr with the MODEL.md §4 exit code, no traceback,
and no output file created or clobbered.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from experiments import cli
from experiments.cli import main

GOOD = {"name": "tiny", "start": [[0, 0], [1, 0]],
        "target": [[0, 0], [0, 1]], "robot": [0, 0]}
OK_OPS = [["pickup", 1, 0], ["dropoff", 0, 1]]


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(err: str) -> bool:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return (len(lines) == 1 and lines[0].startswith("tilemover")
            and "Traceback" not in err)


# ---------------------------------------------------------------- JSON
@pytest.mark.parametrize("cmd", ["solve", "verify", "bound", "show"])
def test_deeply_nested_instance_is_bad_input(tmp_path, capsys, cmd):
    """``[[[[...`` (100,000 deep) raised RecursionError: traceback,
    exit 1."""
    inst = _write(tmp_path, "deep.json", "[" * 100_000)
    sched = _write(tmp_path, "s.json", json.dumps(
        {"robot": [0, 0], "operations": OK_OPS}))
    argv = {"solve": ["solve", inst, "-a", "glc"],
            "verify": ["verify", inst, sched],
            "bound": ["bound", inst], "show": ["show", inst]}[cmd]
    code, _o, err = _run(argv, capsys)
    assert code == 2 and _one_line(err) and "nested" in err


def test_deeply_nested_schedule_is_bad_input(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    sched = _write(tmp_path, "deep.json", '{"operations": ' + "[" * 100_000)
    code, _o, err = _run(["verify", inst, sched], capsys)
    assert code == 2 and _one_line(err)


# ---------------------------------------------------------------- options
@pytest.mark.parametrize("limit", ["-1", "nan", "-inf", "x"])
def test_bad_time_limit_rejected_before_solving(tmp_path, capsys, limit):
    """``--time-limit -1`` ran and exited 3 (timeout), ``nan`` ran with no
    limit; both clobbered the output file."""
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    out = tmp_path / "out.json"
    out.write_text("precious\n")
    code, _o, err = _run(["solve", inst, "-a", "glc", "--time-limit", limit,
                          "-o", str(out)], capsys)
    assert code == 2 and _one_line(err) and "--time-limit" in err
    assert out.read_text() == "precious\n"


def test_infinite_time_limit_means_none(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    out = tmp_path / "out.json"
    code, _o, _e = _run(["solve", inst, "-a", "glc", "--time-limit", "inf",
                         "-o", str(out)], capsys)
    d = json.loads(out.read_text())
    assert code == 0 and d["status"] in ("optimal", "feasible")
    assert "time_limit" not in d["params"]


@pytest.mark.parametrize("argv", [
    ["solve", "{inst}"],                            # missing --algorithm
    ["solve", "{inst}", "-a", "glc", "--robot", "x"],
    ["verify", "{inst}"],                           # missing SCHEDULE
    ["bound", "{inst}", "--tsp-time-limit", "-2"],
    ["nope"],
])
def test_argparse_errors_are_one_line(tmp_path, capsys, argv):
    """argparse printed its multi-line usage block before the error."""
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    code, _o, err = _run([a.format(inst=inst) for a in argv], capsys)
    assert code == 2 and _one_line(err)


def test_help_still_prints_usage(capsys):
    code, out, _e = _run(["solve", "--help"], capsys)
    assert code == 0 and "usage:" in out and "--time-limit" in out


def test_unknown_param_is_bad_input(tmp_path, capsys):
    """An unknown ``--param`` was only caught as a TypeError from inside
    the algorithm call (any internal TypeError looked the same)."""
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    out = tmp_path / "out.json"
    code, _o, err = _run(["solve", inst, "-a", "glc", "--param", "zzz=1",
                          "-o", str(out)], capsys)
    assert code == 2 and _one_line(err) and "zzz" in err
    assert not out.exists()


# ---------------------------------------------------------------- output
@pytest.mark.parametrize("where", ["dir", "under_file", "proc"])
def test_unusable_output_path(tmp_path, capsys, where):
    """``-o DIR``, ``-o FILE/x.json`` and ``-o /proc/x/y.json`` gave an
    OSError traceback with exit 1 (after solving)."""
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    afile = tmp_path / "afile"
    afile.write_text("x")
    adir = tmp_path / "adir"
    adir.mkdir()
    out = {"dir": adir, "under_file": afile / "o.json",
           "proc": "/proc/nonexistent/o.json"}[where]
    code, _o, err = _run(["solve", inst, "-a", "glc", "-o", str(out)],
                         capsys)
    assert code == 2 and _one_line(err)
    assert afile.read_text() == "x" and not list(adir.iterdir())
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "adir", "afile", "i.json"]


def test_missing_output_directory_is_created(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    out = tmp_path / "a" / "b" / "s.json"
    code, _o, _e = _run(["solve", inst, "-a", "glc", "-o", str(out)],
                        capsys)
    assert code == 0 and json.loads(out.read_text())["operations"]


# ---------------------------------------------------------------- crashes
def test_algorithm_crash_is_failed_not_traceback(tmp_path, capsys,
                                                 monkeypatch):
    """An exception inside an algorithm escaped as a traceback (or, for a
    TypeError, was misreported as a bad parameter with exit 2)."""
    from solvers import registry

    def boom(instance, *, cost, time_limit=None, seed=0):
        raise TypeError("planner bug")

    spec = registry.ALGORITHMS["glc"]
    monkeypatch.setattr(type(spec), "load", lambda self: boom)
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    out = tmp_path / "s.json"
    code, _o, err = _run(["solve", inst, "-a", "glc", "-o", str(out)],
                         capsys)
    d = json.loads(out.read_text())
    assert code == 3 and d["status"] == "failed" and d["operations"] == []
    assert "planner bug" in d["meta"]["reason"] and "Traceback" not in err


def test_internal_error_elsewhere_is_one_line(tmp_path, capsys,
                                              monkeypatch):
    def boom(a):
        raise RuntimeError("bound bug")

    monkeypatch.setattr(cli, "cmd_bound", boom)
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    code, _o, err = _run(["bound", inst], capsys)
    assert code == cli.EXIT_INTERNAL and _one_line(err)
    assert "bound bug" in err


# ---------------------------------------------------------------- Bill-E
@pytest.mark.parametrize("alg", ["glc", "astar"])
def test_bille_start_equals_target(tmp_path, capsys, alg):
    """S = T with ``--robot bille``: AttributeError inside solve_bille
    ('NoneType' object has no attribute 'back'), status failed, exit 3."""
    inst = _write(tmp_path, "i.json", json.dumps(
        {"start": [[4, 4], [5, 4]], "target": [[5, 4], [4, 4]]}))
    out = tmp_path / "s.json"
    code, _o, _e = _run(["solve", inst, "-a", alg, "--robot", "bille",
                         "-o", str(out)], capsys)
    d = json.loads(out.read_text())
    assert code == 0 and d["status"] == "optimal"
    assert d["bille"] == {"back": [4, 4], "front": [5, 4],
                          "primitives": []}
    code, _o, _e = _run(["verify", inst, str(out), "--robot", "bille"],
                        capsys)
    assert code == 0


@pytest.mark.parametrize("alg", ["glc", "astar"])
def test_bille_n1(tmp_path, capsys, alg):
    """n = 1: S = T crashed (exit 3); S ≠ T with glc said failed (exit 3)
    instead of infeasible (exit 4); verify of either said 'no bille
    block' (exit 2)."""
    same = _write(tmp_path, "same.json", json.dumps(
        {"start": [[4, 4]], "target": [[4, 4]]}))
    diff = _write(tmp_path, "diff.json", json.dumps(
        {"start": [[4, 4]], "target": [[4, 5]]}))
    out = tmp_path / "s.json"
    code, _o, _e = _run(["solve", same, "-a", alg, "--robot", "bille",
                         "-o", str(out)], capsys)
    assert code == 0 and json.loads(out.read_text())["status"] == "optimal"
    assert _run(["verify", same, str(out), "--robot", "bille"],
                capsys)[0] == 0
    code, _o, _e = _run(["solve", diff, "-a", alg, "--robot", "bille",
                         "-o", str(out)], capsys)
    d = json.loads(out.read_text())
    assert code == 4 and d["status"] == "infeasible"
    code, out_text, err = _run(["verify", diff, str(out), "--robot",
                                "bille"], capsys)
    assert code == 1 and json.loads(out_text)["valid"] is False
    assert _one_line(err)


# ---------------------------------------------------------------- console
def test_subprocess_one_line_errors(tmp_path):
    """The same checks through a real process (what a checker runs)."""
    inst = _write(tmp_path, "deep.json", "[" * 100_000)
    out = tmp_path / "o.json"
    r = subprocess.run([sys.executable, "-m", "experiments.cli", "solve",
                        inst, "-a", "glc", "--time-limit", "-1", "-o",
                        str(out)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and _one_line(r.stderr) and not out.exists()
    r = subprocess.run([sys.executable, "-m", "experiments.cli", "solve",
                        inst, "-a", "glc", "-o", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and _one_line(r.stderr) and not out.exists()


def test_show_refuses_huge_ascii_map(tmp_path, capsys):
    """``show`` of S and T 10**6 apart tried to print a 10**6 × 10**6
    map (hang, memory)."""
    inst = _write(tmp_path, "i.json", json.dumps(
        {"start": [[0, 0], [1, 0]],
         "target": [[10**6, 10**6], [10**6 + 1, 10**6]]}))
    code, out, err = _run(["show", inst], capsys)
    assert code == 2 and _one_line(err) and "-o" in err and not out


def test_utf8_bom_is_accepted(tmp_path, capsys):
    """A UTF-8 file with a byte-order mark was 'malformed JSON'."""
    p = tmp_path / "bom.json"
    p.write_bytes(b"\xef\xbb\xbf" + json.dumps(GOOD).encode())
    code, out, _e = _run(["show", str(p)], capsys)
    assert code == 0 and "tiny" in out


def _strict(text: str):
    def bad(c):
        raise ValueError(f"non-standard JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def test_non_finite_numbers_written_as_null(tmp_path, capsys,
                                            monkeypatch):
    """``ilp --cost lambda=0.5`` on a 3-tile line wrote ``"bound":
    -Infinity`` in meta: not JSON (RFC 8259), strict readers fail."""
    from instances.result import Result, Status
    from instances.schedule import Schedule
    from solvers import registry

    def fake(instance, *, cost, time_limit=None, seed=0):
        return Result("glc", instance.name, Status.FEASIBLE,
                      Schedule(instance.robot, tuple(map(tuple, OK_OPS))),
                      lower_bound=float("nan"),
                      meta={"bound": float("-inf"), "gap": [float("inf")]})

    spec = registry.ALGORITHMS["glc"]
    monkeypatch.setattr(type(spec), "load", lambda self: fake)
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    out = tmp_path / "s.json"
    code, _o, _e = _run(["solve", inst, "-a", "glc", "-o", str(out)],
                        capsys)
    d = _strict(out.read_text())
    assert code == 0 and d["meta"]["bound"] is None
    assert d["meta"]["gap"] == [None] and d["lower_bound"] is None
    assert d["operations"] == OK_OPS


def test_ascii_map_instance(tmp_path, capsys):
    """MODEL.md §3's ASCII maps were not read by any subcommand (only
    JSON: 'malformed JSON')."""
    p = _write(tmp_path, "m.txt", "T..\nT..\nRSS\n")
    out = tmp_path / "s.json"
    code, _o, _e = _run(["solve", p, "-a", "glc", "-o", str(out)], capsys)
    assert code == 0 and json.loads(out.read_text())["robot"] == [0, 0]
    assert _run(["verify", p, str(out)], capsys)[0] == 0
    bad = _write(tmp_path, "bad.txt", "RS.\n..T\n")  # T disconnected
    code, _o, err = _run(["show", bad], capsys)
    assert code == 2 and _one_line(err)
