// Browser benchmark (not a test): the stepping rate of the wasm build in headless Chromium
// (Debian's chromium via playwright-core) for a zrr case, from the wall time of two step
// counts (so set-up cancels). Usage:
//   node browser-bench.mjs WEB_DIR [preset velocity spacing_mm steps_a steps_b]
// Prints one line: "browser: <preset> <v> m/s <dx> mm: <steps/s> steps/s (<a> and <b> steps)".
import { serve, launch } from "./headless.mjs";

const [webDir, preset = "zrr", v = "37", dx = "2", sa = "100", sb = "600"] = process.argv.slice(2);
const server = await serve(webDir);
const ctx = await launch();
try {
  const page = await ctx.newPage();
  await page.goto(server.url);
  await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 60000 });
  const best = async (n) => {
    let t = Infinity;
    for (let i = 0; i < 3; i++) {
      const [ms] = await page.evaluate((a) => window.shearband.time(...a), [preset, Number(v), Number(dx), n]);
      t = Math.min(t, ms);
    }
    return t;
  };
  const ta = await best(Number(sa)), tb = await best(Number(sb));
  const rate = (Number(sb) - Number(sa)) / ((tb - ta) / 1000);
  console.log(`browser: ${preset} ${v} m/s ${dx} mm: ${rate.toFixed(0)} steps/s (${sa} and ${sb} steps: ${ta.toFixed(0)} and ${tb.toFixed(0)} ms)`);
} finally {
  await ctx.close();
  server.close();
}
