// SPDX-License-Identifier: MIT
// The live map page: one HTML file, its script and style inline (nothing is fetched from
// elsewhere, so it works on a building's closed network). The server writes the floor and the
// recent positions into it (map_server.cpp), then it listens to /events; each device gets a colour, a dot at its position, the 95 % ellipse of its covariance
// (chi-square 5.991 with 2 degrees of freedom, times the message's ellipse scale: the calibrated ellipse where the
// service calibrates) and a trail of its last 100 positions.
#include "csipos/live/map_server.h"

namespace csipos::live {

const char* map_page_html() {
  return R"html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>csipos live map</title>
<style>
  body { margin: 0; font: 14px sans-serif; background: #fafafa; color: #222; }
  header { padding: 8px 12px; background: #263238; color: #eceff1; }
  header b { margin-right: 1em; }
  #status { float: right; }
  canvas { display: block; margin: 8px auto; background: #fff; box-shadow: 0 1px 3px #0003; }
  #devices { text-align: center; }
  #devices span { display: inline-block; margin: 0 0.8em; }
</style>
</head>
<body>
<header><b id="site">csipos</b> live positions<span id="status">connecting</span></header>
<canvas id="map" width="800" height="600"></canvas>
<div id="devices"></div>
<script>
"use strict";
const colours = ["#d32f2f", "#1976d2", "#388e3c", "#f57c00", "#7b1fa2", "#0097a7", "#5d4037", "#c2185b"];
const canvas = document.getElementById("map"), ctx = canvas.getContext("2d");
// The server writes the floor and every device's recent positions in here, so the page is drawn
// the moment it loads; the event stream then brings what is new.
const site = /*SITE*/{site: "", aps: [], area_min_m: [], area_max_m: []};
const recent = /*RECENT*/[];
const devices = new Map();  // name -> {colour, trail: [[x, y]], last}
let received = 0;

function bounds() {
  if (site.area_min_m.length >= 2) return [site.area_min_m[0], site.area_min_m[1], site.area_max_m[0], site.area_max_m[1]];
  let b = [Infinity, Infinity, -Infinity, -Infinity];
  for (const d of devices.values()) for (const [x, y] of d.trail) b = [Math.min(b[0], x), Math.min(b[1], y), Math.max(b[2], x), Math.max(b[3], y)];
  for (const ap of site.aps) if (ap.position_m) {
    const [x, y] = ap.position_m; b = [Math.min(b[0], x), Math.min(b[1], y), Math.max(b[2], x), Math.max(b[3], y)];
  }
  return isFinite(b[0]) ? b : [0, 0, 5, 5];
}

function draw() {
  let [x0, y0, x1, y1] = bounds();
  for (const ap of site.aps) if (ap.position_m) {  // keep the APs in view
    x0 = Math.min(x0, ap.position_m[0]); y0 = Math.min(y0, ap.position_m[1]);
    x1 = Math.max(x1, ap.position_m[0]); y1 = Math.max(y1, ap.position_m[1]);
  }
  const pad = 0.5, w = canvas.width, h = canvas.height;
  const scale = Math.min((w - 40) / (x1 - x0 + 2 * pad), (h - 40) / (y1 - y0 + 2 * pad));
  const left = (w - (x1 - x0 + 2 * pad) * scale) / 2, bottom = h - (h - (y1 - y0 + 2 * pad) * scale) / 2;  // centred
  const px = x => left + (x - x0 + pad) * scale, py = y => bottom - (y - y0 + pad) * scale;  // y up
  ctx.clearRect(0, 0, w, h);
  ctx.strokeStyle = "#e0e0e0"; ctx.lineWidth = 1; ctx.fillStyle = "#9e9e9e"; ctx.font = "11px sans-serif";
  for (let x = Math.ceil((x0 - pad) * 2) / 2; x <= x1 + pad; x += 0.5) {
    ctx.beginPath(); ctx.moveTo(px(x), py(y0 - pad)); ctx.lineTo(px(x), py(y1 + pad)); ctx.stroke();
    if (Math.abs(x - Math.round(x)) < 1e-9) ctx.fillText(x.toFixed(0) + " m", px(x) + 2, py(y0 - pad) - 4);
  }
  for (let y = Math.ceil((y0 - pad) * 2) / 2; y <= y1 + pad; y += 0.5) {
    ctx.beginPath(); ctx.moveTo(px(x0 - pad), py(y)); ctx.lineTo(px(x1 + pad), py(y)); ctx.stroke();
  }
  if (site.area_min_m.length >= 2) {
    ctx.strokeStyle = "#607d8b"; ctx.lineWidth = 2; ctx.setLineDash([6, 4]);
    ctx.strokeRect(px(site.area_min_m[0]), py(site.area_max_m[1]), (site.area_max_m[0] - site.area_min_m[0]) * scale,
                   (site.area_max_m[1] - site.area_min_m[1]) * scale);
    ctx.setLineDash([]);
  }
  for (const ap of site.aps) if (ap.position_m) {
    const x = px(ap.position_m[0]), y = py(ap.position_m[1]);
    ctx.fillStyle = "#263238";
    ctx.beginPath(); ctx.moveTo(x, y - 9); ctx.lineTo(x - 8, y + 6); ctx.lineTo(x + 8, y + 6); ctx.closePath(); ctx.fill();
    ctx.font = "bold 12px sans-serif"; ctx.fillText(ap.name, x + 10, y + 4);
  }
  for (const d of devices.values()) {
    ctx.strokeStyle = d.colour; ctx.lineWidth = 2; ctx.globalAlpha = 0.5;
    ctx.beginPath();
    d.trail.forEach(([x, y], i) => i ? ctx.lineTo(px(x), py(y)) : ctx.moveTo(px(x), py(y)));
    ctx.stroke(); ctx.globalAlpha = 1;
    const p = d.last, [x, y] = p.position, c = p.covariance, n = p.position.length;
    // 95 % ellipse of the x-y block of the covariance: eigenvalues and the major axis' angle. The
    // message's ellipse scale makes it the calibrated one where the service calibrates.
    const a = c[0], b = c[1], e = c[n + 1], mid = (a + e) / 2, r = Math.sqrt(((a - e) / 2) ** 2 + b * b);
    const l1 = Math.max(mid + r, 0), l2 = Math.max(mid - r, 0), angle = 0.5 * Math.atan2(2 * b, a - e);
    const q = 5.991 * ellipse95(p);
    ctx.fillStyle = d.colour; ctx.globalAlpha = 0.15;
    ctx.beginPath(); ctx.ellipse(px(x), py(y), Math.sqrt(q * l1) * scale, Math.sqrt(q * l2) * scale, -angle, 0, 2 * Math.PI);
    ctx.fill(); ctx.globalAlpha = 0.6; ctx.lineWidth = 1; ctx.stroke(); ctx.globalAlpha = 1;
    ctx.beginPath(); ctx.arc(px(x), py(y), 6, 0, 2 * Math.PI); ctx.fill();
  }
  // Names as text, never as HTML.
  const list = document.getElementById("devices");
  list.replaceChildren(...[...devices].map(([name, d]) => {
    const span = document.createElement("span");
    span.style.color = d.colour;
    span.textContent = `\u25cf ${name}: (${d.last.position.map(v => v.toFixed(2)).join(", ")}) m, ` +
                       `${d.last.aps.length} AP${d.last.aps.length === 1 ? "" : "s"}, ` +
                       (d.last.covariance_kind === "calibrated" ? "calibrated 95 % ellipse" : "95 % ellipse of its " + (d.last.covariance_kind || "fused") + " covariance");
    span.dataset.ellipse = d.last.covariance_kind || "fused";
    span.dataset.ellipse95Scale = ellipse95(d.last);
    return span;
  }));
  document.getElementById("status").textContent = `${devices.size} device${devices.size === 1 ? "" : "s"}, ${received} positions`;
  document.body.dataset.devices = devices.size;
  document.body.dataset.positions = received;
}

// At most 20 redraws a second however fast positions come (a timer, not animation frames, so
// a page in the background or headless is drawn too).
// The factor on the covariance's Gaussian 95 % ellipse that makes it the stated one (1 where the
// message has none: an older service).
function ellipse95(p) { return p.ellipse_scales && p.ellipse_scales.length === 3 ? p.ellipse_scales[2] : 1; }

let scheduled = false;
function redraw() { if (!scheduled) { scheduled = true; setTimeout(() => { scheduled = false; draw(); }, 50); } }

function add(p) {
  let d = devices.get(p.device);
  if (!d) devices.set(p.device, d = {colour: colours[devices.size % colours.length], trail: []});
  d.last = p; d.trail.push(p.position.slice(0, 2)); if (d.trail.length > 100) d.trail.shift();
  received++;
}

document.getElementById("site").textContent = site.site;
recent.forEach(add);
draw();
const events = new EventSource("/events?since=now");
events.onopen = () => draw();
events.onmessage = m => { add(JSON.parse(m.data)); redraw(); };
events.onerror = () => { document.getElementById("status").textContent = "reconnecting"; };
</script>
</body>
</html>
)html";
}

}  // namespace csipos::live
