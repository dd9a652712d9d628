"""The self-contained HTML player, checked in headless Chromium."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile

import pytest

from experiments.animate import write_html
from instances import CostModel, Instance, Schedule

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None,
                                reason="Debian chromium not installed")


def _dom(url: str) -> str:
    with tempfile.TemporaryDirectory() as profile:
        r = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
             "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}",
             "--virtual-time-budget=10000", "--dump-dom", url],
            capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-500:]
    return r.stdout


def _body(dom: str) -> dict[str, str]:
    m = re.search(r"<body([^>]*)>", dom)
    assert m
    return dict(re.findall(r'data-(\w+)="([^"]*)"', m.group(1)))


@pytest.fixture()
def page(tmp_path):
    inst = Instance.from_dict({"name": "line", "start": [[0, 0], [1, 0],
                               [2, 0]], "target": [[0, 0], [0, 1], [0, 2]],
                               "robot": [0, 0]})
    ops = [("move", 1, 0), ("pickup", 2, 0), ("move", 0, 0),
           ("dropoff", 0, 1), ("pickup", 1, 0), ("move", 0, 1),
           ("dropoff", 0, 2)]
    path = tmp_path / "run.html"
    write_html(inst, Schedule((0, 0), ops), str(path))
    return path, len(ops)


def _sub(body, **want):
    return {k: body.get(k) for k in want} == {k: str(v)
                                              for k, v in want.items()}


def test_end_shows_target(page):
    path, n_ops = page
    body = _body(_dom(path.as_uri() + "#end"))
    # The schedule: 1 empty move, 2 loaded, 2 pickups, 2 dropoffs.
    assert _sub(body, step=n_ops, done=1, carrying=0, empty=1, loaded=2,
                pickups=2, dropoffs=2, cost=n_ops)


def test_start_and_step_are_not_target(page):
    path, _n = page
    dom = _dom(path.as_uri())
    assert _sub(_body(dom), step=0, done=0, empty=0, pickups=0, cost=0)
    # The legend names every symbol on the map.
    for word in ("tile on target", "target cell", "obstacle", "robot",
                 "carried tile"):
        assert word in dom
    dom = _dom(path.as_uri() + "#step=3")
    body = _body(dom)
    # move (empty), pickup, move (loaded): carrying, cost 3 in unit costs.
    assert _sub(body, step=3, done=0, carrying=1, empty=1, loaded=1,
                pickups=1, dropoffs=0, cost=3)
    # The counters in the page's text agree with the data attributes.
    assert re.search(r'id="c-loaded">1<', dom)


def test_play_reaches_target(page):
    path, n_ops = page
    body = _body(_dom(path.as_uri() + "#play"))
    assert _sub(body, step=n_ops, done=1, dropoffs=2)


def test_weighted_cost_counter(tmp_path):
    inst = Instance.from_dict({"name": "two", "start": [[0, 0], [1, 0]],
                               "target": [[0, 0], [0, 1]],
                               "robot": [0, 0]})
    ops = [("pickup", 1, 0), ("dropoff", 0, 1)]
    path = tmp_path / "w.html"
    write_html(inst, Schedule((0, 0), ops), str(path),
               CostModel.expensive_pickup(3))
    assert _sub(_body(_dom(path.as_uri() + "#end")), cost=6, done=1)


def test_large_map_fits_the_view(tmp_path):
    """A 400-cell-wide map is drawn small enough for the window."""
    start = [[x, 0] for x in range(200)]
    target = [[x, 5] for x in range(200, 400)]
    inst = Instance.from_dict({"name": "wide", "start": start,
                               "target": target, "robot": [0, 0]})
    path = tmp_path / "wide.html"
    write_html(inst, None, str(path))
    dom = _dom(path.as_uri())
    m = re.search(r'<canvas id="cv"[^>]*style="width: (\d+)px', dom)
    assert m and int(m.group(1)) <= 800
