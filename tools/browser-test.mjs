// Headless Chromium test of the browser demo (Debian's chromium driven by playwright-core;
// no downloaded browser). Usage:
//   node browser-test.mjs WEB_DIR OUT_DIR NATIVE_JSON
// NATIVE_JSON: {"digest": {"args": [preset, v, spacing, steps], "value": "count hex"},
//               "pair": {"spacing": "2r4", "end_us": 120, "cases": [A, B]}}
//   with A, B: {"velocity": .., "loading": .., "outcome": .., "digest": .., "steps": ..}
// The pair runs side by side, each case in its own Web Worker; each must end with the native
// outcome, steps and digest. Prints each worker's stepping wall time.
// Prints "N passed, M failed" and exits non-zero on any failure.
import { readFileSync, mkdirSync } from "node:fs";
import { join } from "node:path";
import { serve, launch } from "./headless.mjs";

const [webDir, outDir, nativePath] = process.argv.slice(2);
const native = JSON.parse(readFileSync(nativePath, "utf8"));
mkdirSync(outDir, { recursive: true });
const server = await serve(webDir);
const url = server.url;
let passed = 0, failed = 0;
const check = (ok, what) => { if (ok) { passed++; console.log("ok:", what); } else { failed++; console.log("FAIL:", what); } };
const ctx = await launch();
try {
  const page = await ctx.newPage();
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 60000 });
  check(errors.length === 0, `page loads without console errors ${JSON.stringify(errors)}`);
  const d = native.digest;
  const got = await page.evaluate((a) => window.shearband.digest(...a), d.args);
  check(got === d.value, `digest after ${d.args[3]} steps: browser ${got}, native ${d.value}`);
  const p = native.pair;
  // start the pair, then start it again mid-run: the frames of the first start still on their
  // way must not end or mark the second (the page drops them by their case number)
  await page.evaluate((p) => window.shearband.runPair(p.spacing, p.end_us, p.cases[0], p.cases[1]), p);
  await new Promise((r) => setTimeout(r, 2000));
  const t0 = Date.now();
  await page.evaluate((p) => window.shearband.runPair(p.spacing, p.end_us, p.cases[0], p.cases[1]), p);
  await page.waitForFunction(() => document.body.dataset.done === "1", null, { timeout: 600000 });
  console.log(`pair ran in ${((Date.now() - t0) / 1000).toFixed(1)} s (page)`);
  for (const [id, c] of [["A", p.cases[0]], ["B", p.cases[1]]]) {
    const ds = await page.evaluate((id) => ({ ...document.body.dataset }), id);
    const shown = await page.textContent("#outcome" + id);
    const what = `${c.velocity} m/s, ${c.loading}, ${p.spacing}`;
    check(ds["outcome" + id] === c.outcome && shown === c.outcome, `${what}: browser ${ds["outcome" + id]} (shown ${shown}), native ${c.outcome}`);
    check(ds["digest" + id] === c.digest && Number(ds["steps" + id]) === c.steps, `${what}: browser digest ${ds["digest" + id]} after ${ds["steps" + id]} steps, native ${c.digest} after ${c.steps}`);
    console.log(`${what}: worker ${id} stepped ${(Number(ds["wall" + id]) / 1000).toFixed(1)} s`);
  }
  await page.screenshot({ path: join(outDir, "pair.png"), fullPage: true });
  check(errors.length === 0, `no console errors during the runs ${JSON.stringify(errors)}`);
} finally {
  await ctx.close();
  server.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
