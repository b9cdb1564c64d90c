// Time the page's side-by-side pair in headless Chromium (Debian's chromium via
// playwright-core, as browser-test.mjs). Usage (after scripts/build-web.sh):
//   node tools/browser-pair.mjs web 1r4 120 35 37 [clamp clamp]
// Prints, for each worker, the outcome, when it was decided, the steps, the digest and the
// wall time of its stepping.
import { serve, launch } from "./headless.mjs";

const [webDir, spacing, endUs, va, vb, la = "clamp", lb = "clamp"] = process.argv.slice(2);
if (!vb) {
  console.error("usage: node browser-pair.mjs WEB_DIR SPACING(the page's: 2r4, 1r4, ...) END_US(120, 100 or 60) VA VB(15-45) [LOADING_A LOADING_B]");
  process.exit(2);
}
const server = await serve(webDir);
const ctx = await launch();
try {
  const page = await ctx.newPage();
  await page.goto(server.url);
  await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 60000 });
  const t0 = Date.now();
  await page.evaluate((a) => window.shearband.runPair(a[0], a[1], { velocity: a[2], loading: a[4] }, { velocity: a[3], loading: a[5] }), [spacing, Number(endUs), Number(va), Number(vb), la, lb]);
  await page.waitForFunction(() => document.body.dataset.done === "1", null, { timeout: 3600000, polling: 500 });
  const d = await page.evaluate(() => ({ ...document.body.dataset }));
  console.log(`pair at ${spacing} to ${endUs} us: ${((Date.now() - t0) / 1000).toFixed(1)} s for the page`);
  console.log("| worker | case | outcome | steps | digest | stepping s |");
  console.log("|---|---|---|---|---|---|");
  for (const [id, v, l] of [["A", va, la], ["B", vb, lb]]) {
    const shown = await page.textContent("#decided" + id);
    console.log(`| ${id} | ${v} m/s, ${l} | ${d["outcome" + id]} ${shown} | ${d["steps" + id]} | ${d["digest" + id]} | ${(Number(d["wall" + id]) / 1000).toFixed(1)} |`);
  }
} finally {
  await ctx.close();
  server.close();
}
