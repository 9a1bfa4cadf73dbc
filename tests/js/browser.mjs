// Debian's headless Chromium as the browser tests start it (render.mjs, report.mjs): /usr/bin/chromium (or
// $CHROMIUM) through playwright-core, a fresh profile that is removed afterwards, no GPU (WebGL through
// SwiftShader, in software) and none of Chromium's own network services, which this machine's closed
// network refuses (background networking, component updates, sync, QUIC).
import { mkdtemp, rm } from "node:fs/promises";
import { tmpdir } from "node:os";
import path from "node:path";
import { chromium } from "playwright-core";

export const ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
  "--disable-component-update", "--disable-sync", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"];

/** Runs `body(page, seen)` in a fresh browser with a `viewport`; `seen.errors` collects the page's uncaught
 * exceptions, `seen.console` its console errors. The browser and its profile are gone when this returns. */
export async function withPage(viewport, body) {
  const profile = await mkdtemp(path.join(tmpdir(), "asbuilt-chromium-"));
  let browser;
  try {
    browser = await chromium.launchPersistentContext(profile, {
      executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
      headless: true,
      viewport,
      args: ARGS,
    });
    const page = browser.pages()[0] ?? (await browser.newPage());
    const seen = { errors: [], console: [] };
    page.on("pageerror", (e) => seen.errors.push(String(e)));
    page.on("console", (m) => { if (m.type() === "error") seen.console.push(m.text()); });
    return await body(page, seen);
  } finally {
    await browser?.close();
    await rm(profile, { recursive: true, force: true });
  }
}
