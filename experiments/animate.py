"""Animations of schedules: a GIF (matplotlib + pillow) and a single
self-contained HTML page with play / pause / step controls."""

from __future__ import annotations

import json

from instances.geometry import bounding_box
from instances.instance import Instance
from instances.schedule import Schedule


def animate_schedule(inst: Instance, sched: Schedule | None, ax=None,
                     max_frames: int = 300, interval: int = 120):
    """A :class:`matplotlib.animation.FuncAnimation` of the schedule
    (at most ``max_frames`` evenly spaced states, always the last)."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    from experiments.plots import _extent, draw_state, states

    frames = list(states(inst, sched))
    if len(frames) > max_frames:
        step = (len(frames) - 1) / (max_frames - 1)
        idx = sorted({round(i * step) for i in range(max_frames)})
        frames = [frames[i] for i in idx]
    if ax is None:
        _fig, ax = plt.subplots(figsize=(6, 6))
    extent = _extent(inst, sched)
    total = len(sched) if sched is not None else 0

    def update(k: int):
        ax.clear()
        tiles, robot, carrying = frames[k]
        draw_state(inst, tiles, robot, carrying, ax=ax, extent=extent,
                   title=f"{inst.name}  step {k}/{len(frames) - 1}"
                         f"  ({total} ops)")
        return ()

    return FuncAnimation(ax.figure, update, frames=len(frames),
                         interval=interval, blit=False)


def write_gif(inst: Instance, sched: Schedule | None, path: str) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.animation import PillowWriter

    anim = animate_schedule(inst, sched)
    anim.save(path, writer=PillowWriter(fps=8))
    plt.close(anim._fig)


_PAGE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>tilemover: __NAME__</title>
<style>body{font-family:sans-serif;margin:1em}canvas{border:1px solid #ccc}
button{margin-right:.3em}</style></head><body>
<h3>__NAME__</h3>
<div><button id="play">play</button><button id="pause">pause</button>
<button id="back">&lt; step</button><button id="step">step &gt;</button>
<button id="start">start</button><button id="end">end</button>
<input id="slider" type="range" min="0" value="0" style="width:40%">
<span id="info"></span></div>
<canvas id="cv" width="640" height="640"></canvas>
<script>
const D = __DATA__;
const cv = document.getElementById("cv"), g = cv.getContext("2d");
const key = (x, y) => x + "," + y;
const target = new Set(D.target.map(c => key(c[0], c[1])));
const frames = [];  // tiles as Set, robot, carrying
(function build() {
  let tiles = new Set(D.start.map(c => key(c[0], c[1])));
  let robot = D.robot, carrying = false;
  frames.push([new Set(tiles), robot, carrying]);
  for (const [k, x, y] of D.operations) {
    if (k === "move") robot = [x, y];
    else if (k === "pickup") { tiles.delete(key(x, y)); carrying = true; }
    else { tiles.add(key(x, y)); carrying = false; }
    frames.push([new Set(tiles), robot, carrying]);
  }
})();
const [x0, y0, x1, y1] = D.extent;
const s = Math.min(600 / (x1 - x0 + 3), 600 / (y1 - y0 + 3));
const px = x => (x - x0 + 1) * s + 10, py = y => (y1 - y + 1) * s + 10;
let cur = 0, timer = null;
const slider = document.getElementById("slider");
slider.max = frames.length - 1;
function draw() {
  const [tiles, robot, carrying] = frames[cur];
  g.clearRect(0, 0, cv.width, cv.height);
  g.strokeStyle = "#4f6fe0"; g.lineWidth = 2;
  for (const c of D.target) g.strokeRect(px(c[0]), py(c[1]), s, s);
  let onTarget = 0;
  for (const k of tiles) {
    const [x, y] = k.split(",").map(Number);
    const hit = target.has(k); if (hit) onTarget++;
    g.fillStyle = hit ? "#9b59b6" : "#e0584f";
    g.fillRect(px(x) + 2, py(y) + 2, s - 4, s - 4);
  }
  g.fillStyle = carrying ? "#f1c40f" : "#000";
  g.beginPath();
  g.arc(px(robot[0]) + s / 2, py(robot[1]) + s / 2, s / 4, 0, 7);
  g.fill();
  slider.value = cur;
  const done = onTarget === target.size && !carrying;
  document.getElementById("info").textContent =
    "step " + cur + " / " + (frames.length - 1) +
    (done ? "  (target reached)" : "");
  document.body.dataset.step = cur;
  document.body.dataset.done = done ? "1" : "0";
}
function go(k) { cur = Math.max(0, Math.min(frames.length - 1, k)); draw(); }
document.getElementById("play").onclick = () => {
  if (!timer) timer = setInterval(() => {
    if (cur >= frames.length - 1) { clearInterval(timer); timer = null; }
    else go(cur + 1); }, 100); };
document.getElementById("pause").onclick = () => {
  clearInterval(timer); timer = null; };
document.getElementById("step").onclick = () => go(cur + 1);
document.getElementById("back").onclick = () => go(cur - 1);
document.getElementById("start").onclick = () => go(0);
document.getElementById("end").onclick = () => go(frames.length - 1);
slider.oninput = () => go(Number(slider.value));
draw();
// URL fragments for scripted checks: #end, #step=K, #play
const h = location.hash.slice(1);
if (h === "end") go(frames.length - 1);
else if (h.startsWith("step=")) go(Number(h.slice(5)));
else if (h === "play") document.getElementById("play").onclick();
</script></body></html>
"""


def html_page(inst: Instance, sched: Schedule | None) -> str:
    """The self-contained page (no external resources)."""
    ops = [list(o) for o in sched.operations] if sched is not None else []
    cells = set(inst.start) | set(inst.target)
    cells |= {(x, y) for _k, x, y in ops}
    data = {
        "start": [list(c) for c in sorted(inst.start)],
        "target": [list(c) for c in sorted(inst.target)],
        "robot": list(inst.robot),
        "operations": ops,
        "extent": list(bounding_box(cells)),
    }
    name = (inst.name or "instance").replace("<", "").replace("&", "")
    return (_PAGE.replace("__NAME__", name)
            .replace("__DATA__", json.dumps(data, separators=(",", ":"))))


def write_html(inst: Instance, sched: Schedule | None, path: str) -> None:
    from instances.io import write_atomic

    write_atomic(path, html_page(inst, sched))
