"""Best-known schedules: the shipped files verify through the CLI, and
updates only ever keep the cheaper verified schedule."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments import best_known as bk
from experiments.cli import main
from instances.generators import load_bundled
from instances.verify import verify

SHIPPED = Path(__file__).resolve().parents[1] / "docs" / "best_known"


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("set_name", bk.SETS)
def test_shipped_entries_verify_through_cli(set_name, tmp_path, capsys):
    entries = bk.read_entries(bk.set_path(SHIPPED, set_name))
    assert entries, f"no shipped best-known file for {set_name}"
    # the first, the last and the one with the most tiles
    picks = {min(entries), max(entries),
             max(entries, key=lambda i: entries[i]["n"])}
    for i in sorted(picks):
        e = entries[i]
        code, out, err = _run(["best-known", "extract", "--set", set_name,
                               "--index", str(i), "--dir", str(SHIPPED),
                               "-o", str(tmp_path)], capsys)
        assert code == 0, err
        ip, sp = out.split()
        code, out, err = _run(["verify", ip, sp], capsys)
        assert code == 0, err
        d = json.loads(out)
        assert d["valid"]
        assert d["cost"]["makespan"] == e["best_known"]["cost"]
        b = e["best_known"]
        # the table's claims hold: bound ≤ cost, ratio = cost ÷ bound
        if b["bound"] is not None:
            assert b["bound"] == max(b["bounds"].values())
            assert b["bound"] <= b["cost"]
            assert b["ratio"] == pytest.approx(b["cost"] / b["bound"])
        if b["paper_best"] is not None:
            assert b["paper_best"] == min(b["paper"].values())


def test_update_keeps_the_cheaper_schedule(tmp_path):
    # index 5 of snakey: n = 23, GLC and CH2C take milliseconds there
    inst = load_bundled("snakey")[5]
    assert inst.n < 30
    kw = {"indices": [5], "directory": tmp_path, "bound_time": 0.2,
          "progress": False}
    assert bk.update(["snakey"], algorithm="glc", **kw) == 1
    first = bk.read_entries(bk.set_path(tmp_path, "snakey"))[5]
    assert bk.update(["snakey"], algorithm="glc", **kw) == 0  # resumed
    assert bk.update(["snakey"], algorithm="ch2c", **kw) == 1
    e = bk.read_entries(bk.set_path(tmp_path, "snakey"))[5]
    b = e["best_known"]
    costs = {r["algorithm"]: r["cost"] for r in b["runs"]}
    assert set(costs) == {"glc", "ch2c"}
    assert b["cost"] == min(costs.values()) <= first["best_known"]["cost"]
    winner = min(costs, key=lambda a: (costs[a], a != "glc"))  # ties: old
    assert b["found_by"]["algorithm"] == e["algorithm"] == winner
    assert b["paper"]["glc"] == costs["glc"]
    v = verify(inst, bk.entry_schedule(e))
    assert v.ok and v.cost == b["cost"]
    # the summary and the table read the same entry
    (row,) = bk.summary(tmp_path, ["snakey"])
    assert row["count"] == 1
    assert row["ratio"] == row["ratio_max"] == pytest.approx(
        b["cost"] / b["bound"])
    assert row["vs_paper"] == pytest.approx(b["cost"] / b["paper_best"])
    text = bk.table_markdown(tmp_path, ["snakey"])
    assert f"| snakey | 5 | {e['instance']} | {e['n']} | {b['cost']:g} |" \
        in text


def test_extract_unknown_entry_is_a_one_line_error(tmp_path, capsys):
    code, _, err = _run(["best-known", "extract", "--set", "boxy",
                         "--index", "100000", "--dir", str(SHIPPED), "-o",
                         str(tmp_path)], capsys)
    assert code == 2 and err.count("\n") == 1
    code, _, err = _run(["best-known", "extract", "--set", "nosuch",
                         "--index", "0", "-o", str(tmp_path)], capsys)
    assert code == 2 and "unknown bundled set" in err
