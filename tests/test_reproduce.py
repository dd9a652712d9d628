"""The reproduction's portfolio section on real runner rows."""

from experiments.reproduce import (
    PAPER_ALGORITHMS,
    _portfolio_lines,
    portfolio_study,
)
from experiments.runner import make_jobs, read_rows, run
from instances.generators import load_bundled


def test_portfolio_section_compares_with_the_cheapest_paper_algorithm(
        tmp_path):
    insts = {"boxy": load_bundled("boxy")[:2]}
    run(make_jobs(insts, PAPER_ALGORITHMS), tmp_path / "r.jsonl",
        workers=1, progress=False)
    run(make_jobs(insts, ("portfolio",), time_limit=1.0),
        tmp_path / "p.jsonl", workers=1, progress=False)
    rows, prow = read_rows(tmp_path / "r.jsonl"), read_rows(
        tmp_path / "p.jsonl")
    assert all(r["verified"] for r in prow)
    out = portfolio_study(rows, prow, tmp_path / "portfolio.png")
    d = out["per_set"]["boxy"]
    best = {}
    for r in rows:
        if r["cost"] is not None:
            best[r["index"]] = min(best.get(r["index"], 1e18), r["cost"])
    want = sorted(r["cost"] / best[r["index"]] for r in prow)
    assert sorted(d["vs_paper"]) == want
    assert max(want) <= 1.0 + 1e-9   # never costlier than the paper's best
    assert len(d["vs_bound"]) == 2 and min(d["vs_bound"]) >= 1.0
    assert out["time_limit"] == [1.0]
    assert (tmp_path / "portfolio.png").stat().st_size > 0
    text = "\n".join(_portfolio_lines(out))
    assert "| boxy | 2 |" in text and "2/2" in text


def test_skip_names_are_checked_before_any_run(tmp_path):
    import pytest

    from experiments.reproduce import SKIPPABLE, _skipped, reproduce

    with pytest.raises(ValueError, match="cannot skip"):
        reproduce(tmp_path / "out", skip=["main"])
    assert not (tmp_path / "out").exists()   # nothing written half-way
    assert set(SKIPPABLE) == {"obstacles", "bille"}
    assert "--skip bille" in "\n".join(_skipped("Bill-E", "bille"))
