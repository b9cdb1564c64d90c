// Browser benchmark (not a test): the stepping rate of the wasm build in headless Chromium
// (Debian's chromium via playwright-core) for a zrr case, from the wall time of two step
// counts (so set-up cancels). Usage:
//   node browser-bench.mjs WEB_DIR [preset velocity spacing_mm steps_a steps_b]
// Prints one line: "browser: <preset> <v> m/s <dx> mm: <steps/s> steps/s (<a> and <b> steps)".
import { createServer } from "node:http";
import { readFileSync, mkdtempSync } from "node:fs";
import { join, extname } from "node:path";
import { tmpdir } from "node:os";
import { createRequire } from "node:module";
const require = createRequire(import.meta.url);
const { chromium } = require("playwright-core");

const [webDir, preset = "zrr", v = "37", dx = "2", sa = "100", sb = "600"] = process.argv.slice(2);
const types = { ".html": "text/html", ".js": "text/javascript", ".wasm": "application/wasm" };
const server = createServer((req, res) => {
  const u = decodeURIComponent(req.url.split("?")[0]);
  const path = join(webDir, u === "/" ? "index.html" : u);
  try {
    const body = readFileSync(path);
    res.writeHead(200, { "Content-Type": types[extname(path)] || "application/octet-stream" });
    res.end(body);
  } catch { res.writeHead(404); res.end(); }
});
await new Promise((r) => server.listen(0, "127.0.0.1", r));
const ctx = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), "sb-chrome-")), {
  executablePath: "/usr/bin/chromium",
  headless: true,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"],
});
try {
  const page = await ctx.newPage();
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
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
