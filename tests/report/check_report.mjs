// The study report in a real browser (issue 6: "a test renders it in
// headless Chromium and checks that every figure drew").
//   node check_report.mjs REPORT.html SCREENSHOT.png
// Opens the file in Debian's headless Chromium (tests/web/chromium.mjs),
// waits until every [data-figure-id] says data-drawn, and fails — exit 1,
// one line "FAIL figure ID: why" per problem — when a figure is not drawn,
// drew an error or a blank canvas, an equal-aspect figure is not at equal
// scales, the page logged an error, or it requested anything but itself.
// Saves a full-page screenshot either way.
import path from "node:path";
import { pathToFileURL } from "node:url";
import { launchChromium, canvasIsDrawn } from "../web/chromium.mjs";

const [report, screenshot] = process.argv.slice(2);
if (!report || !screenshot) {
  console.error("usage: node check_report.mjs REPORT.html SCREENSHOT.png");
  process.exit(2);
}
const url = pathToFileURL(path.resolve(report)).href;
const failures = [];
const { browser, close } = await launchChromium();
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  page.on("console", (m) => {
    if (m.type() === "error") failures.push(`console error: ${m.text()}`);
  });
  page.on("pageerror", (e) => failures.push(`page error: ${e.message}`));
  // Everything but the report itself is refused, and counted.
  await page.route("**/*", (route) => {
    const u = route.request().url();
    if (u === url) return route.continue();
    failures.push(`network request: ${u}`);
    return route.abort();
  });
  await page.goto(url, { waitUntil: "load" });
  const ids = await page.$$eval("[data-figure-id]", (els) => els.map((e) => e.getAttribute("data-figure-id")));
  if (ids.length === 0) failures.push("no [data-figure-id] in the page");
  try {
    await page.waitForFunction(
      () => Array.from(document.querySelectorAll("[data-figure-id]")).every((e) => e.hasAttribute("data-drawn")),
      null, { timeout: 20000 });
  } catch {
    // reported per figure below
  }
  for (const id of ids) {
    const sel = `[data-figure-id="${id.replace(/["\\]/g, "\\$&")}"]`;
    const state = await page.$eval(sel, (e) => ({
      drawn: e.getAttribute("data-drawn"),
      error: e.querySelector(".figure-error")?.textContent ?? "",
      canvases: e.querySelectorAll("canvas").length,
    }));
    if (state.drawn === "error") {
      failures.push(`figure ${id}: ${state.error || "drew an error"}`);
      continue;
    }
    if (state.drawn !== "true") {
      failures.push(`figure ${id}: not drawn (data-drawn=${state.drawn})`);
      continue;
    }
    if (state.canvases === 0 || !(await canvasIsDrawn(page, `${sel} canvas`))) {
      failures.push(`figure ${id}: blank canvas`);
      continue;
    }
    // Equal aspect: the same data length per pixel on both axes (±2 %).
    const aspect = await page.evaluate((fid) => {
      const u = window.imulabReport?.plots?.[fid];
      if (!u) return null;
      const data = JSON.parse(document.getElementById("imulab-report-data").textContent);
      const f = data.sections.flatMap((s) => s.blocks).find((b) => b.type === "figure" && b.id === fid);
      if (!f || !f.equal_aspect) return null;
      const x = u.scales.x, y = u.scales.y;
      return ((x.max - x.min) / u.bbox.width) / ((y.max - y.min) / u.bbox.height);
    }, id);
    if (aspect !== null && Math.abs(aspect - 1) > 0.02)
      failures.push(`figure ${id}: equal_aspect but x/y scale per pixel ratio ${aspect.toFixed(3)}`);
  }
  await page.screenshot({ path: screenshot, fullPage: true });
} finally {
  await close();
}
if (failures.length) {
  for (const f of failures) console.log(`FAIL ${f}`);
  process.exit(1);
}
console.log(`ok: every figure drawn, no console error, no network request (${screenshot})`);
