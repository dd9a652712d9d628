"""The self-contained HTML player, checked in headless Chromium."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile

import pytest

from experiments.animate import write_html
from instances import Instance, Schedule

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


def test_end_shows_target(page):
    path, n_ops = page
    body = _body(_dom(path.as_uri() + "#end"))
    assert body == {"step": str(n_ops), "done": "1"}


def test_start_and_step_are_not_target(page):
    path, _n = page
    assert _body(_dom(path.as_uri()))["done"] == "0"
    body = _body(_dom(path.as_uri() + "#step=3"))
    assert body == {"step": "3", "done": "0"}


def test_play_reaches_target(page):
    path, n_ops = page
    body = _body(_dom(path.as_uri() + "#play"))
    assert body == {"step": str(n_ops), "done": "1"}
