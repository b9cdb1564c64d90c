// Time the page's side-by-side pair in headless Chromium (Debian's chromium via
// playwright-core, as browser-test.mjs). Usage (after scripts/build-web.sh):
//   node tools/browser-pair.mjs web 1r4 120 35 37 [clamp clamp]
// Prints, for each worker, the outcome, when it was decided, the steps, the digest and the
// wall time of its stepping.
import { createServer } from "node:http";
import { readFileSync, mkdtempSync } from "node:fs";
import { join, extname } from "node:path";
import { tmpdir } from "node:os";
import { createRequire } from "node:module";
const require = createRequire(import.meta.url);
const { chromium } = require("playwright-core");

const [webDir, spacing, endUs, va, vb, la = "clamp", lb = "clamp"] = process.argv.slice(2);
if (!vb) {
  console.error("usage: node browser-pair.mjs WEB_DIR SPACING(e.g. 2r4) END_US VA VB [LOADING_A LOADING_B]");
  process.exit(2);
}
const types = { ".html": "text/html", ".js": "text/javascript", ".wasm": "application/wasm" };
const server = createServer((req, res) => {
  const p = decodeURIComponent(req.url.split("?")[0]);
  const path = join(webDir, p === "/" ? "index.html" : p);
  try {
    const body = readFileSync(path);
    res.writeHead(200, { "Content-Type": types[extname(path)] || "application/octet-stream" });
    res.end(body);
  } catch {
    res.writeHead(404); res.end();
  }
});
await new Promise((r) => server.listen(0, "127.0.0.1", r));
const ctx = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), "sb-chrome-")), {
  executablePath: "/usr/bin/chromium",
  headless: true,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
try {
  const page = await ctx.newPage();
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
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
