"""solvers.certify: the certified bound (closed-form bounds raised by exact
A*) never exceeds the brute-force optimum, equals it when the search
finishes, names its source, and ``tilemover bound`` reports it."""

from __future__ import annotations

import json
import random

import pytest

from experiments.cli import main
from instances import CostModel, Instance
from lower_bounds import best_lower_bound
from solvers.bfs import bfs_optimum
from solvers.certify import certified_bound
from tests.shapes import random_instance

KINDS = ("separated", "bisectors", "overlap")


@pytest.mark.parametrize("cost", [None, CostModel.expensive_pickup(3)],
                         ids=["unit", "pickup=3"])
def test_certified_bound_below_optimum_and_exact_when_proven(cost):
    rng = random.Random(41)
    proven = 0
    for k in range(16):
        inst = random_instance(rng.randint(2, 5), rng, KINDS[k % 3])
        opt = bfs_optimum(inst, cost=cost, max_states=2_000_000)
        assert opt is not None
        # A starved search (0.6 s) and a full one (10 s).
        for limit in (0.6, 10.0):
            cb = certified_bound(inst, cost, time_limit=limit)
            assert cb.value <= opt + 1e-9, (inst.to_dict(), cb)
            assert cb.value >= best_lower_bound(inst, cost=cost) - 1e-9
            assert cb.bounds[cb.source] == cb.value
            if cb.search and cb.search["status"] == "optimal":
                assert cb.value == pytest.approx(opt)
                proven += 1
    assert proven >= 12


def test_no_search_without_time_or_above_size_limit():
    rng = random.Random(3)
    inst = random_instance(5, rng, "separated")
    assert certified_bound(inst, time_limit=0).search is None
    assert certified_bound(inst, time_limit=10,
                           search_max_tiles=4).search is None
    same = Instance(start={(0, 0), (1, 0)}, target={(0, 0), (1, 0)})
    cb = certified_bound(same, time_limit=5)
    assert cb.value == 0 and cb.search is None


def test_cli_bound_reports_source_and_search(tmp_path, capsys):
    inst = Instance(start={(0, 0), (1, 0), (2, 0)},
                    target={(0, 4), (1, 4), (2, 4)})
    path = tmp_path / "i.json"
    path.write_text(json.dumps(inst.to_dict()))
    assert main(["bound", str(path), "--time-limit", "10",
                 "--tsp-time-limit", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    opt = bfs_optimum(inst)
    assert out["lower_bound"] == pytest.approx(opt)
    assert out["search"]["status"] == "optimal"
    assert out["bounds"][out["source"]] == out["lower_bound"]
    assert main(["bound", str(path), "--time-limit", "0",
                 "--tsp-time-limit", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "search" not in out and "astar" not in out["bounds"]
    assert out["lower_bound"] <= opt
