"""An interactive, self-contained HTML viewer of a mesh and its fields.

One file, no network: the mesh and every field are embedded as base64 float32/uint32
arrays, the colour maps as 256-entry tables sampled from matplotlib (the same colours as the
PNG renders), and a small canvas-2D renderer in plain JavaScript draws the surface —
orthographic camera, triangles sorted back to front (painter's algorithm), Lambert
headlight shading ``0.35 + 0.65·|n·v|``, per-face colours (the mean of a per-vertex field
over the corners).  Drag to rotate, wheel to zoom, a menu picks the field, a colour bar
shows its range.  The URL fragment ``#field=NAME`` selects the field at load (used by the
headless-Chromium test to screenshot each field).

Signed fields get a diverging map centred on 0, others ``viridis``, as in
:func:`specgeo.viz.render`.
"""

from __future__ import annotations

import base64
import html as _html
import json
from pathlib import Path

import numpy as np
from matplotlib import colormaps

from ..errors import InputError
from ..io_safety import atomic_write

__all__ = ["html_viewer"]


def _b64(a: np.ndarray, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _lut(name: str) -> list[int]:
    rgb = np.asarray(colormaps[name](np.linspace(0, 1, 256)))[:, :3]
    return (rgb * 255).round().astype(int).ravel().tolist()


def _fields(mesh, fields) -> list[dict]:
    n, m = mesh.n_vertices, mesh.n_faces
    out = []
    for name, values in (fields or {}).items():
        v = np.asarray(values, dtype=np.float64).ravel()
        if len(v) not in (n, m):
            raise InputError(f"field {name!r} has {len(v)} values; need {n} (per vertex) or "
                             f"{m} (per face)")
        if not np.isfinite(v).all():
            raise InputError(f"field {name!r} has non-finite values")
        lo, hi = float(v.min()), float(v.max())
        signed = lo < 0 < hi
        if signed:
            lo, hi = -max(-lo, hi), max(-lo, hi)
        if hi == lo:
            lo, hi = lo - 0.5, hi + 0.5
        out.append(dict(name=str(name), data=_b64(v, "<f4"), perFace=bool(len(v) != n),
                        lo=lo, hi=hi, cmap="coolwarm" if signed else "viridis"))
    return out


_UP = {"z": [0, 1, 2], "y": [2, 0, 1], "x": [1, 2, 0]}   # axis permutations putting "up" last


def html_viewer(mesh, fields: dict | None = None, path=None, *, title: str = "specgeo",
                up: str = "z", width: int = 800, height: int = 600) -> str:
    """A self-contained interactive viewer (one HTML page, WebGL, no network) of a mesh and
    functions on it.

    Parameters
    ----------
    mesh : Mesh
    fields : dict, optional
        ``{name: per-vertex (n,) or per-face (m,) values}``, selectable in the page (none:
        grey shading).
    path : str or Path, optional
        The page is also written there.
    title : str
    up : ``"x"``, ``"y"`` or ``"z"``
        The axis drawn upwards.
    width, height : int
        Canvas size in pixels.

    Returns
    -------
    str
        The HTML page.

    Raises
    ------
    InputError
        On a field of the wrong length or with non-finite values, a mesh without faces,
        a bad ``up`` or a canvas under 64 pixels.
    """
    if mesh.n_faces == 0:
        raise InputError("mesh has no faces")
    if up not in _UP:
        raise InputError(f"up must be 'x', 'y' or 'z', got {up!r}")
    if not (int(width) >= 64 and int(height) >= 64):
        raise InputError(f"width and height must be ≥ 64 pixels, got {width}×{height}")
    v = np.asarray(mesh.vertices, dtype=np.float64)[:, _UP[up]]
    v = (v - 0.5 * (v.min(0) + v.max(0)))
    v /= max(float(np.linalg.norm(v, axis=1).max()), 1e-300)
    payload = dict(vertices=_b64(v, "<f4"), faces=_b64(mesh.faces, "<u4"),
                   n=int(mesh.n_vertices), m=int(mesh.n_faces), fields=_fields(mesh, fields),
                   luts={c: _lut(c) for c in ("viridis", "coolwarm")})
    page = (_TEMPLATE.replace("%TITLE%", _html.escape(title))
            .replace("%W%", str(int(width))).replace("%H%", str(int(height)))
            .replace("%DATA%", json.dumps(payload).replace("</", "<\\/")))
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path, "w", encoding="utf-8") as fh:
            fh.write(page)
    return page


_TEMPLATE = r"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>%TITLE%</title>
<style>
body{margin:0;font:14px sans-serif;background:#fff;color:#222}
#bar{padding:6px 10px;display:flex;gap:12px;align-items:center}
canvas{display:block}
</style></head><body>
<div id="bar"><b>%TITLE%</b><label>field <select id="field"></select></label>
<canvas id="legend" width="260" height="28"></canvas></div>
<canvas id="view" width="%W%" height="%H%"></canvas>
<script id="data" type="application/json">%DATA%</script>
<script>
"use strict";
const D = JSON.parse(document.getElementById("data").textContent);
function decode(s, T) { const b = atob(s), u = new Uint8Array(b.length);
  for (let i = 0; i < b.length; i++) u[i] = b.charCodeAt(i); return new T(u.buffer); }
const V = decode(D.vertices, Float32Array), F = decode(D.faces, Uint32Array);
const fields = D.fields.map(f => Object.assign({}, f, {values: decode(f.data, Float32Array)}));
const canvas = document.getElementById("view"), ctx = canvas.getContext("2d");
const legend = document.getElementById("legend"), lctx = legend.getContext("2d");
const select = document.getElementById("field");
const opt0 = document.createElement("option"); opt0.value = "-1"; opt0.textContent = "(none)";
select.appendChild(opt0);
fields.forEach((f, i) => { const o = document.createElement("option");
  o.value = String(i); o.textContent = f.name; select.appendChild(o); });
let current = fields.length ? 0 : -1;
const want = decodeURIComponent((location.hash.match(/field=([^&]*)/) || [])[1] || "");
fields.forEach((f, i) => { if (f.name === want) current = i; });
select.value = String(current);
let yaw = -0.6, pitch = 0.35, zoom = 1.0;
const order = new Uint32Array(D.m), depth = new Float32Array(D.m);
const P = new Float32Array(3 * D.n);
function colour(f, t) { const lut = D.luts[f.cmap];
  const k = Math.max(0, Math.min(255, Math.round(255 * (t - f.lo) / (f.hi - f.lo))));
  return [lut[3 * k], lut[3 * k + 1], lut[3 * k + 2]]; }
function draw() {
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  for (let i = 0; i < D.n; i++) {           // rotate: yaw about z (up), then pitch
    const x = V[3 * i], y = V[3 * i + 1], z = V[3 * i + 2];
    const x1 = cy * x - sy * y, y1 = sy * x + cy * y;
    P[3 * i] = x1; P[3 * i + 1] = cp * z - sp * y1; P[3 * i + 2] = sp * z + cp * y1;
  }
  for (let j = 0; j < D.m; j++) { order[j] = j;
    depth[j] = P[3 * F[3 * j] + 2] + P[3 * F[3 * j + 1] + 2] + P[3 * F[3 * j + 2] + 2]; }
  order.sort((a, b) => depth[b] - depth[a]);  // far (large y1 depth) first
  const W = canvas.width, H = canvas.height, s = 0.46 * Math.min(W, H) * zoom;
  ctx.fillStyle = "#ffffff"; ctx.fillRect(0, 0, W, H); ctx.lineWidth = 0.6;
  const f = current >= 0 ? fields[current] : null;
  for (let q = 0; q < D.m; q++) {
    const j = order[q], a = F[3 * j], b = F[3 * j + 1], c = F[3 * j + 2];
    const ax = P[3 * a], ay = P[3 * a + 1], bx = P[3 * b], by = P[3 * b + 1];
    const cx = P[3 * c], cyy = P[3 * c + 1];
    const ux = bx - ax, uy = by - ay, uz = P[3 * b + 2] - P[3 * a + 2];
    const vx = cx - ax, vy = cyy - ay, vz = P[3 * c + 2] - P[3 * a + 2];
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const len = Math.hypot(nx, ny, nz) || 1, shade = 0.35 + 0.65 * Math.abs(nz / len);
    let rgb = [200, 200, 200];
    if (f) rgb = colour(f, f.perFace ? f.values[j] : (f.values[a] + f.values[b] + f.values[c]) / 3);
    const col = "rgb(" + Math.round(rgb[0] * shade) + "," + Math.round(rgb[1] * shade) + ","
      + Math.round(rgb[2] * shade) + ")";
    ctx.fillStyle = col; ctx.strokeStyle = col; ctx.beginPath();
    ctx.moveTo(W / 2 + s * ax, H / 2 - s * ay); ctx.lineTo(W / 2 + s * bx, H / 2 - s * by);
    ctx.lineTo(W / 2 + s * cx, H / 2 - s * cyy); ctx.closePath(); ctx.fill(); ctx.stroke();
  }
  lctx.clearRect(0, 0, legend.width, legend.height);
  if (f) { for (let x = 0; x < 160; x++) { const c = colour(f, f.lo + (f.hi - f.lo) * x / 159);
      lctx.fillStyle = "rgb(" + c + ")"; lctx.fillRect(x, 2, 1, 14); }
    lctx.fillStyle = "#222"; lctx.font = "11px sans-serif";
    lctx.fillText(f.lo.toPrecision(3), 164, 12); lctx.fillText(f.hi.toPrecision(3), 212, 12); }
}
select.addEventListener("change", () => { current = parseInt(select.value, 10); draw(); });
let drag = null;
canvas.addEventListener("mousedown", e => { drag = [e.clientX, e.clientY]; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", e => { if (!drag) return;
  yaw += 0.01 * (e.clientX - drag[0]); pitch += 0.01 * (e.clientY - drag[1]);
  pitch = Math.max(-1.57, Math.min(1.57, pitch)); drag = [e.clientX, e.clientY]; draw(); });
canvas.addEventListener("wheel", e => { e.preventDefault();
  zoom *= Math.exp(-0.001 * e.deltaY); draw(); }, {passive: false});
draw();
</script></body></html>
"""
