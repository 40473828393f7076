// Open a rerun web viewer URL in headless Debian chromium and save a screenshot.
// Usage: node screenshot.mjs URL OUT.png [WAIT_MS] [WIDTH] [HEIGHT] [COUNT] [INTERVAL_MS]
// With COUNT > 1, writes OUT-0.png, OUT-1.png, ... every INTERVAL_MS after WAIT_MS.
// Requests to hosts other than 127.0.0.1 / localhost are aborted.
import { createRequire } from "node:module";
import path from "node:path";

const require = createRequire(import.meta.url);
const dir = process.env.HOPPERID_PLAYWRIGHT_DIR;
const { chromium } = require(dir ? path.join(dir, "node_modules", "playwright-core") : "playwright-core");

const [url, out, waitMs = "8000", width = "1600", height = "1000", count = "1", intervalMs = "3000"] = process.argv.slice(2);
const userDataDir = process.env.HOPPERID_CHROMIUM_PROFILE;
const context = await chromium.launchPersistentContext(userDataDir, {
  executablePath: process.env.HOPPERID_CHROMIUM || "/usr/bin/chromium",
  headless: true,
  viewport: { width: Number(width), height: Number(height) },
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--no-first-run",
         "--disable-breakpad", "--disable-crash-reporter"],
});
await context.route("**/*", (route) => {
  const host = new URL(route.request().url()).hostname;
  return host === "127.0.0.1" || host === "localhost" ? route.continue() : route.abort();
});
const page = context.pages()[0] || (await context.newPage());
const errors = [];
page.on("pageerror", (e) => errors.push(String(e)));
await page.goto(url, { waitUntil: "load", timeout: 30000 });
await page.waitForTimeout(Number(waitMs));
for (let k = 0; k < Number(count); k++) {
  if (k) await page.waitForTimeout(Number(intervalMs));
  const name = Number(count) > 1 ? out.replace(/\.png$/, `-${k}.png`) : out;
  await page.screenshot({ path: name + ".part", type: "png" });
  const fs = await import("node:fs");
  fs.renameSync(name + ".part", name);
}
await context.close();
if (errors.length) console.error(errors.join("\n"));
