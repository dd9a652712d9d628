"""Files of instances and schedules: pictures, a GIF (matplotlib +
pillow) and a single self-contained HTML page with play / pause / step
controls, a legend and running counters. Imports :mod:`experiments.plots`
(one way: ``plots`` imports nothing of ``experiments``)."""

from __future__ import annotations

import json
from pathlib import Path

from experiments.plots import _extent, draw_pose, draw_state, replay, states
from instances.cost import CostModel
from instances.geometry import Cell, bounding_box
from instances.instance import Instance
from instances.schedule import Schedule


def animate_schedule(inst: Instance, sched: Schedule | None, ax=None,
                     max_frames: int = 300, interval: int = 120):
    """A :class:`matplotlib.animation.FuncAnimation` of the schedule
    (at most ``max_frames`` evenly spaced states, always the last)."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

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
<style>
body{font-family:sans-serif;margin:.6em 1em}
h3{margin:.2em 0}
canvas{border:1px solid #ccc;display:block;margin-top:.4em}
button{margin-right:.3em}
#counters span{display:inline-block;margin-right:1.1em}
#counters b{font-variant-numeric:tabular-nums}
#legend{margin-top:.3em;font-size:90%}
#legend span{display:inline-block;margin-right:1em;white-space:nowrap}
.sw{display:inline-block;width:.9em;height:.9em;vertical-align:-.1em;
margin-right:.3em;box-sizing:border-box}
</style></head><body>
<h3>__NAME__</h3>
<div><button id="play">play</button><button id="pause">pause</button>
<button id="back">&lt; step</button><button id="step">step &gt;</button>
<button id="start">start</button><button id="end">end</button>
<input id="slider" type="range" min="0" value="0" style="width:30%">
speed <select id="speed"></select>
<span id="info"></span></div>
<div id="counters">
<span>moves empty <b id="c-empty">0</b></span>
<span>moves loaded <b id="c-loaded">0</b></span>
<span>pickups <b id="c-pickups">0</b></span>
<span>dropoffs <b id="c-dropoffs">0</b></span>
<span>cost so far <b id="c-cost">0</b> <small id="c-model"></small></span>
</div>
<div id="legend">
<span><i class="sw" style="background:#e0584f"></i>tile</span>
<span><i class="sw" style="background:#9b59b6"></i>tile on target</span>
<span><i class="sw" style="border:2px solid #4f6fe0"></i>target cell</span>
<span><i class="sw" style="background:#333"></i>obstacle</span>
<span><i class="sw" style="background:#000;border-radius:50%"></i>robot</span>
<span><i class="sw" style="background:#f39c12;border:2px solid #000"></i>\
carried tile (robot: yellow)</span>
<span><i class="sw" style="border:2px dashed #f39c12"></i>picked up from</span>
</div>
<canvas id="cv" width="640" height="480"></canvas>
<script>
const D = __DATA__;
const cv = document.getElementById("cv"), g = cv.getContext("2d");
const key = (x, y) => x + "," + y;
const target = new Set(D.target.map(c => key(c[0], c[1])));
const ops = D.operations, N = ops.length;
// Per step (0..N): robot cell, carrying, counters, source of the carried
// tile. The tile set itself is replayed forwards / backwards from the
// current step, so memory stays linear in n + N for any map.
const rx = new Int32Array(N + 1), ry = new Int32Array(N + 1);
const carr = new Uint8Array(N + 1);
const cE = new Int32Array(N + 1), cL = new Int32Array(N + 1);
const cP = new Int32Array(N + 1), cD = new Int32Array(N + 1);
const srcX = new Int32Array(N + 1), srcY = new Int32Array(N + 1);
(function build() {
  let x = D.robot[0], y = D.robot[1], c = 0, e = 0, l = 0, p = 0, d = 0;
  let sx = 0, sy = 0;
  rx[0] = x; ry[0] = y;
  for (let i = 0; i < N; i++) {
    const [k, ox, oy] = ops[i];
    if (k === "move") { x = ox; y = oy; if (c) l++; else e++; }
    else if (k === "pickup") { c = 1; p++; sx = ox; sy = oy; }
    else { c = 0; d++; }
    rx[i + 1] = x; ry[i + 1] = y; carr[i + 1] = c;
    cE[i + 1] = e; cL[i + 1] = l; cP[i + 1] = p; cD[i + 1] = d;
    srcX[i + 1] = sx; srcY[i + 1] = sy;
  }
})();
const W = D.weights;
const costAt = k => W.move_empty * cE[k] + W.move_loaded * cL[k] +
  W.pickup * cP[k] + W.dropoff * cD[k];
const fmt = v => (Math.round(v * 1000) / 1000).toString();
document.getElementById("c-model").textContent = "(" + D.cost_name + ")";
const tiles = new Set(D.start.map(c => key(c[0], c[1])));
let at = 0;  // the step `tiles` currently shows
function seek(k) {
  while (at < k) {
    const [kind, x, y] = ops[at];
    if (kind === "pickup") tiles.delete(key(x, y));
    else if (kind === "dropoff") tiles.add(key(x, y));
    at++;
  }
  while (at > k) {
    at--;
    const [kind, x, y] = ops[at];
    if (kind === "pickup") tiles.add(key(x, y));
    else if (kind === "dropoff") tiles.delete(key(x, y));
  }
}
const [x0, y0, x1, y1] = D.extent;
const gw = x1 - x0 + 3, gh = y1 - y0 + 3;  // one empty cell of margin
let s = 10;
function fit() {  // the whole map in the window, at any size
  const top = cv.getBoundingClientRect().top + window.scrollY;
  const aw = Math.max(160, window.innerWidth - 40);
  const ah = Math.max(160, window.innerHeight - top - 16);
  s = Math.min(aw / gw, ah / gh, 48);
  const r = window.devicePixelRatio || 1;
  cv.style.width = Math.floor(gw * s) + "px";
  cv.style.height = Math.floor(gh * s) + "px";
  cv.width = Math.floor(gw * s * r); cv.height = Math.floor(gh * s * r);
  g.setTransform(r, 0, 0, r, 0, 0);
}
const px = x => (x - x0 + 1) * s, py = y => (y1 - y + 1) * s;
let cur = 0, timer = null;
const slider = document.getElementById("slider");
slider.max = N;
const speed = document.getElementById("speed");
const auto = Math.max(1, Math.ceil(N / 600));  // a full play in about 60 s
for (const v of [...new Set([1, 10, 100, auto])].sort((a, b) => a - b)) {
  const o = document.createElement("option");
  o.value = v; o.textContent = v + "×"; if (v === auto) o.selected = true;
  speed.appendChild(o);
}
function draw() {
  seek(cur);
  const carrying = carr[cur] === 1;
  g.clearRect(0, 0, gw * s, gh * s);
  const pad = s >= 6 ? Math.max(1, s * 0.08) : 0;
  g.fillStyle = "#333";
  for (const c of D.obstacles) g.fillRect(px(c[0]), py(c[1]), s, s);
  g.strokeStyle = "#4f6fe0"; g.lineWidth = Math.max(0.5, Math.min(2, s / 6));
  for (const c of D.target) g.strokeRect(px(c[0]), py(c[1]), s, s);
  let onTarget = 0;
  for (const k of tiles) {
    const i = k.indexOf(","), x = +k.slice(0, i), y = +k.slice(i + 1);
    const hit = target.has(k); if (hit) onTarget++;
    g.fillStyle = hit ? "#9b59b6" : "#e0584f";
    g.fillRect(px(x) + pad, py(y) + pad, s - 2 * pad, s - 2 * pad);
  }
  const cx = px(rx[cur]) + s / 2, cy = py(ry[cur]) + s / 2;
  if (carrying) {
    g.setLineDash([Math.max(1, s / 6), Math.max(1, s / 8)]);
    g.strokeStyle = "#f39c12"; g.lineWidth = Math.max(1, s / 8);
    g.strokeRect(px(srcX[cur]) + pad, py(srcY[cur]) + pad,
                 s - 2 * pad, s - 2 * pad);
    g.setLineDash([]);
    const h = Math.max(2, s * 0.27);  // the carried tile, on the robot
    g.fillStyle = "#f39c12"; g.fillRect(cx - h, cy - h, 2 * h, 2 * h);
    g.strokeStyle = "#000"; g.lineWidth = Math.max(1, s / 12);
    g.strokeRect(cx - h, cy - h, 2 * h, 2 * h);
  }
  g.fillStyle = carrying ? "#f1c40f" : "#000";
  g.strokeStyle = "#000"; g.lineWidth = Math.max(1, s / 12);
  g.beginPath();
  g.arc(cx, cy, Math.max(1.5, s / 4), 0, 7);
  g.fill(); if (carrying) g.stroke();
  slider.value = cur;
  const done = onTarget === target.size && tiles.size === target.size &&
    !carrying;
  const kind = cur > 0 ? ops[cur - 1][0] : "";
  document.getElementById("info").textContent =
    "step " + cur + " / " + N + (kind ? "  (" + kind + ")" : "") +
    (done ? "  (target reached)" : "");
  const cost = costAt(cur);
  document.getElementById("c-empty").textContent = cE[cur];
  document.getElementById("c-loaded").textContent = cL[cur];
  document.getElementById("c-pickups").textContent = cP[cur];
  document.getElementById("c-dropoffs").textContent = cD[cur];
  document.getElementById("c-cost").textContent = fmt(cost);
  const b = document.body.dataset;
  b.step = cur; b.done = done ? "1" : "0"; b.carrying = carrying ? "1" : "0";
  b.empty = cE[cur]; b.loaded = cL[cur]; b.pickups = cP[cur];
  b.dropoffs = cD[cur]; b.cost = fmt(cost);
}
function go(k) { cur = Math.max(0, Math.min(N, k)); draw(); }
document.getElementById("play").onclick = () => {
  if (!timer) timer = setInterval(() => {
    if (cur >= N) { clearInterval(timer); timer = null; }
    else go(cur + Number(speed.value)); }, 100); };
document.getElementById("pause").onclick = () => {
  clearInterval(timer); timer = null; };
document.getElementById("step").onclick = () => go(cur + 1);
document.getElementById("back").onclick = () => go(cur - 1);
document.getElementById("start").onclick = () => go(0);
document.getElementById("end").onclick = () => go(N);
slider.oninput = () => go(Number(slider.value));
window.addEventListener("resize", () => { fit(); draw(); });
fit(); draw();
// URL fragments for scripted checks: #end, #step=K, #play
const h = location.hash.slice(1);
if (h === "end") go(N);
else if (h.startsWith("step=")) go(Number(h.slice(5)));
else if (h === "play") document.getElementById("play").onclick();
</script></body></html>
"""


def html_page(inst: Instance, sched: Schedule | None,
              cost: CostModel | None = None) -> str:
    """The self-contained page (no external resources): the map fitted to
    the window, a legend, play / step controls and running counters (moves
    empty / loaded, pickups, dropoffs, and the cost so far under ``cost``,
    default unit)."""
    cost = cost or CostModel.unit()
    ops = [list(o) for o in sched.operations] if sched is not None else []
    cells = set(inst.start) | set(inst.target) | set(inst.obstacles)
    cells |= {(x, y) for _k, x, y in ops}
    data = {
        "start": [list(c) for c in sorted(inst.start)],
        "target": [list(c) for c in sorted(inst.target)],
        "obstacles": [list(c) for c in sorted(inst.obstacles)],
        "robot": list(inst.robot),
        "operations": ops,
        "extent": list(bounding_box(cells)),
        "weights": {"move_empty": cost.move_empty,
                    "move_loaded": cost.move_loaded,
                    "pickup": cost.pickup, "dropoff": cost.dropoff},
        "cost_name": _cost_name(cost),
    }
    name = (inst.name or "instance").replace("<", "").replace("&", "")
    return (_PAGE.replace("__NAME__", name)
            .replace("__DATA__", json.dumps(data, separators=(",", ":"))))


def _cost_name(cost: CostModel) -> str:
    w = (cost.move_empty, cost.move_loaded, cost.pickup, cost.dropoff)
    if w == (1, 1, 1, 1):
        return "unit"
    return (f"move_empty={w[0]:g}, move_loaded={w[1]:g}, pickup={w[2]:g}, "
            f"dropoff={w[3]:g}")


def write_html(inst: Instance, sched: Schedule | None, path: str,
               cost: CostModel | None = None) -> None:
    from instances.io import write_atomic

    write_atomic(path, html_page(inst, sched, cost))


def save(inst: Instance, sched: Schedule | None, path: str,
         pose: tuple[Cell, Cell] | None = None,
         cost: CostModel | None = None) -> None:
    """Write a picture (``.png``/``.svg``/``.pdf``), or an animation of the
    schedule (``.gif``, or a self-contained ``.html`` page whose cost
    counter uses ``cost``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    suffix = Path(path).suffix.lower()
    if suffix == ".html":
        write_html(inst, sched, path, cost)
        return
    if suffix == ".gif":
        write_gif(inst, sched, path)
        return
    extent = _extent(inst, sched)
    if sched is None:
        ax = draw_state(inst, extent=extent,
                        title=f"{inst.name or 'instance'}: n = {inst.n}")
        if pose is not None:
            draw_pose(*pose, ax)
    else:
        _fig, (a0, a1) = plt.subplots(1, 2, figsize=(11, 5.5))
        draw_state(inst, ax=a0, extent=extent, title="start")
        if pose is not None:
            draw_pose(*pose, a0)
        tiles, robot = replay(inst, sched)
        draw_state(inst, tiles, robot, ax=a1, extent=extent,
                   title=f"after {len(sched)} operations")
        ax = a1
    ax.figure.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(ax.figure)
