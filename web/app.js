// The page: two cases side by side, each stepped in its own Web Worker (worker.js); this
// thread only draws the frames they post. The main thread's own wasm instance serves the
// test and benchmark hooks (`digest`, `time`).
import init, { digestAfter } from "./pkg/shearband_wasm.js";

const $ = (id) => document.getElementById(id);
const FIELDS = {
  dT: { lo: 0, hi: 250, unit: "K", name: "ΔT" },
  ebar: { lo: 0, hi: 0.3, unit: "–", name: "ε̄p" },
  rate: { lo: 0, hi: 1e5, unit: "1/s", name: "ε̄̇p" },
  mises: { lo: 0, hi: 2500, unit: "MPa", name: "σ_vM" },
  state: { lo: 0, hi: 2, unit: "0 solid, 1 fluid, 2 cleaved", name: "state" },
};
const PANELS = ["A", "B"];
const panels = {};

function colour(f) {
  const s = [[49, 54, 149], [116, 173, 209], [254, 224, 144], [244, 109, 67], [165, 0, 38]];
  f = Math.min(1, Math.max(0, f));
  const x = f * 4, i = Math.min(3, Math.floor(x)), u = x - i;
  return s[i].map((c, k) => Math.round(c * (1 - u) + s[i + 1][k] * u));
}

// the colour map as 256 ready-made fill styles (building a style string per cell per frame
// kept the drawing thread busy enough to slow both workers)
const LUT = Array.from({ length: 256 }, (_, k) => { const c = colour(k / 255); return `rgb(${c[0]},${c[1]},${c[2]})`; });
const DRAW_MS = 250; // redraw a panel at most this often while it runs

function caseOf(id) {
  const [spacing, refine] = $("spacing").value.split("r").map(Number);
  return {
    preset: $("preset").value,
    velocity: Number($("velocity" + id).value),
    spacing,
    refine,
    loading: $("loading" + id).value,
    endUs: Number($("end").value),
    field: $("field").value,
  };
}

function start(id, play) {
  const p = panels[id];
  p.gen += 1; // frames of an earlier case still on their way are dropped (onFrame)
  p.case = caseOf(id);
  p.history = [];
  p.frame = null;
  p.size = null;
  p.done = false;
  p.drawn = 0;
  document.body.dataset["done" + id] = "";
  document.body.dataset.done = "";
  p.worker.postMessage({ type: "start", play, gen: p.gen, ...p.case });
}

function drawBar(id, fr) {
  const b = $("bar" + id).getContext("2d"), H = $("bar" + id).height;
  b.fillStyle = "#fff"; b.fillRect(0, 0, 84, H);
  const top = 36, h = H - 70;
  for (let y = 0; y < h; y++) {
    b.fillStyle = LUT[Math.floor((1 - y / h) * 255.999)]; b.fillRect(6, top + y, 18, 1);
  }
  b.strokeStyle = "#000"; b.strokeRect(6, top, 18, h);
  b.fillStyle = "#000"; b.font = "12px sans-serif";
  b.fillText(fr.name, 4, 14);
  b.fillText(fr.unit.length > 6 ? "" : `(${fr.unit})`, 4, 28);
  for (let k = 0; k <= 4; k++) {
    const v = fr.lo + (fr.hi - fr.lo) * (1 - k / 4);
    const txt = Math.abs(v) >= 1e4 ? v.toExponential(0) : String(+v.toFixed(3));
    b.fillText(txt, 28, top + (k * h) / 4 + 4);
  }
  if (fr.unit.length > 6) { b.font = "10px sans-serif"; b.fillText("0 solid", 2, H - 24); b.fillText("1 fluid", 2, H - 13); b.fillText("2 cleaved (black)", 2, H - 2); }
}

function draw(id) {
  const p = panels[id], m = p.frame;
  if (!m || !p.size) return;
  const cv = $("plate" + id), g = cv.getContext("2d");
  const [L, H] = m.plate;
  const s = Math.min(cv.width / L, cv.height / H);
  g.fillStyle = "#fff"; g.fillRect(0, 0, cv.width, cv.height);
  const fr = FIELDS[m.field];
  const pos = m.pos, f = m.f, st = m.st, size = p.size;
  for (let i = 0; i < size.length; i++) {
    const w = size[i] * s + 0.5;
    if (st[i] >= 2) {
      g.fillStyle = "#000"; // a cleaved (eroded) cell: the crack
    } else {
      const u = (f[i] - fr.lo) / (fr.hi - fr.lo);
      g.fillStyle = LUT[u > 0 ? (u < 1 ? Math.floor(u * 255.999) : 255) : 0];
    }
    g.fillRect(pos[2 * i] * s - w / 2, cv.height - pos[2 * i + 1] * s - w / 2, w, w);
  }
  g.strokeStyle = "#000"; g.lineWidth = 2;
  for (let k = 0; k < m.slots.length; k += 5) {
    g.beginPath(); g.moveTo(m.slots[k] * s, cv.height - m.slots[k + 1] * s); g.lineTo(m.slots[k + 2] * s, cv.height - m.slots[k + 3] * s); g.stroke();
  }
  if (m.band > 0) {
    g.strokeStyle = "#0a0"; g.lineWidth = 2; g.beginPath(); g.arc(m.tip[0] * s, cv.height - m.tip[1] * s, 6, 0, 2 * Math.PI); g.stroke();
  }
  drawBar(id, fr);
  $("status" + id).textContent = `${m.label}, ${p.case.loading}: t = ${m.t.toFixed(2)} of ${m.end.toFixed(0)} us, ${m.steps} steps, ${m.particles} particles, band ${m.band.toFixed(1)} mm at ${m.speed.toFixed(0)} m/s, peak T ${m.peakT.toFixed(0)} K, ${(m.wallMs / 1000).toFixed(1)} s`;
  $("outcome" + id).textContent = m.outcome;
  $("decided" + id).textContent = m.decidedAt >= 0 ? `(decided at ${m.decidedAt.toFixed(1)} us)` : (m.done ? `(at the end, ${m.end.toFixed(0)} us)` : "");
}

function drawPlot() {
  const p = $("plot").getContext("2d"), W = $("plot").width, Hh = $("plot").height;
  p.fillStyle = "#fff"; p.fillRect(0, 0, W, Hh); p.strokeStyle = "#888"; p.setLineDash([]); p.strokeRect(40, 10, W - 50, Hh - 40);
  const tmax = Number($("end").value), lmax = 60;
  const cols = { A: "#1f77b4", B: "#d62728" };
  for (const id of PANELS) {
    const h = panels[id].history;
    p.strokeStyle = cols[id]; p.setLineDash(id === "A" ? [] : [6, 4]); p.lineWidth = 2; p.beginPath();
    h.forEach((q, i) => { const x = 40 + (q[0] / tmax) * (W - 50), y = Hh - 30 - (Math.min(q[1], lmax) / lmax) * (Hh - 40); if (i) p.lineTo(x, y); else p.moveTo(x, y); });
    p.stroke();
  }
  p.setLineDash([]); p.lineWidth = 1;
  p.fillStyle = "#000"; p.font = "11px sans-serif";
  p.fillText(`${lmax} mm`, 4, 16); p.fillText("0", 28, Hh - 28); p.fillText(`${tmax} us`, W - 44, Hh - 14); p.fillText("0", 38, Hh - 14);
}

function markDone(id) {
  const d = document.body.dataset;
  panels[id].done = true;
  d["done" + id] = "1";
  if (PANELS.every((k) => panels[k].done)) d.done = "1";
}

function onFrame(id, m) {
  const p = panels[id];
  if (m.gen !== p.gen) return; // from the case before the last start
  if (m.size) p.size = m.size;
  p.frame = m;
  p.history.push([m.t, m.band]);
  p.dirty = true;
  if (m.done) {
    const d = document.body.dataset;
    d["outcome" + id] = m.outcome;
    d["digest" + id] = m.digest;
    d["steps" + id] = String(m.steps);
    d["wall" + id] = String(m.wallMs);
    markDone(id);
  }
}

function loop(now) {
  let any = false;
  for (const id of PANELS) {
    const p = panels[id];
    if (p.dirty && (p.done || !p.drawn || now - p.drawn >= DRAW_MS)) { draw(id); p.dirty = false; p.drawn = now; any = true; }
  }
  if (any) drawPlot();
  requestAnimationFrame(loop);
}

async function main() {
  await init();
  const ready = PANELS.map((id) => new Promise((res, rej) => {
    const w = new Worker(new URL("./worker.js", import.meta.url), { type: "module" });
    panels[id] = { worker: w, gen: 0, case: null, history: [], frame: null, size: null, done: false, dirty: false, drawn: 0 };
    w.onmessage = (ev) => {
      const m = ev.data;
      if (m.type === "ready") res();
      else if (m.type === "frame") onFrame(id, m);
      else if (m.type === "error" && m.gen === panels[id].gen) {
        // a bad case or a failed step: say so, and count the panel as ended
        $("status" + id).textContent = m.message;
        document.body.dataset["error" + id] = m.message;
        markDone(id);
      }
    };
    w.onerror = (e) => {
      $("status" + id).textContent = "worker error: " + e.message;
      document.body.dataset["error" + id] = "worker error: " + e.message;
      markDone(id);
      rej(e);
    };
  }));
  try {
    await Promise.all(ready);
  } catch (e) {
    document.body.dataset.ready = "error";
    return;
  }
  for (const id of PANELS) {
    $("velocity" + id).oninput = () => { $("vlabel" + id).textContent = $("velocity" + id).value; };
    $("velocity" + id).onchange = () => start(id, false);
    $("loading" + id).onchange = () => start(id, false);
  }
  for (const id of ["preset", "spacing", "end"]) $(id).onchange = () => PANELS.forEach((k) => start(k, false));
  // a pair from the map: the resolution and the two velocities (clamp, zrr), ready to run
  $("pair").onchange = () => {
    const [res, va, vb] = $("pair").value.split(":");
    $("preset").value = "zrr"; $("spacing").value = res; $("end").value = "120";
    for (const [id, v] of [["A", va], ["B", vb]]) { $("velocity" + id).value = v; $("vlabel" + id).textContent = v; $("loading" + id).value = "clamp"; }
    PANELS.forEach((k) => start(k, false));
  };
  $("field").onchange = () => PANELS.forEach((k) => panels[k].worker.postMessage({ type: "field", field: $("field").value }));
  $("play").onclick = () => PANELS.forEach((k) => {
    if (panels[k].done) start(k, true); else panels[k].worker.postMessage({ type: "play" });
  });
  $("pause").onclick = () => PANELS.forEach((k) => panels[k].worker.postMessage({ type: "pause" }));
  $("reset").onclick = () => PANELS.forEach((k) => start(k, false));
  // test hooks
  window.shearband = {
    // run two cases side by side, each {velocity, loading}, at the page's resolution
    // `spacing` ("2r4": 2 mm, band path refined 4x) and end time (µs); the page sets
    // body.dataset.done = "1" when both have ended or decided
    runPair(spacing, endUs, a, b) {
      // a select given a value it does not offer becomes "" (and the run the preset's end):
      // only the page's own choices are taken
      const choose = (id, v) => {
        const offered = [...$(id).options].map((o) => o.value);
        if (!offered.includes(String(v))) throw new Error(`${id} ${v}: the page offers ${offered.join(", ")}`);
        $(id).value = String(v);
      };
      choose("preset", "zrr"); choose("spacing", spacing); choose("end", endUs);
      for (const [id, c] of [["A", a], ["B", b]]) {
        choose("loading" + id, c.loading);
        $("velocity" + id).value = c.velocity;
        if (Number($("velocity" + id).value) !== Number(c.velocity)) {
          throw new Error(`velocity${id} ${c.velocity}: the page offers ${$("velocity" + id).min}-${$("velocity" + id).max} m/s in steps of 1`);
        }
        $("vlabel" + id).textContent = c.velocity;
      }
      PANELS.forEach((k) => start(k, true));
    },
    // benchmark hook: wall time (ms) of `digestAfter` for `steps` steps (set-up included; the
    // caller subtracts two step counts to get the stepping rate)
    time(preset, velocity, spacing, steps) {
      const t0 = performance.now();
      const d = digestAfter(preset, velocity, spacing, steps);
      return [performance.now() - t0, d];
    },
    digest(preset, velocity, spacing, steps) {
      return digestAfter(preset, velocity, spacing, steps);
    },
  };
  PANELS.forEach((k) => start(k, false));
  requestAnimationFrame(loop);
  document.body.dataset.ready = "1";
}
main();
