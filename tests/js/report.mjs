// Opens a deviation report (inspect/report.html) from its file in headless Chromium, as an inspector would
// on a site laptop, and tells what happened:
//   node tests/js/report.mjs REPORT.html OUT_DIR
// Every request that is not the file itself is refused and counted: the report must need nothing from a
// network. Measures the load time (navigation start to the 3D view's first drawn frame, or to the load
// event for a page without one), screenshots the summary (OUT_DIR/summary.png), the 3D view's canvas
// (view3d.png) and the first section (section.png), then clicks the first flag in sight in the 3D view
// (after the summary's link to cluster 1 when none is) and reads the panel it opens. Prints one JSON
// line; exits 2 on failure.
import { mkdir } from "node:fs/promises";
import path from "node:path";
import { pathToFileURL } from "node:url";
import { withPage } from "./browser.mjs";

const [file, outDir] = process.argv.slice(2);
if (!file || !outDir) {
  console.error("usage: node report.mjs REPORT.html OUT_DIR");
  process.exit(2);
}
const url = pathToFileURL(path.resolve(file)).href;

try {
  await mkdir(outDir, { recursive: true });
  const result = await withPage({ width: 1400, height: 900 }, async (page, seen) => {
    const refused = [];
    await page.route("**/*", (route) => {
      const u = route.request().url();
      if (u === url || u.startsWith("data:")) return route.continue();
      refused.push(u);
      return route.abort();
    });
    const start = Date.now();
    await page.goto(url, { waitUntil: "load", timeout: 60000 });
    const viewer = await page.evaluate(() => document.querySelector("#view3d canvas") !== null);
    if (viewer) await page.waitForFunction(() => window.asbuiltViewer?.ready === true, null, { timeout: 60000 });
    const loadMs = viewer
      ? await page.evaluate(() => window.asbuiltViewer.readyAt)
      : await page.evaluate(() => performance.getEntriesByType("navigation")[0].loadEventEnd);
    const wallMs = Date.now() - start;
    await page.screenshot({ path: path.join(outDir, "summary.png") });
    const out = { loadMs, wallMs, viewer, refused, errors: seen.errors, console: seen.console };
    if (viewer) {
      await page.locator("#view3d canvas").screenshot({ path: path.join(outDir, "view3d.png") });
      // The first flag in sight; when none is, the summary's link to cluster 1 brings it into view.
      let flag = page.locator("#view3d .flag:visible").first();
      if (!(await flag.count()) && (await page.locator("a[data-flag]").count())) {
        await page.locator("a[data-flag]").first().click();
        await page.waitForTimeout(200);
        flag = page.locator("#view3d .flag:visible").first();
      }
      if (await flag.count()) {
        await flag.click();
        out.flag = { label: await flag.getAttribute("data-label"), info: await page.locator("#view3d .info").innerText() };
        await page.locator("#view3d").screenshot({ path: path.join(outDir, "view3d_flag.png") });
      }
    }
    const section = page.locator("figure.section").first();
    if (await section.count()) {
      await section.scrollIntoViewIfNeeded();
      await section.screenshot({ path: path.join(outDir, "section.png") });
    }
    return out;
  });
  console.log(JSON.stringify(result));
} catch (e) {
  console.error(`${file}: ${e?.stack ?? e}`);
  process.exitCode = 2;
}
