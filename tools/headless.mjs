// What the browser tools share: a static server for the built page and Debian's Chromium,
// headless, through playwright-core (no downloaded browser: Debian's chromium).
import { createServer } from "node:http";
import { readFileSync, mkdtempSync } from "node:fs";
import { join, extname } from "node:path";
import { tmpdir } from "node:os";
import { createRequire } from "node:module";
const require = createRequire(import.meta.url);
const { chromium } = require("playwright-core");

const TYPES = { ".html": "text/html", ".js": "text/javascript", ".wasm": "application/wasm", ".css": "text/css" };

/// Serves `webDir` on a free local port; resolves to { url, close }.
export async function serve(webDir) {
  const server = createServer((req, res) => {
    const p = decodeURIComponent(req.url.split("?")[0]);
    const path = join(webDir, p === "/" ? "index.html" : p);
    try {
      const body = readFileSync(path);
      res.writeHead(200, { "Content-Type": TYPES[extname(path)] || "application/octet-stream" });
      res.end(body);
    } catch {
      res.writeHead(404);
      res.end();
    }
  });
  await new Promise((r) => server.listen(0, "127.0.0.1", r));
  return { url: `http://127.0.0.1:${server.address().port}/`, close: () => server.close() };
}

/// Headless Chromium with a fresh profile; resolves to a playwright browser context.
export function launch() {
  return chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), "sb-chrome-")), {
    executablePath: "/usr/bin/chromium",
    headless: true,
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
}
