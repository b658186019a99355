// imulab serve with a calibration file in headless Chromium (issue 7, the
// thesis's Figs. 8-9 in 3D): `imulab calibrate mag` on the emulated stick
// writes the file (its ellipsoid fit undoes the thesis's Table 5 hard iron
// and Table 6 soft iron), `imulab serve --calibration FILE` streams values
// corrected by it. On the page's sphere the corrected points must lie on
// the field's sphere (radius: the file's expected field, the WMM's at the
// emulated site) while the measured ones do not, and the covered cells
// grow as the board tumbles. Saves BINARY_DIR/serve_sphere.png (the view).
//   node serve_calibrated.mjs IMULAB BINARY_DIR
import fs from "node:fs";
import path from "node:path";
import { spawnSync } from "node:child_process";
import { launchChromium } from "../web/chromium.mjs";
import { startServe, stopServe, boardPixels, openPage, sleep, coverageRisesAbove, report } from "./serve_helpers.mjs";

const [imulab, outDir] = process.argv.slice(2);
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); };
const calibration = path.join(outDir, "serve_mag_calibration.toml");
fs.rmSync(calibration, { force: true });
const cal = spawnSync(imulab, ["calibrate", "mag", "--bus", "sim", "--out", calibration], { encoding: "utf8" });
if (cal.status !== 0) {
  console.log(`FAIL imulab calibrate mag: ${cal.status}\n${cal.stderr}`);
  process.exit(1);
}
const expected = Number(/^expected_field_uT = (\S+)$/m.exec(fs.readFileSync(calibration, "utf8"))?.[1]);

const serve = startServe(imulab, ["--bus", "sim", "--seed", "5", "--calibration", calibration]);
const { browser, close } = await launchChromium();
try {
  check(expected > 20 && expected < 70, `expected field in the file: ${expected}`);
  const url = await serve.url;
  const page = await openPage(browser, url, failures);
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.imulabServe && window.imulabServe.state.hello, null, { timeout: 20000 });
  check((await page.evaluate(() => window.imulabServe.state.hello.calibrated)) === true, "hello does not say calibrated");
  const sphere = () => page.$eval("#magsphere", (e) => ({
    cells: Number(e.dataset.coveredCells), points: Number(e.dataset.points), radius: Number(e.dataset.radiusUt),
    corrected: Number(e.dataset.spreadCorrected), measured: Number(e.dataset.spreadMeasured) }));
  await page.waitForFunction(() => Number(document.querySelector("#magsphere").dataset.points) >= 1, null, { timeout: 10000, polling: 50 });
  const s1 = await sphere();
  await sleep(8000);
  const rose = await coverageRisesAbove(page, s1.cells);
  const s2 = await sphere();
  console.log(`calibrated: ${JSON.stringify(s1)} -> ${JSON.stringify(s2)}, expected field ${expected} µT`);
  // The file's fit left 0.2 % residuals; the HMC5883L's noise is ~0.1 µT of 45.
  check(Math.abs(s2.radius - expected) < 0.01 * expected, `sphere radius ${s2.radius} µT, the field is ${expected} µT`);
  check(s2.corrected < 0.02, `corrected points off the sphere by up to ${(s2.corrected * 100).toFixed(2)} %`);
  // Table 5's hard iron (12 µT) makes the measured norm change with the direction.
  check(s2.measured > 3 * s2.corrected && s2.measured > 0.03, `measured points as round as the corrected: ±${(s2.measured * 100).toFixed(2)} %`);
  check(rose && s2.points > s1.points && s2.cells > s1.cells, `coverage did not rise: ${s1.cells} -> ${s2.cells} cells, ${s1.points} -> ${s2.points} points`);
  // Each drawn patch is where its cell is: the middle vertex of patch i, taken back from
  // three.js (x, y, z) to the board's (x, −z, y), falls in cell i by the page's own rule, and the
  // patches drawn green are exactly the covered cells counted.
  // The patches as the sphere's scene holds them (in its worker: asked through the page).
  const patches = await page.evaluate(async () => {
    const out = [];
    for (const { middle: [x, y, z], green } of await window.imulabServe.mag.sphere.inspect()) {
      const b = [x, -z, y], n = Math.hypot(...b);
      const band = Math.min(4, Math.floor(((b[2] / n + 1) / 2) * 5));
      const sector = Math.min(11, Math.floor(((Math.atan2(b[1], b[0]) + Math.PI) / (2 * Math.PI)) * 12));
      out.push({ cell: band * 12 + sector, green });
    }
    return out;
  });
  check(patches.length === 60 && patches.every((p, i) => p.cell === i), `patches out of place: ${JSON.stringify(patches.map((p) => p.cell))}`);
  const green = patches.filter((p) => p.green).length;
  const sNow = await sphere();
  check(Math.abs(green - sNow.cells) <= 1, `${green} patches green, ${sNow.cells} cells counted`);  // ±1: a draw between the reads
  const px = await boardPixels(page, "#magsphere canvas", [0xf4, 0xf6, 0xf8]);
  check(px.nonBackground > 0.05, `sphere canvas nearly blank: ${(px.nonBackground * 100).toFixed(1)} %`);
  await page.locator("section.mag").screenshot({ path: path.join(outDir, "serve_sphere.png") });
} catch (e) {
  failures.push(String(e && e.stack ? e.stack : e));
} finally {
  await close();
}
const { code } = await stopServe(serve);
check(code === 0, `imulab serve exited ${code} after SIGINT:\n${serve.stderr()}`);
report(failures, `ok: calibrated points on the sphere; screenshot ${path.join(outDir, "serve_sphere.png")}`);
