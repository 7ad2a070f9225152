// subdiv explore: the page. Every change sends the view to the server's
// endpoints (thin callers of the library); a newer change aborts the
// requests of an older one (AbortController), and the server drops a
// waiting analysis of this client once a newer one arrives (X-Explore-Seq).
"use strict";

const $ = (id) => document.getElementById(id);
const client = Math.random().toString(36).slice(2) + Date.now().toString(36);
let seq = 0;
const inflight = {};
// What the page shows now, for the browser tests and the console.
const explore = (window.explore = { seq: 0, refine: null, basis: null, analysis: null, command: null, copied: null, errors: {}, latencies: [], claims: null });

function isReal(s) {
  return /^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*(\/\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*)?$/.test(s);
}
function realValue(s) {
  const [p, q] = s.split("/");
  return q === undefined ? Number(p) : Number(p) / Number(q);
}

function view() {
  const v = { scheme: $("scheme").value, levels: $("levels").value, boundary: $("boundary").value, data: $("data").value };
  if (v.scheme === "binary") {
    v.m = $("m").value;
    v.n = $("n").value;
    v.mu = $("mu").value.trim();
  } else if (v.scheme === "ternary") {
    v.beta0 = $("beta0").value.trim();
  } else {
    v.mask = $("mask").value;
  }
  if (v.data === "csv") {
    v.csv = $("csv").value;
    v.grid = $("grid").checked;
  }
  return v;
}

function isGridView(v) {
  return v.data === "table5" || (v.data === "csv" && v.grid);
}

function showControls() {
  const s = $("scheme").value;
  document.querySelectorAll(".only").forEach((e) => (e.hidden = !e.classList.contains(s)));
  const d = $("data").value;
  document.querySelectorAll(".only-data").forEach((e) => (e.hidden = !e.classList.contains(d)));
  const g = isGridView(view());
  document.querySelectorAll(".only-grid").forEach((e) => (e.hidden = !g));
}

function clearErrors() {
  document.querySelectorAll(".err[data-for]").forEach((e) => (e.textContent = ""));
  document.querySelectorAll(".invalid").forEach((e) => e.classList.remove("invalid"));
  explore.errors = {};
}

// An error shown beside the control that caused it (or in the panel).
function showError(panel, err) {
  const field = err.field;
  const span = field && document.querySelector(`.err[data-for="${field}"]`);
  explore.errors[panel] = err;
  if (span) {
    span.textContent = err.error;
    const ctl = $(field);
    if (ctl) ctl.classList.add("invalid");
  }
  const p = $(panel + "-err");
  if (p) p.textContent = span ? "" : err.error;
}

async function post(channel, path, v, s, stale = true) {
  if (inflight[channel]) inflight[channel].abort();
  const ctl = new AbortController();
  inflight[channel] = ctl;
  const r = await fetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", "X-Explore-Client": client, "X-Explore-Seq": String(s) },
    body: JSON.stringify(v),
    signal: ctl.signal,
  });
  if (stale && s !== seq) throw new DOMException("stale", "AbortError");
  if (!r.ok) {
    let e;
    try {
      e = await r.json();
    } catch (_) {
      e = { error: `HTTP ${r.status}` };
    }
    e.status = r.status;
    throw e;
  }
  return r;
}

function update() {
  showControls();
  const v = view();
  const s = ++seq;
  explore.seq = s;
  clearErrors();
  ["curve", "basis", "analysis"].forEach((p) => ($(p + "-err").textContent = ""));
  $("status").dataset.state = "busy";
  let pending = 2;
  const done = () => {
    if (--pending === 0 && s === seq) $("status").dataset.state = Object.keys(explore.errors).length ? "error" : "idle";
  };
  const grid = isGridView(v);
  const t0 = performance.now();
  post("refine", "/api/refine", v, s)
    .then((r) => r.json())
    .then((j) => {
      explore.refine = j;
      explore.command = j.commands;
      $("cmd-refine").textContent = j.commands.refine;
      $("cmd-analyze").textContent = j.commands.analyze;
      drawRefined(j);
      // From the change to the curve drawn, in ms (the latency the docs give).
      explore.latencies.push(performance.now() - t0);
      if (grid) surface(v, s);
    })
    .catch((e) => {
      if (e.name !== "AbortError") {
        explore.refine = null;
        blank($("curve"));
        showError("curve", e);
      }
    })
    .finally(done);
  post("basis", "/api/basis", v, s)
    .then((r) => r.json())
    .then((j) => {
      explore.basis = j;
      drawBasis(j);
    })
    .catch((e) => {
      if (e.name !== "AbortError") {
        blank($("basis"));
        showError("basis", e);
      }
    })
    .finally(done);
  analyze(v, s);
  claims(v, s);
  sweepStrip(v, s);
  if (!grid) {
    $("surface").hidden = true;
    $("surface-msg").hidden = true;
  }
}

function analyze(v, s) {
  const panel = $("analysis-panel");
  panel.dataset.state = "computing";
  post("analysis", "/api/analyze", v, s)
    .then((r) => r.json())
    .then((j) => {
      explore.analysis = j.report;
      renderAnalysis(j.report);
      panel.dataset.state = "ready";
    })
    .catch((e) => {
      if (e.name === "AbortError" || e.status === 409) return;
      explore.analysis = null;
      $("analysis").tBodies[0].innerHTML = "";
      showError("analysis", e);
      panel.dataset.state = "error";
    });
}

// The bundled papers' claims that name these parameters, with the verdicts
// of `subdiv analyze --paper` (checked once by the server: the first answer
// may take a while, and a 503 is tried again).
function claims(v, s) {
  const box = $("claims-box");
  if (v.scheme === "custom") {
    box.hidden = true;
    explore.claims = null;
    return;
  }
  $("claims-state").textContent = "checking…";
  post("claims", "/api/claims", v, s)
    .then((r) => r.json())
    .then((j) => {
      explore.claims = j;
      box.hidden = j.claims.length === 0;
      $("claims-state").textContent = j.command ? `(${j.command})` : "";
      $("claims").tBodies[0].innerHTML = j.claims
        .map((c) => `<tr><td>${esc(c.id)}<br>${esc(c.where)}</td><td>${esc(c.claimed)}<br><i>${esc(c.computed)}</i></td><td>${verdict(esc(c.verdict))}</td></tr>`)
        .join("");
    })
    .catch((e) => {
      if (e.name === "AbortError" || e.status === 409) return;
      if (e.status === 503) return setTimeout(() => s === seq && claims(v, s), 2000);
      $("claims-state").textContent = e.error || String(e);
    });
}

let surfaceUrl = null;
function surface(v, s) {
  $("surface-msg").hidden = false;
  $("surface-msg").textContent = "drawing the surface…";
  post("surface", "/api/surface.png", v, s)
    .then((r) => r.blob())
    .then((b) => {
      if (surfaceUrl) URL.revokeObjectURL(surfaceUrl);
      surfaceUrl = URL.createObjectURL(b);
      $("surface").src = surfaceUrl;
      $("surface").hidden = false;
      $("surface-msg").hidden = true;
    })
    .catch((e) => {
      if (e.name === "AbortError" || e.status === 409) return;
      $("surface").hidden = true;
      $("surface-msg").textContent = e.error || String(e);
    });
}

// ---- the μ sweep strip: C^k classes along the slider -------------------

let sweepKey = null;
function sweepStrip(v, s) {
  $("sweep-box").hidden = v.scheme !== "binary";
  if (v.scheme !== "binary") return;
  const key = `${v.m},${v.n}`;
  if (key === sweepKey) return drawSweep();
  sweepKey = key;
  explore.sweep = null;
  $("sweep-info").textContent = "computing the C^k classes along the slider…";
  post("sweep", "/api/sweep", v, s, false)
    .then((r) => r.json())
    .then((j) => {
      if (`${j.m},${j.n}` !== sweepKey) return;
      explore.sweep = j;
      drawSweep();
    })
    .catch((e) => {
      if (e.name === "AbortError" || e.status === 409) return;
      sweepKey = null;
      $("sweep-info").textContent = e.error || String(e);
    });
}

// Per sample μ of the sweep: the largest k with C^k proved there (-1: none).
function sweepClasses(j) {
  const [lo, hi, step] = j.range.map(realValue);
  const n = Math.round((hi - lo) / step) + 1;
  const inside = (list, x) => list.some(([a, b]) => a - 1e-12 <= x && x <= b + 1e-12);
  const mus = [], ks = [];
  for (let i = 0; i < n; i++) {
    const mu = lo + i * step;
    let k = -1;
    for (const iv of j.intervals) if (inside(iv.proved, mu)) k = Math.max(k, iv.k);
    mus.push(mu);
    ks.push(k);
  }
  return { lo, hi, step, mus, ks };
}

const CLASS_COLORS = ["#d9d9d9", "#fde0a0", "#a6d96a", "#41ab5d", "#1d6a96", "#3f007d", "#000"];
function drawSweep() {
  const j = explore.sweep;
  const c = $("sweep");
  if (!j) return;
  const { lo, hi, step, mus, ks } = sweepClasses(j);
  const ctx = c.getContext("2d");
  const W = c.width, H = c.height;
  ctx.clearRect(0, 0, W, H);
  const X = (x) => ((x - lo) / (hi - lo)) * W;
  ctx.font = "10px sans-serif";
  ks.forEach((k, i) => {
    const a = X(mus[i] - step / 2), b = X(mus[i] + step / 2);
    ctx.fillStyle = CLASS_COLORS[Math.min(k + 1, CLASS_COLORS.length - 1)];
    ctx.fillRect(a, 0, b - a + 0.5, H);
  });
  // Labels where a class starts.
  ctx.fillStyle = "#222";
  ks.forEach((k, i) => {
    if (i === 0 || ks[i - 1] !== k) ctx.fillText(k < 0 ? "?" : `C${k}`, Math.max(1, X(mus[i] - step / 2) + 1), H - 6);
  });
  const mu = realValue($("mu").value);
  if (Number.isFinite(mu) && mu >= lo && mu <= hi) {
    ctx.fillStyle = "#b00";
    ctx.fillRect(X(mu) - 1, 0, 2, H);
  }
  c.dataset.classes = JSON.stringify(ks);
  $("sweep-info").textContent = `C^k proved at μ = ${j.range.join(":")} (${j.command})`;
}

// ---- drawing ----------------------------------------------------------

function blank(c) {
  c.getContext("2d").clearRect(0, 0, c.width, c.height);
}

function points(shape, dim, values, axis) {
  const n = shape[0];
  const out = new Array(n);
  for (let i = 0; i < n; i++) {
    out[i] = dim >= 2 ? [values[i * dim], values[i * dim + 1]] : [axis.origin + i * axis.step, values[i]];
  }
  return out;
}

function plot(canvas, series) {
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height, pad = 36;
  ctx.clearRect(0, 0, W, H);
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const s of series) for (const [x, y] of s.pts) {
    x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
  }
  if (!(x1 > x0)) { x0 -= 1; x1 += 1; }
  if (!(y1 > y0)) { y0 -= 1; y1 += 1; }
  const dy = (y1 - y0) * 0.05; y0 -= dy; y1 += dy;
  const X = (x) => pad + ((x - x0) / (x1 - x0)) * (W - 2 * pad);
  const Y = (y) => H - pad - ((y - y0) / (y1 - y0)) * (H - 2 * pad);
  ctx.strokeStyle = "#999"; ctx.lineWidth = 1;
  ctx.strokeRect(pad, pad, W - 2 * pad, H - 2 * pad);
  ctx.fillStyle = "#555"; ctx.font = "11px sans-serif";
  ctx.fillText(fmt(x0), pad, H - pad + 14);
  ctx.fillText(fmt(x1), W - pad - 40, H - pad + 14);
  ctx.fillText(fmt(y1), 2, pad + 4);
  ctx.fillText(fmt(y0), 2, H - pad);
  if (y0 < 0 && y1 > 0) {
    ctx.strokeStyle = "#ddd"; ctx.beginPath(); ctx.moveTo(pad, Y(0)); ctx.lineTo(W - pad, Y(0)); ctx.stroke();
  }
  for (const s of series) {
    ctx.strokeStyle = s.color; ctx.lineWidth = s.width; ctx.setLineDash(s.dash || []);
    ctx.beginPath();
    s.pts.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
    if (s.closed) ctx.closePath();
    ctx.stroke();
    ctx.setLineDash([]);
    if (s.dots) {
      ctx.fillStyle = s.color;
      for (const [x, y] of s.pts) { ctx.beginPath(); ctx.arc(X(x), Y(y), 3, 0, 7); ctx.fill(); }
    }
  }
  canvas.dataset.draws = String(Number(canvas.dataset.draws) + 1);
}

function fmt(x) {
  return Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-3 && x !== 0) ? x.toExponential(2) : String(+x.toFixed(3));
}

function drawRefined(j) {
  const c = $("curve");
  if (j.grid) {
    c.hidden = true;
    $("curve-info").textContent = `(${j.scheme}: grid ${j.control.shape.join("×")} → ${j.shape.join("×")}, drawn below)`;
    return;
  }
  c.hidden = false;
  const closed = j.boundary === "periodic";
  const ctrl = points(j.control.shape, j.dim, j.control.values, { origin: 0, step: 1 });
  const fine = points(j.shape, j.dim, j.values, j.axes[0]);
  plot(c, [
    { pts: ctrl, color: "#999", width: 1, dash: [4, 3], dots: true, closed },
    { pts: fine, color: "#1f5fbf", width: 2, closed },
  ]);
  c.dataset.points = String(j.shape[0]);
  $("curve-info").textContent = `(${j.scheme}, ${j.boundary}, ${j.levels} levels: ${j.control.shape[0]} → ${j.shape[0]} points)`;
}

function drawBasis(j) {
  const pts = j.x.map((x, i) => [x, j.y[i]]);
  plot($("basis"), [{ pts, color: "#7a2fb0", width: 2 }]);
  $("basis-info").textContent = `(${j.scheme}, ${j.levels} levels)`;
}

// ---- analysis ---------------------------------------------------------

function verdict(v) {
  return `<span class="verdict ${v}">${v}</span>`;
}
function esc(s) {
  return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);
}
function num(x) {
  return x === null || x === undefined ? "?" : (+x).toFixed(6);
}

// Rows of the analysis panel: each statement with what subdiv analyze says
// of it: proved, disproved, or open (neither).
function analysisRows(r) {
  const rows = [];
  rows.push(["scheme", esc(r.scheme), ""]);
  if (r.sum_rules !== undefined)
    rows.push(["sum rules", `phase sums ${esc((r.phase_sums || []).map((x) => +x.toFixed(12)).join(", "))}`, verdict(r.sum_rules ? "proved" : "disproved")]);
  if (r.generation_degree !== undefined && r.generation_degree !== null)
    rows.push(["generation", `polynomials of degree ${r.generation_degree}`, verdict("proved")]);
  if (r.reproduction_degree !== undefined && r.reproduction_degree !== null)
    rows.push(["reproduction", `polynomials of degree ${r.reproduction_degree}`, verdict("proved")]);
  const h = r.holder || {};
  const c = r.continuity || {};
  const k = c.k;
  if (k !== undefined && k !== null && k >= 0) {
    const how = c.proved_by ? `${esc(c.proved_by)}, L = ${c.L}` : `L = ${c.L} (see subdiv analyze)`;
    rows.push([`C<sup>${k}</sup>`, how, verdict("proved")]);
  } else {
    rows.push(["C<sup>0</sup>", "not proved within the budget", verdict("open")]);
  }
  const next = k === undefined || k === null || k < 0 ? 0 : k + 1;
  if (h.upper !== undefined && h.upper !== null && h.upper < next) {
    rows.push([`C<sup>${next}</sup>`, `Hölder exponent s ≤ ${num(h.upper)} &lt; ${next}`, verdict("disproved")]);
  } else {
    rows.push([`C<sup>${next}</sup>`, "neither proved nor disproved by the bounds", verdict("open")]);
  }
  if (h.lower !== undefined) {
    const exact = h.exact !== undefined && h.exact !== null;
    rows.push([
      "Hölder",
      `<span id="holder" data-lower="${h.lower}" data-upper="${h.upper}">${exact ? "s = " + esc(h.exact) : `${num(h.lower)} ≤ s ≤ ${num(h.upper)}`}</span>`,
      verdict("proved"),
    ]);
  }
  const t = r.ternary;
  if (t) {
    rows.push(["positivity", `β0 in paper 002's positivity range: ${t.beta0_in_positivity_range ? "yes" : "no"} (sufficient condition)`, verdict(t.beta0_in_positivity_range ? "proved" : "open")]);
    rows.push(["convexity", `β0 in [${(t.convexity_beta0_range || []).map(num).join(", ")}]: ${t.beta0_in_convexity_range ? "yes" : "no"} (sufficient condition)`, verdict(t.beta0_in_convexity_range ? "proved" : "open")]);
  }
  (r.notes || []).forEach((n) => rows.push(["note", esc(n), ""]));
  return rows;
}

function renderAnalysis(r) {
  const body = $("analysis").tBodies[0];
  body.innerHTML = analysisRows(r).map(([a, b, c]) => `<tr><td>${a}</td><td>${b}</td><td>${c}</td></tr>`).join("");
}

// ---- controls ---------------------------------------------------------

let scheduled = false;
function schedule() {
  if (scheduled) return;
  scheduled = true;
  queueMicrotask(() => {
    scheduled = false;
    update();
  });
}

function linkSlider(slider, text) {
  $(slider).addEventListener("input", () => {
    $(text).value = String(+Number($(slider).value).toFixed(6));
    schedule();
  });
  $(text).addEventListener("input", () => {
    const s = $(text).value;
    if (isReal(s)) $(slider).value = String(realValue(s));
    schedule();
  });
}

async function copyCommand() {
  const c = explore.command;
  if (!c) return;
  const text = `${c.refine}\n${c.analyze}`;
  explore.copied = text;
  try {
    await navigator.clipboard.writeText(text);
    $("copied").textContent = "copied";
  } catch (_) {
    const r = document.createRange();
    r.selectNodeContents($("cmd-refine"));
    getSelection().removeAllRanges();
    getSelection().addRange(r);
    $("copied").textContent = "selected (copy with Ctrl-C)";
  }
}

function download(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function init() {
  linkSlider("mu-slider", "mu");
  linkSlider("beta0-slider", "beta0");
  ["scheme", "m", "n", "levels", "boundary", "data", "grid"].forEach((id) => $(id).addEventListener("change", schedule));
  ["m", "n", "levels", "mask", "csv"].forEach((id) => $(id).addEventListener("input", schedule));
  $("copy").addEventListener("click", copyCommand);
  for (const ext of ["csv", "npy"]) {
    $(ext === "csv" ? "download" : "download-npy").addEventListener("click", () =>
      post("download", `/api/refine.${ext}`, view(), seq)
        .then((r) => r.blob())
        .then((b) => download(b, `refined.${ext}`))
        .catch((e) => e.name !== "AbortError" && showError("curve", e)),
    );
  }
  $("download-png").addEventListener("click", () => surfaceUrl && fetch(surfaceUrl).then((r) => r.blob()).then((b) => download(b, "surface.png")));
  const drop = $("csv");
  drop.addEventListener("dragover", (e) => e.preventDefault());
  drop.addEventListener("drop", (e) => {
    e.preventDefault();
    const f = e.dataTransfer.files[0];
    if (f) f.text().then((t) => { drop.value = t; $("data").value = "csv"; schedule(); });
  });
  update();
}

init();
