"""The command line: exit codes and one-line errors (MODEL.md §4)."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from experiments.cli import main
from instances import Instance
from instances.io import write_instance

GOOD = {"name": "tiny", "start": [[0, 0], [1, 0]],
        "target": [[0, 0], [0, 1]], "robot": [0, 0]}


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


BAD_INSTANCES = {
    "malformed": '{"start": [[0,0],[1,0]], "target": ',
    "duplicate": json.dumps({"start": [[0, 0], [0, 0]],
                             "target": [[0, 1], [0, 2]]}),
    "disconnected": json.dumps({"start": [[0, 0], [2, 0]],
                                "target": [[0, 1], [0, 2]]}),
    "counts": json.dumps({"start": [[0, 0], [1, 0], [2, 0]],
                          "target": [[0, 1], [0, 2]]}),
    "robot_off": json.dumps({"start": [[0, 0], [1, 0]],
                             "target": [[0, 1], [0, 2]], "robot": [5, 5]}),
    "float": json.dumps({"start": [[0, 0.5], [1, 0]],
                         "target": [[0, 1], [0, 2]]}),
    "not_object": "[1, 2, 3]",
}


@pytest.mark.parametrize("case", sorted(BAD_INSTANCES))
@pytest.mark.parametrize("cmd", ["verify", "solve", "show", "bound"])
def test_bad_instance_one_line_error(tmp_path, capsys, case, cmd):
    inst = _write(tmp_path, "bad.json", BAD_INSTANCES[case])
    sched = _write(tmp_path, "s.json", json.dumps(
        {"robot": [0, 0], "operations": []}))
    out_path = tmp_path / "out.json"
    argv = {
        "verify": ["verify", inst, sched],
        "solve": ["solve", inst, "-a", "glc", "-o", str(out_path)],
        "show": ["show", inst],
        "bound": ["bound", inst],
    }[cmd]
    code, _out, err = _run(argv, capsys)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("tilemover: error:")
    assert not out_path.exists()  # nothing written half-way


def test_verify_valid_and_invalid(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    ok = _write(tmp_path, "ok.json", json.dumps(
        {"robot": [0, 0], "operations": [["pickup", 1, 0],
                                          ["dropoff", 0, 1]]}))
    code, out, _ = _run(["verify", inst, ok], capsys)
    assert code == 0
    d = json.loads(out)
    assert d["valid"] and d["makespan"] == 2 and d["pickup"] == 1
    assert d["cost"]["makespan"] == 2
    bad = _write(tmp_path, "bad.json", json.dumps(
        {"robot": [0, 0], "operations": [["move", 1, 0],
                                          ["pickup", 0, 0],
                                          ["dropoff", 0, 1]]}))
    code, out, err = _run(["verify", inst, bad], capsys)
    assert code == 1
    d = json.loads(out)
    assert d["valid"] is False and d["index"] == 2
    assert "operation 2" in err


def test_verify_weighted_cost(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    ok = _write(tmp_path, "ok.json", json.dumps(
        {"robot": [0, 0], "operations": [["pickup", 1, 0],
                                          ["dropoff", 0, 1]]}))
    code, out, _ = _run(["verify", inst, ok, "--cost", "pickup=5"], capsys)
    assert code == 0 and json.loads(out)["weighted_cost"] == 10


def test_bad_schedule_file(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    for text in ("{", json.dumps({"robot": [0, 0]}),
                 json.dumps({"robot": [0, 0],
                             "operations": [["jump", 1, 0]]})):
        bad = _write(tmp_path, "b.json", text)
        code, _out, err = _run(["verify", inst, bad], capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1


def test_n1_infeasible(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(
        {"start": [[0, 0]], "target": [[3, 3]]}))
    out = tmp_path / "s.json"
    code, _o, err = _run(["solve", inst, "-a", "glc", "-o", str(out)],
                         capsys)
    assert code == 4 and "infeasible" in err
    assert json.loads(out.read_text())["status"] == "infeasible"


def test_unknown_algorithm_and_cost(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    code, _o, err = _run(["solve", inst, "-a", "nope"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    code, _o, err = _run(["solve", inst, "-a", "glc", "--cost", "x=1"],
                         capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1


def test_show_ascii(tmp_path, capsys):
    p = tmp_path / "i.json"
    write_instance(p, Instance.from_dict(GOOD))
    code, out, _ = _run(["show", str(p)], capsys)
    assert code == 0 and "RS" in out and "T." in out


def test_show_png_and_html(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    sched = _write(tmp_path, "ok.json", json.dumps(
        {"robot": [0, 0], "operations": [["pickup", 1, 0],
                                          ["dropoff", 0, 1]]}))
    png = tmp_path / "a.png"
    assert main(["show", inst, sched, "-o", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    html = tmp_path / "a.html"
    assert main(["show", inst, sched, "-o", str(html)]) == 0
    gif = tmp_path / "a.gif"
    assert main(["show", inst, sched, "-o", str(gif)]) == 0
    assert gif.read_bytes()[:3] == b"GIF"
    text = html.read_text()
    assert "<canvas" in text and '"operations":[["pickup",1,0]' in text


@pytest.mark.skipif(shutil.which("tilemover") is None,
                    reason="console script not installed")
def test_console_script_help():
    r = subprocess.run(["tilemover", "--help"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and "solve" in r.stdout


def test_generate_preset_reproduces_bundled(tmp_path, capsys):
    from instances.generators import bundled_path

    out = tmp_path / "boxy.jsonl"
    assert main(["generate", "--preset", "boxy", "-o", str(out)]) == 0
    assert out.read_text() == bundled_path("boxy").read_text()


def test_generate_family_and_errors(tmp_path, capsys):
    out = tmp_path / "s.jsonl"
    assert main(["generate", "snakey", "--count", "5", "--seed", "3",
                 "--tiles", "8", "12", "--gap", "1", "2", "-o",
                 str(out)]) == 0
    lines = out.read_text().splitlines()
    assert len(lines) == 5
    capsys.readouterr()
    bad = tmp_path / "bad.jsonl"
    for argv in (["generate", "boxy", "--count", "3", "--seed", "1",
                  "--tiles", "1", "-o", str(bad)],
                 ["generate", "nope", "--count", "3", "--seed", "1",
                  "-o", str(bad)],
                 ["generate", "boxy", "--count", "0", "--seed", "1",
                  "-o", str(bad)]):
        code, _o, err = _run(argv, capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1
        assert not bad.exists()


LINE = {"name": "line6", "start": [[x, 0] for x in range(6)],
        "target": [[x, 0] for x in range(-1, 5)], "robot": [0, 0]}


def test_bille_solve_verify_show(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(LINE))
    out = tmp_path / "s.json"
    code, _o, _e = _run(["solve", inst, "-a", "astar", "--robot", "bille",
                         "-o", str(out)], capsys)
    assert code == 0
    d = json.loads(out.read_text())
    assert d["status"] == "optimal" and d["weighted_cost"] == 8
    prims = d["bille"]["primitives"]
    assert prims.count("pickup") == 1
    code, out_text, _e = _run(["verify", inst, str(out), "--robot",
                               "bille"], capsys)
    v = json.loads(out_text)
    assert code == 0 and v["valid"] and v["gait_makespan"] == len(prims)
    # The abstract schedule of the same trips also verifies.
    code, _o, _e = _run(["verify", inst, str(out)], capsys)
    assert code == 0
    # Tamper: drop the first primitive -> invalid at some index.
    d["bille"]["primitives"] = ["pickup", *prims]
    bad = _write(tmp_path, "bad.json", json.dumps(d))
    code, out_text, _err = _run(["verify", inst, bad, "--robot", "bille"],
                               capsys)
    assert code == 1 and json.loads(out_text)["index"] == 0
    png = tmp_path / "p.png"
    assert main(["show", inst, str(out), "--robot", "bille", "-o",
                 str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_bille_converted_or_failed_with_reason(tmp_path, capsys):
    inst = _write(tmp_path, "i.json", json.dumps(GOOD))
    out = tmp_path / "s.json"
    code, _o, _e = _run(["solve", inst, "-a", "glc", "--robot", "bille",
                         "--param", "gait_aware=false", "-o", str(out)],
                        capsys)
    # With n = 2 both feet stand on the two tiles: a front pickup needs
    # tiles at p − h and p − 2h, so no trip is possible.
    d = json.loads(out.read_text())
    assert code == 3 and d["meta"]["reason"] == "gait_infeasible"
    assert d["operations"] == [] and d["meta"]["rule"]


def test_demo_runs_and_verifies(capsys):
    code, out, _err = _run(["demo"], capsys)
    assert code == 0
    rows = {ln.split()[0]: ln.split() for ln in out.splitlines()
            if ln.split() and ln.split()[0] in ("ch2c", "glc", "mwpm")}
    assert set(rows) == {"ch2c", "glc", "mwpm"}
    for name in ("ch2c", "glc"):
        assert rows[name][1] == "feasible" and rows[name][2] == "yes"
    lb = float(out.split("best proven lower bound (unit cost):")[1].split()[0])
    assert all(float(r[3]) >= lb for r in rows.values() if r[2] == "yes")


@pytest.mark.parametrize("alg", ["ch2c", "glc", "mwpm", "rrt", "astar",
                                 "lns", "cpsat", "ilp"])
def test_solve_stdout_is_clean_json(tmp_path, capfd, alg):
    """Without -o the schedule JSON is the whole of stdout, at the file
    descriptor level (HiGHS prints a banner from C even with msg off)."""
    inst = tmp_path / "i.json"
    inst.write_text(json.dumps({"name": "sq", "start": [[0, 0], [1, 0]],
                                "target": [[0, 1], [1, 1]],
                                "robot": [0, 0]}))
    capfd.readouterr()
    code = main(["solve", str(inst), "--algorithm", alg, "--time-limit",
                 "5"])
    out, _err = capfd.readouterr()
    d = json.loads(out)
    assert d["algorithm"] == alg
    if alg == "mwpm":  # incomplete: it may fail, and says so
        assert (code, d["status"]) in ((0, "feasible"), (3, "failed"))
    else:
        assert code == 0 and d["status"] in ("optimal", "feasible")


ELL = {"name": "ell", "start": [[0, 0], [1, 0], [2, 0], [2, 1]],
       "target": [[-1, 0], [0, 0], [1, 0], [2, 0]], "robot": [0, 0]}


def test_bille_assist_and_reach_flags(tmp_path, capsys):
    """The L-corner leaf: front reach lifts it only with an assist; the
    flags reach solve, verify and show, and --no-assist forbids it."""
    inst = _write(tmp_path, "ell.json", json.dumps(ELL))
    out = tmp_path / "s.json"
    code, _o, _e = _run(["solve", inst, "-a", "astar", "--robot", "bille",
                         "--reach", "front", "--assist-cost", "4", "-o",
                         str(out)], capsys)
    assert code == 0
    d = json.loads(out.read_text())
    helped = [p for p in d["bille"]["primitives"] if isinstance(p, list)
              and p[0].startswith("assisted")]
    assert helped and all(len(p) == 2 and len(p[1]) == 2 for p in helped)
    assert d["meta"]["gait"]["assists"] == len(helped)
    assert d["weighted_cost"] == d["meta"]["gait"]["gait_makespan"]
    code, text, _e = _run(["verify", inst, str(out), "--robot", "bille",
                           "--reach", "front", "--assist-cost", "4"], capsys)
    v = json.loads(text)
    assert code == 0 and v["assists"] == len(helped)
    assert v["gait_makespan"] == d["weighted_cost"]
    code, text, err = _run(["verify", inst, str(out), "--robot", "bille",
                            "--no-assist"], capsys)
    assert code == 1 and "--no-assist" in err
    assert json.loads(text)["index"] == d["bille"]["primitives"].index(
        helped[0])
    code, text, _e = _run(["show", inst, str(out), "--robot", "bille",
                           "--reach", "front"], capsys)
    assert code == 0 and f"{len(helped)} assisted" in text
    assert "assisted_pickup at [2, 1]" in text and "A" in text
    # default reach = sides: no assist needed, and none with --no-assist
    for extra in ([], ["--no-assist"]):
        code, _o, _e = _run(["solve", inst, "-a", "astar", "--robot",
                             "bille", "-o", str(out), *extra], capsys)
        d = json.loads(out.read_text())
        assert code == 0 and d["meta"]["gait"]["assists"] == 0
        assert not any(isinstance(p, list) and p[0].startswith("assisted")
                       for p in d["bille"]["primitives"])
    # strict reading: infeasible (exit 4)
    code, _o, _e = _run(["solve", inst, "-a", "astar", "--robot", "bille",
                         "--reach", "front", "--no-assist", "-o", str(out)],
                        capsys)
    assert code == 4
    for bad in (["--assist-cost", "-1"], ["--assist-cost", "x"],
                ["--reach", "left"]):
        with pytest.raises(SystemExit) as e:
            main(["solve", inst, "-a", "astar", "--robot", "bille", *bad])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "error" in err
