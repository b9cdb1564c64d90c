// One case of the page, in its own Web Worker: its own wasm instance (and so its own static
// arenas), stepping in batches of 10 steps as fast as it can and posting a frame of fields
// to the page every FRAME_MS. The batches do not depend on timing, so the final state (and
// its digest) is the same as a native run that steps the same way
// (tests/tests/wasm.rs, `native_pair_case`).
import init, { Simulation } from "./pkg/shearband_wasm.js";

const FRAME_MS = 100;
const BATCH = 10;
let sim = null;
let field = "dT";
let playing = false;
let sent = false; // the cell sizes go with the first frame only
let wallMs = 0;
let gen = 0; // the page's case number, echoed in every message
let chain = 0; // the running chain of `run` calls (a restart or a pause ends the old one)

function frame(done) {
  const pos = sim.positionsMm();
  const f = sim.field(field);
  const st = sim.field("state");
  const msg = {
    type: "frame",
    gen,
    done,
    label: sim.label(),
    plate: sim.plateMm(),
    slots: sim.slotsMm(),
    pos,
    f,
    st,
    field,
    tip: sim.bandTipMm(),
    band: sim.bandLengthMm(),
    speed: sim.bandSpeed(),
    peakT: sim.peakTemperature(),
    t: sim.timeUs(),
    end: sim.endUs(),
    steps: sim.steps(),
    particles: sim.particles(),
    outcome: sim.outcome(),
    decidedAt: sim.decidedAtUs(),
    wallMs,
    digest: done ? sim.digest() : "",
  };
  const transfer = [pos.buffer, f.buffer, st.buffer];
  if (!sent) {
    const size = sim.cellSizesMm();
    msg.size = size;
    transfer.push(size.buffer);
    sent = true;
  }
  postMessage(msg, transfer);
}

function over() {
  return sim.finished() || sim.decided();
}

function run(c) {
  if (!playing || !sim || c !== chain) return;
  const t0 = performance.now();
  try {
    while (performance.now() - t0 < FRAME_MS && !over()) sim.step(BATCH);
  } catch (e) {
    playing = false;
    postMessage({ type: "error", gen, message: "stopped: " + e });
    return;
  }
  wallMs += performance.now() - t0;
  const done = over();
  frame(done);
  if (done) playing = false;
  else setTimeout(() => run(c), 0); // let a pause or a field change in between
}

onmessage = (ev) => {
  const m = ev.data;
  try {
    if (m.type === "start") {
      playing = false;
      if (sim) { sim.free(); sim = null; }
      gen = m.gen;
      field = m.field;
      sent = false;
      wallMs = 0;
      sim = Simulation.withOptions(m.preset, m.velocity, m.spacing, m.refine, m.loading, m.endUs, false);
      sim.step(0);
      frame(false);
      playing = m.play;
      chain++;
      if (playing) { const c = chain; setTimeout(() => run(c), 0); }
    } else if (m.type === "play") {
      if (sim && !over() && !playing) { playing = true; const c = ++chain; setTimeout(() => run(c), 0); }
    } else if (m.type === "pause") {
      playing = false;
      chain++;
    } else if (m.type === "field") {
      field = m.field;
      if (sim) frame(over());
    }
  } catch (e) {
    playing = false;
    postMessage({ type: "error", gen, message: "error: " + e });
  }
};

init().then(() => postMessage({ type: "ready" }));
