// The live view's page: the network's graph with a thumbnail of each group's
// activity, a group's outputs at full size, a neuron's incoming weights, the
// runtime parameters, and the run's buttons. It draws the binary frames the
// server sends (neurosim/view/frames.py describes their layout) and
// acknowledges each after drawing it, so a slow page gets fewer frames, never
// a growing queue. Plain ES module and canvas: nothing is fetched from elsewhere.

const token = new URL(import.meta.url).searchParams.get("token");
const $ = (id) => document.getElementById(id);
const HISTORY = 300;                 // values of a small vector kept for its lines

// state, also read by the tests and the benchmark (window.neurosimView)
const view = {
  info: null, status: null, selected: null, pending: null,
  thumbs: {}, outputs: {}, slices: {}, lines: {}, frames: 0, drawn: 0, latencies: [],
  lastStep: -1, lastSeq: -1, replies: [], weights: null,
};
window.neurosimView = view;

// ------------------------------------------------------------------ colours
const STOPS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];   // viridis
const LUT = new Uint8ClampedArray(256 * 4);
for (let i = 0; i < 256; i++) {
  const t = i / 255 * (STOPS.length - 1), k = Math.min(STOPS.length - 2, Math.floor(t)), f = t - k;
  for (let c = 0; c < 3; c++) LUT[4 * i + c] = STOPS[k][c] + f * (STOPS[k + 1][c] - STOPS[k][c]);
  LUT[4 * i + 3] = 255;
}
const LUT32 = new Uint32Array(LUT.buffer);   // (one RGBA word per level, in the machine's byte order)
const LINE_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"];

// ------------------------------------------------------------------ frames
function decode(buf) {
  const dv = new DataView(buf);
  const magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
  if (magic !== "NSV1") throw new Error("not a view message");
  const msg = { step: dv.getInt32(4, true), t_ms: dv.getFloat64(8, true), seq: dv.getUint32(16, true),
                flags: dv.getUint16(22, true), frames: {} };
  const n = dv.getUint16(20, true);
  let off = 24;
  for (let i = 0; i < n; i++) {
    const klen = dv.getUint16(off, true), kind = dv.getUint8(off + 2);
    const rows = dv.getUint16(off + 4, true), cols = dv.getUint16(off + 6, true);
    const depth = dv.getUint32(off + 8, true), lo = dv.getFloat32(off + 12, true), hi = dv.getFloat32(off + 16, true);
    off += 20;
    const key = new TextDecoder().decode(new Uint8Array(buf, off, klen));
    off += klen + ((4 - klen % 4) % 4);
    const nbytes = kind === 1 ? 4 * cols : rows * cols;
    const data = kind === 1 ? new Float32Array(buf.slice(off, off + nbytes)) : new Uint8Array(buf, off, nbytes);
    off += nbytes + ((4 - nbytes % 4) % 4);
    msg.frames[key] = { kind, rows, cols, depth, lo, hi, data };
  }
  return msg;
}

function fit(canvas, w, h) {     // (resizing a canvas clears it: only when it changes)
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
}

function drawHeat(canvas, f) {
  const want = canvas.want || { w: canvas.width, h: canvas.height };
  if (f.rows === 1 && want.h > 8) { fit(canvas, want.w, want.h); return drawBars(canvas, f); }
  // one canvas pixel per value; the page's CSS size scales it (no resampling here)
  fit(canvas, f.cols, f.rows);
  const img = new ImageData(f.cols, f.rows), px = new Uint32Array(img.data.buffer);
  for (let i = 0; i < f.data.length; i++) px[i] = LUT32[f.data[i]];
  canvas.getContext("2d").putImageData(img, 0, 0);
}

function drawBars(canvas, f) {
  const ctx = canvas.getContext("2d"), w = canvas.width, h = canvas.height, n = f.cols;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, w, h);
  const zero = f.hi > f.lo && f.lo < 0 && f.hi > 0 ? h * (f.hi / (f.hi - f.lo)) : h;   // the baseline at 0
  const flat = !(f.hi > f.lo) && f.hi !== 0;      // every value the same, not 0: full bars, lighter
  ctx.fillStyle = flat ? "#9aa9cf" : "#3b528b";
  for (let i = 0; i < n; i++) {
    const y = flat ? 0 : h - (f.data[i] / 255) * h;
    ctx.fillRect(i * w / n, Math.min(y, zero), Math.max(1, w / n - (n < w / 2 ? 1 : 0)), Math.abs(zero - y));
  }
}

function drawLines(canvas, key, f) {
  if (canvas.want) fit(canvas, canvas.want.w, canvas.want.h);
  const hist = view.lines[key] || (view.lines[key] = []);
  const last = hist.length ? hist[hist.length - 1] : null;
  if (!last || last.step !== view.shownStep) hist.push({ step: view.shownStep, v: Array.from(f.data) });
  while (hist.length > HISTORY) hist.shift();
  const ctx = canvas.getContext("2d"), w = canvas.width, h = canvas.height;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, w, h);
  let lo = Infinity, hi = -Infinity;
  for (const p of hist) for (const v of p.v) { if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
  const m = f.cols;
  for (let c = 0; c < m; c++) {
    ctx.strokeStyle = LINE_COLOURS[c % LINE_COLOURS.length];
    ctx.beginPath();
    hist.forEach((p, i) => {
      const x = hist.length > 1 ? i * (w - 1) / (hist.length - 1) : 0, y = h - 2 - (p.v[c] - lo) / (hi - lo) * (h - 4);
      i ? ctx.lineTo(x, y) : ctx.moveTo(x, y);
    });
    ctx.stroke();
  }
  if (!canvas.classList.contains("thumb")) {
    ctx.fillStyle = "#333"; ctx.font = "10px monospace";
    ctx.fillText(hi.toPrecision(4), 2, 10); ctx.fillText(lo.toPrecision(4), 2, h - 3);
  }
}

function draw(canvas, key, f) {
  if (f.kind === 1) drawLines(canvas, key + (canvas.classList.contains("thumb") ? "#t" : ""), f);
  else drawHeat(canvas, f);
  canvas.dataset.lo = f.lo; canvas.dataset.hi = f.hi; canvas.dataset.step = view.shownStep;
  const scale = canvas.parentElement && canvas.parentElement.querySelector(".scale");
  if (scale) scale.textContent = `min ${f.lo.toPrecision(4)} max ${f.hi.toPrecision(4)}` +
                                 (f.depth ? ` · axis 3: ${f.depth}` : "");
}

// ------------------------------------------------------------------ socket
const ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
ws.binaryType = "arraybuffer";
let nextId = 1;
function send(obj) { if (ws.readyState === 1) ws.send(JSON.stringify(obj)); }
function command(op, extra = {}) { const id = nextId++; send({ op, id, ...extra }); return id; }

ws.onmessage = (ev) => {
  if (typeof ev.data === "string") {
    const msg = JSON.parse(ev.data);
    if (msg.type === "info") build(msg);
    else if (msg.type === "status") showStatus(msg);
    else if (msg.type === "reply") onReply(msg);
    else if (msg.type === "error") say(msg.error, true);
    return;
  }
  const msg = decode(ev.data);
  if (msg.flags & 2) { drawWeights(msg); return; }
  view.frames++;
  if (view.pending === null) requestAnimationFrame(paint);
  else send({ op: "ack" });          // (superseded before it was drawn)
  view.pending = msg;
};
ws.onclose = () => { say("the run's view closed (the run has ended or its process is gone)", false);
                     $("status").dataset.closed = "1"; };

function paint() {
  const msg = view.pending;
  view.pending = null;
  if (!msg) return;
  view.shownStep = msg.step;
  for (const [key, f] of Object.entries(msg.frames)) {
    for (const c of [view.thumbs[key], view.outputs[key]]) if (c) draw(c, key, f);
  }
  view.drawn++;
  view.lastStep = msg.step;
  // step-to-screen: of a new snapshot of the newest step (not a resend, not the history)
  const fresh = !(msg.flags & 1) && msg.seq > view.lastSeq;
  const latency = fresh ? Date.now() - msg.t_ms : -1;
  view.lastSeq = Math.max(view.lastSeq, msg.seq);
  if (fresh) { view.latencies.push(latency); if (view.latencies.length > 1000) view.latencies.shift(); }
  $("status").dataset.step = msg.step;
  send({ op: "ack", latency_ms: latency });
}

// ------------------------------------------------------------------ graph
function build(info) {
  view.info = info;
  $("title").textContent = `${info.network} (${info.mode})`;
  document.title = `${info.network} — neurosim view`;
  const graph = $("graph");
  graph.innerHTML = info.svg.slice(info.svg.indexOf("<svg"));
  const overlay = document.createElement("div");
  overlay.id = "thumbs";
  graph.appendChild(overlay);
  for (const node of graph.querySelectorAll("g.node")) {
    const name = node.querySelector("title").textContent;
    const g = info.groups[name];
    if (!g) continue;
    node.dataset.group = name;
    node.addEventListener("click", () => select(name));
    const key = firstKey(name);
    if (!key) continue;
    const box = node.querySelector("path, polygon").getBBox();
    const bottom = Math.max(...Array.from(node.querySelectorAll("text"), (t) => parseFloat(t.getAttribute("y"))));
    const x = box.x + 6, y = bottom + 5, w = box.width - 12, h = box.y + box.height - y - 5;
    if (w < 8 || h < 8) continue;
    // an HTML canvas over the picture, not inside it: drawing it then repaints the
    // canvas alone, not the whole SVG
    const c = document.createElement("canvas");
    c.className = "thumb"; c.id = `thumb-${name}`; c.width = Math.round(w); c.height = Math.round(h);
    c.want = { w: c.width, h: c.height };
    c.place = { node, x, y, w, h };
    overlay.appendChild(c);
    view.thumbs[key] = c;
  }
  placeThumbs();
  new ResizeObserver(placeThumbs).observe(graph);
  subscribe();
}

function placeThumbs() {
  // the SVG's user units to the page's pixels, relative to the graph's box
  const svg = $("graph").querySelector("svg"), frame = $("graph").getBoundingClientRect();
  if (!svg) return;
  for (const c of Object.values(view.thumbs)) {
    const m = c.place.node.getScreenCTM();
    const left = m.a * c.place.x + m.c * c.place.y + m.e - frame.left + $("graph").scrollLeft;
    const top = m.b * c.place.x + m.d * c.place.y + m.f - frame.top + $("graph").scrollTop;
    Object.assign(c.style, { left: `${left}px`, top: `${top}px`, width: `${m.a * c.place.w}px`,
                             height: `${m.d * c.place.h}px` });
  }
}

function firstKey(group) {
  const outs = Object.keys(view.info.groups[group].outputs || {});
  return outs.length ? `${group}.${outs[0]}` : null;
}

function subscribe() {
  const keys = {};
  const want = (key, w, h) => {
    const k = keys[key] || (keys[key] = { w: 1, h: 1, slice: view.slices[key] ?? -1 });
    k.w = Math.max(k.w, w); k.h = Math.max(k.h, h);
  };
  for (const [key, c] of Object.entries(view.thumbs)) want(key, c.want.w, c.want.h);
  for (const [key, c] of Object.entries(view.outputs)) want(key, c.want.w, c.want.h);
  send({ op: "subscribe", keys });
}

// ------------------------------------------------------------------ detail
function select(name) {
  view.selected = name;
  for (const n of document.querySelectorAll("#graph g.node")) n.classList.toggle("selected", n.dataset.group === name);
  const g = view.info.groups[name], d = $("detail");
  d.innerHTML = "";
  const h = document.createElement("h2");
  h.textContent = `${name} — ${g.type}`;
  d.appendChild(h);
  const timing = document.createElement("p");
  timing.id = "timing"; timing.className = "hint";
  d.appendChild(timing);
  view.outputs = {};
  for (const [out, shape] of Object.entries(g.outputs)) {
    const key = `${name}.${out}`;
    const sec = document.createElement("div");
    const t = document.createElement("h3");
    t.textContent = `${out} [${shape.join("×") || "scalar"}]`;
    sec.appendChild(t);
    const c = document.createElement("canvas");
    c.className = "output"; c.id = `output-${key}`;
    const n = shape.reduce((a, b) => a * b, 1);
    const small = shape.length <= 1 && n <= 16;
    c.width = 400;
    c.height = small ? 120 : shape.length === 1 ? 100 : Math.max(40, Math.min(400, Math.round(400 * shape[0] / shape[1])));
    c.want = { w: c.width, h: c.height };
    c.style.height = `${c.height}px`;
    c.addEventListener("click", (ev) => clickNeuron(name, key, shape, c, ev));
    sec.appendChild(c);
    const scale = document.createElement("div");
    scale.className = "scale";
    sec.appendChild(scale);
    if (shape.length === 3) {       // a slider over the third axis (−1: the maximum over it)
      const s = document.createElement("input");
      s.type = "range"; s.min = -1; s.max = shape[2] - 1; s.value = view.slices[key] ?? -1; s.id = `slice-${key}`;
      const lab = document.createElement("label");
      lab.textContent = "axis 3 (−1: max) ";
      lab.appendChild(s);
      s.addEventListener("input", () => { view.slices[key] = parseInt(s.value, 10); subscribe(); });
      sec.appendChild(lab);
    }
    d.appendChild(sec);
    view.outputs[key] = c;
  }
  const w = document.createElement("div");
  w.id = "weights";
  d.appendChild(w);
  d.appendChild(paramsPanel(name, g));
  subscribe();
}

function clickNeuron(group, key, shape, canvas, ev) {
  const r = canvas.getBoundingClientRect();
  const fx = (ev.clientX - r.left) / r.width, fy = (ev.clientY - r.top) / r.height;
  let neuron;
  if (shape.length <= 1) neuron = Math.floor(fx * (shape[0] || 1));
  else {
    const row = Math.min(shape[0] - 1, Math.floor(fy * shape[0])), col = Math.min(shape[1] - 1, Math.floor(fx * shape[1]));
    neuron = row * shape[1] + col;
    if (shape.length === 3) neuron = neuron * shape[2] + Math.max(0, view.slices[key] ?? 0);
  }
  view.weights = { group, neuron, links: null };
  command("weights", { group, neuron });
}

function drawWeights(msg) {
  const panel = $("weights");
  if (!panel || !view.weights) return;
  panel.innerHTML = "";
  const h = document.createElement("h3");
  h.textContent = `weights onto ${view.weights.group}[${view.weights.neuron}]`;
  panel.appendChild(h);
  for (const [key, f] of Object.entries(msg.frames)) {
    const link = (view.weights.links || []).find((l) => l.key === key);
    const lab = document.createElement("div");
    lab.className = "scale";
    lab.textContent = `${link ? link.label : key} [${link ? link.shape.join("×") : ""}] min ${f.lo.toPrecision(4)} max ${f.hi.toPrecision(4)}`;
    const c = document.createElement("canvas");
    c.className = "weights"; c.id = `weights-${key}`;
    c.width = 200; c.height = f.rows === 1 ? 60 : Math.max(20, Math.min(200, Math.round(200 * f.rows / f.cols)));
    c.want = { w: c.width, h: c.height };
    c.style.height = `${c.height}px`;
    drawHeat(c, f);
    panel.appendChild(c);
    panel.appendChild(lab);
  }
  view.weights.drawn = Object.keys(msg.frames).length;
}

function paramsPanel(group, g) {
  const box = document.createElement("div");
  box.className = "params";
  const h = document.createElement("h3");
  h.textContent = "parameters";
  box.appendChild(h);
  for (const p of g.params) {
    const lab = document.createElement("label");
    const title = `${p.name}${p.unit ? ` (${p.unit})` : ""}`;
    lab.title = `${p.doc || ""} — ${p.expects}`;
    if (!p.runtime || view.info.mode === "replay") {
      lab.className = "fixed";
      lab.textContent = `${title} = ${JSON.stringify(p.value)}`;
      box.appendChild(lab);
      continue;
    }
    lab.append(`${title} `);
    let input;
    if (p.type === "bool") {
      input = document.createElement("input"); input.type = "checkbox"; input.checked = !!p.value;
    } else if (p.choices) {
      input = document.createElement("select");
      for (const c of p.choices) { const o = document.createElement("option"); o.textContent = c; input.appendChild(o); }
      input.value = p.value;
    } else if ((p.type === "float" || p.type === "int") && p.low !== null && p.high !== null) {
      input = document.createElement("input"); input.type = "range";
      input.min = p.low; input.max = p.high; input.step = p.type === "int" ? 1 : (p.high - p.low) / 200; input.value = p.value;
    } else {
      input = document.createElement("input"); input.type = "text"; input.size = 8; input.value = p.value;
    }
    input.id = `param-${group}-${p.name}`;
    const shown = document.createElement("output");
    shown.textContent = ` ${p.value}`;
    const refused = document.createElement("span");
    refused.className = "refused";
    input.addEventListener("change", () => {
      const value = p.type === "bool" ? String(input.checked) : String(input.value);
      const id = command("param", { group, name: p.name, value });
      view.replies[id] = (msg) => {
        if (msg.ok) { shown.textContent = ` ${msg.value} (from step ${msg.from_step})`; refused.textContent = ""; }
        else refused.textContent = msg.error;
      };
    });
    lab.append(input, shown, refused);
    box.appendChild(lab);
  }
  return box;
}

// ------------------------------------------------------------------ bar
function say(text, error) {
  const m = $("message");
  m.textContent = text;
  m.className = error ? "error" : "";
}

function onReply(msg) {
  const cb = view.replies[msg.id];
  if (cb) { delete view.replies[msg.id]; cb(msg); return; }
  if (msg.op === "weights" && msg.ok && view.weights) view.weights.links = msg.links;
  if (!msg.ok) say(msg.error, true);
  else if (msg.op === "save") say(`saved at step ${msg.step} to ${msg.saved}`, false);
  else if (msg.op === "step" || msg.op === "pause") say(`paused at step ${msg.step}`, false);
  else if (msg.op === "run") say("running", false);
}

function showStatus(st) {
  view.status = st;
  const med = view.latencies.length ? [...view.latencies].sort((a, b) => a - b)[view.latencies.length >> 1] : null;
  const total = st.steps ? ` of ${st.steps}` : "";
  $("status").textContent = `step ${st.step}${total} · ${st.rate} steps/s · ${st.paused ? "paused" : st.ended ? `ended (${st.ended})` : "running"}` +
    (med !== null ? ` · ${Math.round(med)} ms to screen` : "");
  $("status").dataset.paused = st.paused ? "1" : "0";
  $("status").dataset.run_step = st.step;
  const slider = $("time");
  if (st.ring > 0 && document.activeElement !== slider) {
    slider.max = st.ring - 1;
    slider.value = st.viewing === null ? st.ring - 1 : st.viewing;
  }
  const t = $("timing");
  if (t && view.selected && st.timings_us) {
    const us = st.timings_us[view.selected];
    t.textContent = us !== undefined && us !== null ? `${us} µs per call` : "";
  }
}

$("pause").onclick = () => command("pause");
$("step").onclick = () => command("step");
$("run").onclick = () => command("run");
$("save").onclick = () => command("save");
$("live").onclick = () => command("live");
$("time").addEventListener("input", () => command("seek", { index: parseInt($("time").value, 10) }));
view.command = command;   // (the tests send commands the page has no control for)
