"""Obstacle instances: the solvability check, ``generate --obstacles``
and the obstacle study."""

from __future__ import annotations

from experiments.cli import main
from experiments.study_obstacles import check_solvable
from instances import Instance, verify
from instances.io import read_instances
from solvers import solve

WALLED = Instance(start={(0, 0), (1, 0)}, target={(0, 3), (1, 3)},
                  obstacles={(x, 2) for x in range(-4, 6)}
                  | {(x, 1) for x in (-4, 5)}
                  | {(x, 0) for x in (-4, 5)}
                  | {(x, -1) for x in range(-4, 6)}, name="walled")


def test_check_solvable_and_infeasible():
    verdict, how = check_solvable(WALLED)
    assert verdict == "infeasible", how
    open_ = Instance(start={(0, 0), (1, 0)}, target={(0, 2), (1, 2)},
                     obstacles={(3, 1), (-2, 1)})
    assert check_solvable(open_) == ("solvable", "glc")


def _gen(out, *extra):
    return main(["generate", "snakey", "--count", "3", "--seed", "5",
                 "--tiles", "6", "14", "-o", str(out), *extra])


def test_generate_obstacles_cli(tmp_path, capsys):
    a = tmp_path / "a.jsonl"
    assert _gen(a, "--obstacles", "0.15") == 0
    insts = read_instances(a)
    assert len(insts) == 3
    for inst in insts:
        assert inst.obstacles and not inst.obstacles & (inst.start
                                                       | inst.target)
        assert inst.meta["feasible"] is True
        res = solve(inst, inst.meta["feasibility"])
        assert res.schedule is not None
        assert verify(inst, res.schedule).ok
    bad = tmp_path / "bad.jsonl"
    capsys.readouterr()
    assert _gen(bad, "--obstacles", "1") == 2 and not bad.exists()
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def _row(s, i, alg, cost, status=None, reason=None):
    return {"set": s, "index": i, "algorithm": alg, "cost": cost,
            "status": status or ("feasible" if cost else "failed"),
            "meta": {"reason": reason} if reason else {}}


def test_summary_counts_failures_honestly():
    from experiments.study_obstacles import summarise, summary_lines

    rows = [_row("obst0.1", 0, "glc", 20), _row("obst0.1", 0, "lns", 10),
            _row("obst0.1", 0, "ch2c", None,
                 reason="ch2c does not support obstacles"),
            _row("obst0.1", 1, "glc", None, "infeasible"),
            _row("obst0.1", 1, "ch2c", None, reason="no"),
            _row("obst0.1", 2, "glc", None, "timeout")]
    small = [_row("obst0.1", 0, "astar", 8, "optimal"),
             _row("obst0.1", 0, "glc", 12)]
    e = summarise(rows, small)["densities"][0.1]
    assert (e["instances"], e["solvable"], e["infeasible"],
            e["unknown"]) == (3, 1, 1, 1)
    ch2c = e["algorithms"]["ch2c"]
    assert (ch2c["runs"], ch2c["solved"]) == (1, 0)
    assert ch2c["reasons"] == {"ch2c does not support obstacles": 1}
    assert e["algorithms"]["glc"]["vs_best"] == 2.0
    assert e["small"]["vs_opt"]["glc"] == {"solved": 1, "of": 1,
                                           "mean": 1.5}
    text = "\n".join(summary_lines({"densities": {0.1: e}}))
    assert "| 0.1 | 3 | 1 | 1 | 1 | 1/1 | 0/0 | 0/0 | 0/1 | 1/1 |" in text
    assert "CH2C: ch2c does not support obstacles × 1" in text
