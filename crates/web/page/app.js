// The teleop assist page: the camera with what the server drew for it, the operator's click,
// the estimate, the plan previewed from above, Confirm, Stop and the deadman's heartbeat.
"use strict";

const token = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);
const view = $("view");
const viewCtx = view.getContext("2d");
const topCanvas = $("top");
const topCtx = topCanvas.getContext("2d");

let socket = null;
let held = false;
let lastFrame = null; // { bitmap, header }
let decoding = false;
let queued = null;
let drawn = 0;
let fpsSince = performance.now();
let clickedAt = null; // { u, v, t }
let sawMeasuring = false;

function send(message) {
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message));
}

function badge(id, text, kind) {
  const el = $(id);
  el.textContent = text;
  el.className = "badge" + (kind ? " " + kind : "");
}

// The deadman: the Hold button pressed, or the space bar held. Released on leaving the page.
function setHeld(value) {
  if (held === value) return;
  held = value;
  $("hold").classList.toggle("held", held);
  send({ type: "heartbeat", held });
}
const hold = $("hold");
hold.addEventListener("pointerdown", (e) => { hold.setPointerCapture(e.pointerId); setHeld(true); });
for (const ev of ["pointerup", "pointercancel", "lostpointercapture"]) hold.addEventListener(ev, () => setHeld(false));
window.addEventListener("keydown", (e) => { if (e.code === "Space") { e.preventDefault(); setHeld(true); } }, true);
window.addEventListener("keyup", (e) => { if (e.code === "Space") { e.preventDefault(); setHeld(false); } }, true);
window.addEventListener("blur", () => setHeld(false));
document.addEventListener("visibilitychange", () => { if (document.hidden) setHeld(false); });
setInterval(() => send({ type: "heartbeat", held }), 100);

$("confirm").addEventListener("click", () => send({ type: "confirm" }));
$("stop").addEventListener("click", () => send({ type: "stop" }));
$("take").addEventListener("click", () => send({ type: "take" }));
$("depth").addEventListener("change", (e) => send({ type: "view", depth: e.target.checked }));

view.addEventListener("click", (e) => {
  const r = view.getBoundingClientRect();
  const u = ((e.clientX - r.left) * view.width) / r.width;
  const v = ((e.clientY - r.top) * view.height) / r.height;
  clickedAt = { u, v, t: performance.now() };
  sawMeasuring = false;
  send({ type: "click", u, v });
  drawView();
});

function line(ctx, a, b, colour, width) {
  ctx.strokeStyle = colour;
  ctx.lineWidth = width;
  ctx.beginPath();
  ctx.moveTo(a[0], a[1]);
  ctx.lineTo(b[0], b[1]);
  ctx.stroke();
}

const clawColours = { "pre-insert": "#bbbbbb", insertion: "#30e040", lift: "#3090ff" };

function drawView() {
  if (!lastFrame) return;
  const { bitmap, header } = lastFrame;
  if (view.width !== header.width || view.height !== header.height) {
    view.width = header.width;
    view.height = header.height;
  }
  viewCtx.drawImage(bitmap, 0, 0, view.width, view.height);
  const o = header.overlay || {};
  for (const s of o.rungs || []) line(viewCtx, s.a, s.b, s.label === "target" ? "#ff9a00" : "#ffe030", s.label === "target" ? 4 : 2);
  if (o.estimate) {
    line(viewCtx, o.estimate.a, o.estimate.b, "#00e5ff", 3);
    viewCtx.fillStyle = "#00e5ff";
    viewCtx.font = "bold 18px sans-serif";
    viewCtx.fillText(o.estimate.label, o.estimate.b[0] + 6, o.estimate.b[1]);
  }
  for (const s of o.claw || []) {
    const c = clawColours[s.label] || "#fff";
    line(viewCtx, s.a, s.b, c, 3);
    viewCtx.fillStyle = c;
    viewCtx.beginPath();
    viewCtx.arc(s.a[0], s.a[1], 5, 0, 2 * Math.PI);
    viewCtx.fill();
  }
  if (clickedAt && !clickedAt.measured) {
    viewCtx.strokeStyle = "#ff40ff";
    viewCtx.lineWidth = 2;
    viewCtx.beginPath();
    viewCtx.arc(clickedAt.u, clickedAt.v, 10, 0, 2 * Math.PI);
    viewCtx.stroke();
  }
}

async function showFrame(data) {
  const n = new DataView(data).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(data, 4, n)));
  const bitmap = await createImageBitmap(new Blob([new Uint8Array(data, 4 + n)], { type: "image/jpeg" }));
  if (lastFrame) lastFrame.bitmap.close();
  lastFrame = { bitmap, header };
  drawView();
  view.dataset.seq = String(header.seq);
  drawn += 1;
  send({ type: "shown", seq: header.seq });
}

// Frames are decoded one at a time; while one decodes only the newest waits.
async function onFrame(data) {
  if (decoding) { queued = data; return; }
  decoding = true;
  try {
    let next = data;
    while (next) {
      queued = null;
      await showFrame(next);
      next = queued;
    }
  } finally {
    decoding = false;
  }
}

setInterval(() => {
  const now = performance.now();
  const fps = (drawn * 1000) / (now - fpsSince);
  badge("fps", fps.toFixed(1) + " fps");
  if (drawn > 0) send({ type: "fps", fps });
  drawn = 0;
  fpsSince = now;
}, 2000);

const mm = (x, digits = 2) => (x === null || x === undefined || !isFinite(x) ? "–" : x.toFixed(digits) + " mm");

function showEstimate(e) {
  const table = $("estimate");
  if (!e) {
    table.dataset.diameterMm = "";
    table.dataset.complete = "false";
    for (const id of ["diameter", "frames", "point", "edge", "weights", "where"]) $(id).textContent = "–";
    return;
  }
  table.dataset.diameterMm = e.diameter_mm.toFixed(3);
  table.dataset.complete = String(e.complete);
  $("diameter").textContent = `${e.diameter_mm.toFixed(2)} ± ${e.diameter_std_mm.toFixed(2)} mm`;
  $("frames").textContent = `${e.frames} of ${e.frames_wanted}` + (e.complete ? "" : " (measuring)");
  const m = (s) => (s ? `${mm(s.mean_mm)} ± ${s.std_mm.toFixed(2)} (${s.frames})` : "–");
  $("point").textContent = m(e.point);
  $("edge").textContent = m(e.edge);
  $("weights").textContent = `${e.weight_point.toFixed(2)}, ${e.weight_edge.toFixed(2)}`;
  $("where").textContent = `${e.range_m.toFixed(3)} m; ${e.centre.map((x) => x.toFixed(3)).join(" ")}`;
}

// The top view: odom x up the canvas, y to the left, equal scales, fitted to what is shown.
function drawTop(m) {
  const w = topCanvas.width, h = topCanvas.height;
  topCtx.fillStyle = "#1a1a1a";
  topCtx.fillRect(0, 0, w, h);
  const pts = [[m.top.robot[0], m.top.robot[1]], ...m.top.trail];
  if (m.top.rung) pts.push(...m.top.rung);
  if (m.plan) pts.push(...m.plan.base_path, ...m.plan.claw);
  let [xmin, xmax, ymin, ymax] = [Infinity, -Infinity, Infinity, -Infinity];
  for (const [x, y] of pts) { xmin = Math.min(xmin, x); xmax = Math.max(xmax, x); ymin = Math.min(ymin, y); ymax = Math.max(ymax, y); }
  const span = Math.max(xmax - xmin, ymax - ymin, 1.5) * 1.3;
  const cx = (xmin + xmax) / 2, cy = (ymin + ymax) / 2;
  const s = w / span;
  const px = ([x, y]) => [w / 2 - (y - cy) * s, h / 2 - (x - cx) * s];
  topCtx.strokeStyle = "#333";
  topCtx.lineWidth = 1;
  for (let g = Math.floor((cx - span) / 0.5) * 0.5; g < cx + span; g += 0.5) line(topCtx, px([g, cy - span]), px([g, cy + span]), "#333", 1);
  for (let g = Math.floor((cy - span) / 0.5) * 0.5; g < cy + span; g += 0.5) line(topCtx, px([cx - span, g]), px([cx + span, g]), "#333", 1);
  const path = (points, colour, width, dash) => {
    if (points.length < 2) return;
    topCtx.setLineDash(dash || []);
    topCtx.strokeStyle = colour;
    topCtx.lineWidth = width;
    topCtx.beginPath();
    points.forEach((p, i) => { const [a, b] = px(p); if (i === 0) topCtx.moveTo(a, b); else topCtx.lineTo(a, b); });
    topCtx.stroke();
    topCtx.setLineDash([]);
  };
  path(m.top.trail, "#888", 2);
  if (m.plan) {
    path(m.plan.base_path, "#00e5ff", 2, [6, 4]);
    for (const [i, c] of m.plan.claw.entries()) {
      const [a, b] = px(c);
      topCtx.fillStyle = ["#bbbbbb", "#30e040", "#3090ff"][i] || "#fff";
      topCtx.beginPath();
      topCtx.arc(a, b, 4, 0, 2 * Math.PI);
      topCtx.fill();
    }
  }
  if (m.top.rung) path(m.top.rung, "#ffe030", 5);
  const [x, y, th] = m.top.robot;
  const nose = px([x + 0.25 * Math.cos(th), y + 0.25 * Math.sin(th)]);
  const left = px([x - 0.15 * Math.cos(th) - 0.15 * Math.sin(th), y - 0.15 * Math.sin(th) + 0.15 * Math.cos(th)]);
  const right = px([x - 0.15 * Math.cos(th) + 0.15 * Math.sin(th), y - 0.15 * Math.sin(th) - 0.15 * Math.cos(th)]);
  topCtx.fillStyle = "#e040e0";
  topCtx.beginPath();
  topCtx.moveTo(...nose);
  topCtx.lineTo(...left);
  topCtx.lineTo(...right);
  topCtx.closePath();
  topCtx.fill();
}

// A notice (a refused request) shows for five seconds.
let noticeTimer = null;
function showNotice(text) {
  $("notice").textContent = text;
  clearTimeout(noticeTimer);
  noticeTimer = setTimeout(() => { $("notice").textContent = ""; }, 5000);
}

function showStatus(s) {
  const m = s.mission;
  const operator = s.role === "operator";
  document.body.classList.toggle("view-only", !operator);
  if (operator) badge("role", "you hold control", "good");
  else badge("role", s.control_free ? "view only: control is free" : "view only: another page holds control", "bad");
  $("take").hidden = operator || !s.control_free;
  $("deadman").dataset.held = String(s.deadman);
  $("deadman").textContent = s.deadman ? "deadman held: the robot may move" : "deadman released: the robot does not move";
  if (!m) return;
  const phase = $("phase");
  phase.textContent = m.phase;
  phase.dataset.phase = m.phase;
  $("motion").textContent = m.motion ? `(${m.motion})` : "";
  $("progress").value = m.progress;
  $("message").textContent = m.message;
  $("confirm").disabled = !(operator && m.phase === "waiting for confirmation");
  showEstimate(m.estimate);
  $("plan").textContent = m.plan
    ? `plan (${m.plan.motion}): ${m.plan.total_s.toFixed(1)} s of motion, base goal ${m.plan.goal[0].toFixed(2)} ${m.plan.goal[1].toFixed(2)} m, claw margin ${m.plan.lateral_margin_mm.toFixed(1)} mm`
    : "";
  const verdict = $("verdict");
  verdict.dataset.success = m.verdict ? String(m.verdict.success) : "";
  verdict.textContent = m.verdict ? (m.verdict.success ? "judged: hooked — " : "judged: failed — ") + m.verdict.detail : "";
  drawTop(m);
  if (clickedAt && m.phase === "measuring") sawMeasuring = true;
  // The click's marker gives way to the measured axis.
  if (clickedAt && sawMeasuring && m.estimate && m.estimate.complete) clickedAt.measured = true;
  if (operator && clickedAt && sawMeasuring && m.estimate && clickedAt.t !== null) {
    const t0 = clickedAt.t;
    clickedAt.t = null;
    requestAnimationFrame(() => send({ type: "click_to_estimate", ms: performance.now() - t0 }));
  }
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  socket = new WebSocket(`${scheme}://${location.host}/ws?token=${encodeURIComponent(token)}`);
  socket.binaryType = "arraybuffer";
  socket.onopen = () => badge("connection", "connected", "good");
  socket.onclose = () => {
    badge("connection", "connection lost: the robot stops; reload to reconnect", "bad");
    badge("role", "no control", "bad");
    $("confirm").disabled = true;
  };
  socket.onmessage = (ev) => {
    if (typeof ev.data === "string") {
      const m = JSON.parse(ev.data);
      if (m.type === "status") showStatus(m);
      else if (m.type === "notice") showNotice(m.text);
    } else {
      onFrame(ev.data);
    }
  };
}

connect();
