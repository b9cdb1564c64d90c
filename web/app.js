// The page: controls, stepping within a frame budget, drawing the plate and the plots.
import init, { Simulation, digestAfter } from "./pkg/shearband_wasm.js";

const $ = (id) => document.getElementById(id);
const FIELDS = {
  dT: { lo: 0, hi: 400, unit: "K" },
  ebar: { lo: 0, hi: 0.3, unit: "" },
  rate: { lo: 0, hi: 1e5, unit: "1/s" },
  mises: { lo: 0, hi: 2500, unit: "MPa" },
  state: { lo: 0, hi: 2, unit: "0 intact, 1 band, 2 cleaved" },
};
let sim = null;
let playing = false;
let history = [];
const FRAME_BUDGET_MS = 14;

function colour(f) {
  const s = [[49, 54, 149], [116, 173, 209], [254, 224, 144], [244, 109, 67], [165, 0, 38]];
  f = Math.min(1, Math.max(0, f));
  const x = f * 4, i = Math.min(3, Math.floor(x)), u = x - i;
  return s[i].map((c, k) => Math.round(c * (1 - u) + s[i + 1][k] * u));
}

function reset() {
  playing = false;
  if (sim) { sim.free(); sim = null; }
  history = [];
  try {
    sim = new Simulation($("preset").value, Number($("velocity").value), Number($("spacing").value));
  } catch (e) {
    $("status").textContent = "error: " + e;
    return;
  }
  sim.step(0);
  draw();
}

function draw() {
  if (!sim) return;
  const cv = $("plate"), g = cv.getContext("2d");
  const [L, H] = sim.plateMm();
  const s = Math.min(cv.width / L, cv.height / H);
  g.fillStyle = "#fff"; g.fillRect(0, 0, cv.width, cv.height);
  const pos = sim.positionsMm(), size = sim.cellSizesMm();
  const fname = $("field").value, fr = FIELDS[fname];
  const f = sim.field(fname), st = sim.field("state");
  for (let i = 0; i < size.length; i++) {
    if (st[i] >= 2) continue; // eroded material is gone
    const c = colour((f[i] - fr.lo) / (fr.hi - fr.lo));
    g.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`;
    const w = size[i] * s + 0.5;
    g.fillRect(pos[2 * i] * s - w / 2, cv.height - pos[2 * i + 1] * s - w / 2, w, w);
  }
  const slots = sim.slotsMm();
  g.strokeStyle = "#000"; g.lineWidth = 2;
  for (let k = 0; k < slots.length; k += 5) {
    g.beginPath(); g.moveTo(slots[k] * s, cv.height - slots[k + 1] * s); g.lineTo(slots[k + 2] * s, cv.height - slots[k + 3] * s); g.stroke();
  }
  const [tx, ty] = sim.bandTipMm();
  if (sim.bandLengthMm() > 0) {
    g.strokeStyle = "#0a0"; g.lineWidth = 2; g.beginPath(); g.arc(tx * s, cv.height - ty * s, 6, 0, 2 * Math.PI); g.stroke();
  }
  // colour bar
  const b = $("bar").getContext("2d");
  b.clearRect(0, 0, 80, 560);
  for (let y = 0; y < 500; y++) {
    const c = colour(1 - y / 500); b.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`; b.fillRect(5, 30 + y, 20, 1);
  }
  b.fillStyle = "#000"; b.font = "12px sans-serif";
  b.fillText(String(fr.hi), 28, 36); b.fillText(String(fr.lo), 28, 530); b.fillText(fr.unit.slice(0, 10), 2, 20);
  // history plot
  const p = $("plot").getContext("2d"), W = 420, Hh = 360;
  p.fillStyle = "#fff"; p.fillRect(0, 0, W, Hh); p.strokeStyle = "#888"; p.strokeRect(40, 10, W - 50, Hh - 40);
  const tmax = sim.endUs(), lmax = 60, vmax = 3000;
  const line = (k, max, col) => {
    p.strokeStyle = col; p.beginPath();
    history.forEach((h, i) => { const x = 40 + (h[0] / tmax) * (W - 50), y = Hh - 30 - (h[k] / max) * (Hh - 40); if (i) p.lineTo(x, y); else p.moveTo(x, y); });
    p.stroke();
  };
  line(1, lmax, "#1f77b4"); line(2, vmax, "#d62728");
  p.fillStyle = "#000"; p.font = "11px sans-serif";
  p.fillText(`${lmax} mm / ${vmax} m/s`, 42, 22); p.fillText(`${tmax} us`, W - 50, Hh - 16);
  $("status").textContent = `${sim.label()}: t = ${sim.timeUs().toFixed(2)} us, ${sim.steps()} steps, ${sim.particles()} particles, band ${sim.bandLengthMm().toFixed(1)} mm, ${sim.bandSpeed().toFixed(0)} m/s, peak T ${sim.peakTemperature().toFixed(0)} K`;
  const oc = sim.outcome();
  $("outcome").textContent = oc;
  $("decided").textContent = sim.decidedAtUs() >= 0 ? `(decided at ${sim.decidedAtUs().toFixed(1)} us)` : "";
  document.body.dataset.outcome = oc;
  document.body.dataset.time = String(sim.timeUs());
}

function advance(nmax) {
  // take batches of steps until the frame budget is spent
  const t0 = performance.now();
  let n = 0;
  while (performance.now() - t0 < FRAME_BUDGET_MS && n < nmax && !sim.finished()) {
    sim.step(10);
    n += 10;
  }
  history.push([sim.timeUs(), sim.bandLengthMm(), sim.bandSpeed()]);
}

function frame() {
  if (playing && sim) {
    try {
      advance(1e9);
    } catch (e) {
      playing = false; $("status").textContent = "stopped: " + e;
    }
    draw();
    if (sim.finished()) { playing = false; document.body.dataset.done = "1"; }
  }
  requestAnimationFrame(frame);
}

async function main() {
  await init();
  $("velocity").oninput = () => { $("vlabel").textContent = $("velocity").value; };
  $("play").onclick = () => { if (!sim || sim.finished()) reset(); playing = true; document.body.dataset.done = ""; };
  $("pause").onclick = () => { playing = false; };
  $("stepbtn").onclick = () => { if (sim) { sim.step(10); history.push([sim.timeUs(), sim.bandLengthMm(), sim.bandSpeed()]); draw(); } };
  $("reset").onclick = reset;
  $("field").onchange = draw;
  for (const id of ["preset", "spacing", "velocity"]) $(id).onchange = reset;
  // test hooks: run a case to the end synchronously-in-frames, or a digest
  window.shearband = {
    run(preset, velocity, spacing) {
      $("preset").value = preset; $("velocity").value = velocity; $("vlabel").textContent = velocity; $("spacing").value = String(spacing);
      reset(); playing = true; document.body.dataset.done = "";
    },
    // benchmark hook: wall time (ms) of `digestAfter` for `steps` steps (set-up included; the
    // caller subtracts two step counts to get the stepping rate)
    time(preset, velocity, spacing, steps) {
      playing = false;
      if (sim) { sim.free(); sim = null; }
      const t0 = performance.now();
      const d = digestAfter(preset, velocity, spacing, steps);
      return [performance.now() - t0, d];
    },
    digest(preset, velocity, spacing, steps) {
      playing = false;
      if (sim) { sim.free(); sim = null; } // the browser build has one static arena
      return digestAfter(preset, velocity, spacing, steps);
    },
  };
  reset();
  requestAnimationFrame(frame);
  document.body.dataset.ready = "1";
}
main();
