"""A self-contained HTML file that replays a motion in any browser, without a server and
without fetching anything: the data (body meshes in their frames, body poses per frame,
obstacles, target, COM, support polygons, modes, skills, end-effector paths) is inlined as
JSON and drawn by a small inlined canvas-2D renderer (depth-sorted shaded triangles, so no
WebGL is needed).

Controls: play/pause, a timeline slider, speed, toggles for the joint traces and the COM
projection with the support polygon; the skill list highlights the current skill; drag to
orbit, wheel to zoom. The URL fragment ``#t=1.5`` opens the page at that time.
"""

from __future__ import annotations

import html as _html
import json
import os
from typing import Optional, Union

import numpy as np

from ._data import BODY_RGB, COM_RGB, OBSTACLE_RGB, SUPPORT_RGB, TARGET_RGB, TRACE_RGB, prepare

__all__ = ["write_html", "html_document"]

PathLike = Union[str, "os.PathLike[str]"]

#: At most this many frames are inlined; longer motions are resampled to fit.
MAX_FRAMES = 3000


def _r(a, nd: int):
    return np.round(np.asarray(a, dtype=float), nd).tolist()


def _subdivide(V: np.ndarray, F: np.ndarray, max_edge: float):
    """Splits triangles (at their longest edge's midpoint) until no edge is longer than
    ``max_edge``: smaller triangles depth-sort better in a painter's-algorithm renderer."""
    V = [tuple(v) for v in np.asarray(V, dtype=float)]
    stack = [tuple(int(i) for i in f) for f in F]
    out = []
    while stack:
        a, b, c = stack.pop()
        pa, pb, pc = (np.array(V[i]) for i in (a, b, c))
        e = [np.linalg.norm(pb - pa), np.linalg.norm(pc - pb), np.linalg.norm(pa - pc)]
        k = int(np.argmax(e))
        if e[k] <= max_edge or len(out) + len(stack) > 20000:
            out.append((a, b, c))
            continue
        i, j, o = [(a, b, c), (b, c, a), (c, a, b)][k]
        V.append(tuple(0.5 * (np.array(V[i]) + np.array(V[j]))))
        mid = len(V) - 1
        stack += [(i, mid, o), (mid, j, o)]
    return np.array(V), np.array(out, dtype=np.int64)


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    from ..export.gltf import matrix_to_quat_xyzw

    return matrix_to_quat_xyzw(R)


def html_document(h, scene=None, trajectory=None, *, fps: float = 30.0, title: Optional[str] = None) -> str:
    """The HTML text (see :func:`write_html`)."""
    if trajectory is not None and len(trajectory) > 1:
        fps = min(float(fps), (MAX_FRAMES - 1) / max(trajectory.duration, 1e-9))
        m = prepare(h, scene, trajectory, fps=fps, segments=12)
    else:
        m = prepare(h, scene, trajectory, segments=12)
    nb = len(m.bodies)
    quat = _quat_xyzw(m.poses[:, :, :3, :3])
    poses = np.concatenate([m.poses[:, :, :3, 3], quat], axis=2).reshape(len(m.times), nb * 7)
    bodies = []
    for b in m.bodies:
        meshes = [{"v": _r(mm.vertices.ravel(), 4), "f": mm.faces.ravel().tolist()} for mm in m.meshes.get(b, [])]
        bodies.append({"name": b, "meshes": meshes})
    title = title or f"{h.name}" + (f" in {m.scene.name}" if getattr(m.scene, "name", None) else "")
    data = {
        "title": title,
        "model": h.name,
        "colors": {
            "body": BODY_RGB,
            "obstacle": OBSTACLE_RGB,
            "target": TARGET_RGB,
            "com": COM_RGB,
            "support": SUPPORT_RGB,
            "traces": [TRACE_RGB[f] for f in m.ee_paths],
        },
        "bodies": bodies,
        "obstacles": [{"name": o.name, "v": _r(V.ravel(), 4), "f": F.ravel().tolist()} for o in m.obstacles for V, F in [_subdivide(o.vertices, o.faces, 0.15)]],
        "target": None if m.target is None else _r(m.target, 5),
        "tolerance": m.tolerance,
        "times": _r(m.times, 5),
        "poses": [_r(p, 5) for p in poses],
        "com": _r(m.com, 4),
        "support": [_r(p.ravel(), 4) for p in m.support],
        "modes": m.modes,
        "skills": [{"skill": s["skill"], "start_time": s["start_time"], "duration": s["duration"], "mode_before": s.get("mode_before"), "mode_after": s.get("mode_after")} for s in m.skills],
        "traces": {f: _r(p, 4) for f, p in m.ee_paths.items()},
        "bounds": _r(m.bounds(), 3),
    }
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return _TEMPLATE.replace("__TITLE__", _html.escape(title)).replace("__DATA__", payload)


def write_html(path: PathLike, h, scene=None, trajectory=None, *, fps: float = 30.0, title: Optional[str] = None) -> None:
    """Writes the self-contained replay page of ``trajectory`` (or of the scene's start
    posture) to ``path``; frames at ``fps`` (at most :data:`MAX_FRAMES`)."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(html_document(h, scene, trajectory, fps=fps, title=title))


_TEMPLATE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__ - multiskill</title>
<style>
  html, body { margin: 0; height: 100%; font: 13px system-ui, sans-serif; background: #fff; color: #222; }
  #wrap { display: flex; height: 100%; }
  #view { flex: 1; position: relative; }
  canvas { width: 100%; height: 100%; display: block; cursor: grab; }
  #panel { width: 230px; padding: 10px; border-left: 1px solid #ddd; overflow-y: auto; box-sizing: border-box; }
  #panel h1 { font-size: 14px; margin: 0 0 8px; }
  .row { margin: 6px 0; }
  input[type=range] { width: 100%; }
  #skills { list-style: none; padding: 0; margin: 4px 0; }
  #skills li { padding: 2px 4px; border-radius: 3px; }
  #skills li.current { background: #e68c40; color: #fff; }
  #mode { font-family: monospace; font-size: 15px; }
  button { min-width: 70px; }
</style>
</head>
<body>
<div id="wrap">
  <div id="view"><canvas id="c"></canvas></div>
  <div id="panel">
    <h1 id="title"></h1>
    <div class="row"><button id="play">Play</button>
      <select id="speed"><option value="0.25">0.25x</option><option value="0.5">0.5x</option><option value="1" selected>1x</option><option value="2">2x</option></select></div>
    <div class="row"><input id="time" type="range" min="0" max="0" step="1" value="0" aria-label="time"></div>
    <div class="row">t = <span id="tlabel">0.00</span> s</div>
    <div class="row">mode <span id="mode"></span></div>
    <div class="row"><label><input id="traces" type="checkbox" checked> joint traces</label></div>
    <div class="row"><label><input id="support" type="checkbox" checked> COM and support polygon</label></div>
    <div class="row"><b>skills</b><ul id="skills"></ul></div>
    <div class="row" style="color:#888">drag: orbit, wheel: zoom</div>
  </div>
</div>
<script id="motion-data" type="application/json">__DATA__</script>
<script>
"use strict";
const D = JSON.parse(document.getElementById("motion-data").textContent);
const canvas = document.getElementById("c"), ctx = canvas.getContext("2d");
const slider = document.getElementById("time"), playBtn = document.getElementById("play");
const nb = D.bodies.length, nf = D.times.length;
slider.max = String(nf - 1);
document.getElementById("title").textContent = D.title;
const skillList = document.getElementById("skills");
D.skills.forEach(s => { const li = document.createElement("li"); li.textContent = s.skill + "  " + (s.mode_before || "") + (s.mode_after ? " \u2192 " + s.mode_after : ""); skillList.appendChild(li); });
if (!D.skills.length) { const li = document.createElement("li"); li.textContent = "(none)"; li.style.color = "#888"; skillList.appendChild(li); }

const b = D.bounds, centre = [0, 1, 2].map(i => 0.5 * (b[0][i] + b[1][i]));
const extent = Math.max(b[1][0] - b[0][0], b[1][1] - b[0][1], b[1][2] - b[0][2], 0.5);
const cam = { az: -0.95, el: 0.28, dist: 2.2 * extent, fov: 0.9 };
let frame = 0, playing = false, speed = 1, t0 = null, tStart = D.times[0];

function rotq(q, v) { // rotate v by unit quaternion q = [x, y, z, w]
  const [x, y, z, w] = q, [vx, vy, vz] = v;
  const tx = 2 * (y * vz - z * vy), ty = 2 * (z * vx - x * vz), tz = 2 * (x * vy - y * vx);
  return [vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx)];
}
function camBasis() {
  const ce = Math.cos(cam.el), se = Math.sin(cam.el), ca = Math.cos(cam.az), sa = Math.sin(cam.az);
  const back = [ce * ca, ce * sa, se]; // from the centre towards the eye
  const eye = [centre[0] + cam.dist * back[0], centre[1] + cam.dist * back[1], centre[2] + cam.dist * back[2]];
  const right = [-sa, ca, 0], up = [-se * ca, -se * sa, ce];
  return { eye, back, right, up };
}
function project(B, p, W, H) {
  const d = [p[0] - B.eye[0], p[1] - B.eye[1], p[2] - B.eye[2]];
  const z = -(d[0] * B.back[0] + d[1] * B.back[1] + d[2] * B.back[2]);
  const x = d[0] * B.right[0] + d[1] * B.right[1] + d[2] * B.right[2];
  const y = d[0] * B.up[0] + d[1] * B.up[1] + d[2] * B.up[2];
  const f = 0.5 * H / Math.tan(cam.fov / 2);
  return [W / 2 + f * x / z, H / 2 - f * y / z, z];
}
const light = (() => { const l = [0.35, -0.45, 0.82], n = Math.hypot(...l); return l.map(v => v / n); })();
function shade(rgb, n, alpha) {
  const k = 0.42 + 0.58 * Math.max(0, n[0] * light[0] + n[1] * light[1] + n[2] * light[2]);
  return "rgba(" + Math.round(rgb[0] * k) + "," + Math.round(rgb[1] * k) + "," + Math.round(rgb[2] * k) + "," + alpha + ")";
}
function pushTris(out, V, F, rgb, alpha, B, W, H) {
  const P = [];
  for (let i = 0; i < V.length; i++) P.push(project(B, V[i], W, H));
  for (let i = 0; i < F.length; i += 3) {
    const a = F[i], c = F[i + 1], d = F[i + 2];
    const pa = P[a], pc = P[c], pd = P[d];
    if (pa[2] <= 0.01 || pc[2] <= 0.01 || pd[2] <= 0.01) continue;
    // back faces (seen from the eye) are skipped: the meshes are closed
    const cross = (pc[0] - pa[0]) * (pd[1] - pa[1]) - (pc[1] - pa[1]) * (pd[0] - pa[0]);
    if (cross > 0 && alpha >= 1) continue;
    const u = [V[c][0] - V[a][0], V[c][1] - V[a][1], V[c][2] - V[a][2]], v = [V[d][0] - V[a][0], V[d][1] - V[a][1], V[d][2] - V[a][2]];
    const n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]], ln = Math.hypot(...n) || 1;
    out.push({ z: (pa[2] + pc[2] + pd[2]) / 3, p: [pa, pc, pd], c: shade(rgb, [n[0] / ln, n[1] / ln, n[2] / ln], alpha) });
  }
}
const obstacleVerts = D.obstacles.map(o => { const V = []; for (let i = 0; i < o.v.length; i += 3) V.push([o.v[i], o.v[i + 1], o.v[i + 2]]); return V; });
const bodyLocal = D.bodies.map(bd => bd.meshes.map(m => { const V = []; for (let i = 0; i < m.v.length; i += 3) V.push([m.v[i], m.v[i + 1], m.v[i + 2]]); return { V, F: m.f }; }));

function line(B, W, H, pts, color, width) {
  ctx.strokeStyle = color; ctx.lineWidth = width; ctx.beginPath();
  let pen = false;
  for (const p of pts) { const q = project(B, p, W, H); if (q[2] <= 0.01) { pen = false; continue; } if (pen) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); pen = true; }
  ctx.stroke();
}
function rgbStr(c, a) { return "rgba(" + c[0] + "," + c[1] + "," + c[2] + "," + (a === undefined ? 1 : a) + ")"; }

function draw() {
  const W = canvas.clientWidth, H = canvas.clientHeight, dpr = window.devicePixelRatio || 1;
  if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) { canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr); }
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = "#f4f5f7"; ctx.fillRect(0, 0, W, H);
  const B = camBasis();
  // floor grid
  const g = Math.ceil(extent) + 1, x0 = Math.round(centre[0] * 4) / 4, y0 = Math.round(centre[1] * 4) / 4;
  for (let i = -4 * g; i <= 4 * g; i++) {
    const c = i % 4 === 0 ? "#c8c8c8" : "#e2e2e2";
    line(B, W, H, [[x0 + i / 4, y0 - g, 0], [x0 + i / 4, y0 + g, 0]], c, 1);
    line(B, W, H, [[x0 - g, y0 + i / 4, 0], [x0 + g, y0 + i / 4, 0]], c, 1);
  }
  const f = frame, pose = D.poses[f];
  if (document.getElementById("support").checked) {
    const s = D.support[f], pts = [];
    for (let i = 0; i < s.length; i += 2) pts.push([s[i], s[i + 1], 0.001]);
    if (pts.length > 1) { pts.push(pts[0]); line(B, W, H, pts, rgbStr(D.colors.support), 2.5); }
    const c = D.com[f], q = project(B, [c[0], c[1], 0.001], W, H);
    if (q[2] > 0.01) { ctx.fillStyle = rgbStr(D.colors.com); ctx.beginPath(); ctx.arc(q[0], q[1], 4, 0, 2 * Math.PI); ctx.fill(); }
  }
  const tris = [];
  for (let k = 0; k < nb; k++) {
    const p = [pose[7 * k], pose[7 * k + 1], pose[7 * k + 2]], q = [pose[7 * k + 3], pose[7 * k + 4], pose[7 * k + 5], pose[7 * k + 6]];
    for (const m of bodyLocal[k]) {
      const V = m.V.map(v => { const r = rotq(q, v); return [r[0] + p[0], r[1] + p[1], r[2] + p[2]]; });
      pushTris(tris, V, m.F, D.colors.body, 1, B, W, H);
    }
  }
  D.obstacles.forEach((o, i) => pushTris(tris, obstacleVerts[i], o.f, D.colors.obstacle, 1, B, W, H));
  tris.sort((a, c) => c.z - a.z);
  for (const t of tris) {
    ctx.fillStyle = t.c; ctx.strokeStyle = t.c; ctx.lineWidth = 0.6;
    ctx.beginPath(); ctx.moveTo(t.p[0][0], t.p[0][1]); ctx.lineTo(t.p[1][0], t.p[1][1]); ctx.lineTo(t.p[2][0], t.p[2][1]); ctx.closePath(); ctx.fill(); ctx.stroke();
  }
  if (document.getElementById("traces").checked && nf > 1) {
    Object.values(D.traces).forEach((pts, i) => line(B, W, H, pts, rgbStr(D.colors.traces[i]), 1.5));
  }
  if (D.target) {
    const q = project(B, D.target, W, H);
    if (q[2] > 0.01) { ctx.fillStyle = rgbStr(D.colors.target); ctx.beginPath(); ctx.arc(q[0], q[1], 6, 0, 2 * Math.PI); ctx.fill(); }
  }
  const t = D.times[f];
  document.getElementById("tlabel").textContent = t.toFixed(2);
  document.getElementById("mode").textContent = D.modes[f];
  [...skillList.children].forEach((li, i) => { const s = D.skills[i]; li.className = s && t >= s.start_time && t <= s.start_time + s.duration + 1e-9 ? "current" : ""; });
  document.body.dataset.frame = String(f);
}
function setFrame(f) { frame = Math.max(0, Math.min(nf - 1, f | 0)); slider.value = String(frame); draw(); }
function frameAt(t) { let lo = 0, hi = nf - 1; while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (D.times[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; } return lo; }
slider.addEventListener("input", () => { playing = false; playBtn.textContent = "Play"; setFrame(+slider.value); });
document.getElementById("speed").addEventListener("change", e => { speed = +e.target.value; t0 = null; });
["traces", "support"].forEach(id => document.getElementById(id).addEventListener("change", draw));
playBtn.addEventListener("click", () => {
  playing = !playing; playBtn.textContent = playing ? "Pause" : "Play";
  if (playing && frame >= nf - 1) setFrame(0);
  t0 = null; if (playing) requestAnimationFrame(tick);
});
function tick(now) {
  if (!playing) return;
  if (t0 === null) { t0 = now; tStart = D.times[frame]; }
  const t = tStart + speed * (now - t0) / 1000;
  if (t >= D.times[nf - 1]) { setFrame(nf - 1); playing = false; playBtn.textContent = "Play"; return; }
  setFrame(frameAt(t)); requestAnimationFrame(tick);
}
let drag = null;
canvas.addEventListener("mousedown", e => { drag = [e.clientX, e.clientY]; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", e => {
  if (!drag) return;
  cam.az -= (e.clientX - drag[0]) * 0.01; cam.el = Math.max(-0.2, Math.min(1.5, cam.el + (e.clientY - drag[1]) * 0.01));
  drag = [e.clientX, e.clientY]; draw();
});
canvas.addEventListener("wheel", e => { e.preventDefault(); cam.dist *= Math.exp(e.deltaY * 0.001); draw(); }, { passive: false });
window.addEventListener("resize", draw);
const m = /t=([0-9.eE+-]+)/.exec(location.hash);
setFrame(m ? frameAt(parseFloat(m[1])) : 0);
document.body.dataset.ready = "1";
</script>
</body>
</html>
"""
