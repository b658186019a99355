// imulab serve end to end in Debian's headless Chromium (issue 7): the page
// loads from `imulab serve` on the emulated stick, receives data, the 3D
// canvas is not blank and changes as the emulated board turns, the charts
// update, the chart pause works, a refused control message is answered
// with an error and the stream goes on; Ctrl-C stops the program cleanly
// with its summary. Saves BINARY_DIR/serve_page.png.
//   node serve_page.mjs IMULAB BINARY_DIR
import path from "node:path";
import { launchChromium, canvasIsDrawn } from "../web/chromium.mjs";
import { startServe, stopServe, boardPixels, gridDifference, quaternionAngleDeg, openPage, sleep, coverageRisesAbove, report } from "./serve_helpers.mjs";

const [imulab, outDir] = process.argv.slice(2);
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); };

const serve = startServe(imulab, ["--bus", "sim", "--seed", "3"]);
const { browser, close } = await launchChromium();
try {
  const url = await serve.url;
  const page = await openPage(browser, url, failures);
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.imulabServe && window.imulabServe.state.frames > 25, null, { timeout: 20000 });
  const hello = await page.evaluate(() => window.imulabServe.state.hello);
  check(hello && hello.source === "emulator" && hello.filter === "ekf", `hello: ${JSON.stringify(hello)}`);

  // The magnetometer's sphere: drawn (WebGL), its points and covered cells
  // exposed as data- attributes, and the coverage rising as the board tumbles
  // (heading 12 °/s, roll ±50°, pitch ±35°: the field sweeps new cells). Read
  // first thing: at the HMC5883L's 3 Hz the tumble takes seconds to reach a
  // new cell, and it comes back to cells it covered.
  const sphere = () => page.$eval("#magsphere", (e) => ({ cells: Number(e.dataset.coveredCells), points: Number(e.dataset.points),
                                                          radius: Number(e.dataset.radiusUt), note: document.querySelector("#mag-note").textContent }));
  await page.waitForFunction(() => Number(document.querySelector("#magsphere").dataset.points) >= 1, null, { timeout: 10000, polling: 50 });
  const s1 = await sphere();
  const sp = await boardPixels(page, "#magsphere canvas", [0xf4, 0xf6, 0xf8]);
  // 1.5 % is ~4000 pixels: the 60 cells, the axes and the points (an empty scene is 0 %).
  check(sp.nonBackground > 0.015, `sphere canvas nearly blank: ${(sp.nonBackground * 100).toFixed(1)} % not background`);
  // The live min/max fit from a short arc gives a sphere far smaller than the field (45 µT at
  // the emulated site; seen: 3 µT from 8 points): checked only to be there.
  check(s1.radius > 0 && s1.radius < 80, `sphere radius ${s1.radius} µT`);

  // The 3D view: drawn, and turning with the fused orientation. Chromium
  // hands both 3D canvases to workers (view_worker.js): the pixels read here
  // are the workers' frames, shown by the page's placeholder canvases.
  const renderer = () => page.evaluate(() => ({ where: document.querySelector("#board").dataset.renderer, renders: window.imulabServe.view.renders }));
  // Its first render compiles the shaders (seconds with SwiftShader on a loaded machine): waited for.
  await page.waitForFunction(() => window.imulabServe.view.renders >= 2, null, { timeout: 30000, polling: 100 });
  const r1 = await renderer();
  check(r1.where === "worker", `the board is drawn on the ${r1.where} thread, not in its worker`);
  const sphereWhere = await page.$eval("#magsphere", (e) => e.dataset.renderer);
  check(sphereWhere === "worker", `the sphere is drawn on the ${sphereWhere} thread, not in its worker`);
  const q1 = await page.evaluate(() => window.imulabServe.state.lastQuaternion);
  const p1 = await boardPixels(page);
  check(p1.nonBackground > 0.03, `3D canvas nearly blank: ${(p1.nonBackground * 100).toFixed(1)} % not background`);
  await sleep(2500);
  // A render of the turned board (a loaded machine renders seldom: waited for, up to 20 s).
  await page.waitForFunction((n) => window.imulabServe.view.renders > n + 1, r1.renders, { timeout: 20000, polling: 100 });
  const q2 = await page.evaluate(() => window.imulabServe.state.lastQuaternion);
  const p2 = await boardPixels(page);
  const turned = q1 && q2 ? quaternionAngleDeg(q1, q2) : 0;
  check(turned > 10, `the fused orientation turned only ${turned.toFixed(1)}° in 2.5 s (the tumble turns ~30°)`);
  const changed = gridDifference(p1, p2);
  check(changed > 0.01, `the 3D canvas did not change as the board turned (${(changed * 100).toFixed(2)} % of samples)`);


  // Charts: drawn and moving.
  for (const id of ["chart-accel", "chart-gyro", "chart-mag", "chart-angles"])
    check(await canvasIsDrawn(page, `#${id} canvas`), `#${id} not drawn`);
  const t1 = await page.evaluate(() => window.imulabServe.chartLastT("accel"));
  await sleep(600);
  const t2 = await page.evaluate(() => window.imulabServe.chartLastT("accel"));
  check(t1 !== null && t2 > t1 + 0.3, `accelerometer chart did not advance: ${t1} -> ${t2}`);

  // Pause: the drawn data stands still while frames keep arriving; resume moves again.
  await page.click("#pause");
  await sleep(100);
  const f1 = await page.evaluate(() => window.imulabServe.state.frames);
  const tp1 = await page.evaluate(() => window.imulabServe.chartLastT("gyro"));
  await sleep(800);
  const f2 = await page.evaluate(() => window.imulabServe.state.frames);
  const tp2 = await page.evaluate(() => window.imulabServe.chartLastT("gyro"));
  check(f2 > f1 + 10, `frames stopped arriving while the charts were paused (${f1} -> ${f2})`);
  check(tp1 === tp2, `a paused chart moved: ${tp1} -> ${tp2}`);
  await page.click("#pause");
  await sleep(400);
  const tp3 = await page.evaluate(() => window.imulabServe.chartLastT("gyro"));
  check(tp3 > tp2, `a resumed chart did not move: ${tp2} -> ${tp3}`);

  // The angles beside the board and the loop health are filled.
  for (const id of ["f-roll", "f-pitch", "f-heading", "a-x", "a-y", "m-heading"]) {
    const v = await page.$eval(`#${id}`, (e) => e.textContent);
    check(v !== "–" && isFinite(Number(v)), `#${id} shows ${v}`);
  }
  // The product method integrates the gyro only once it has seen the board at rest, and the
  // tumble never rests: the page says so instead of showing numbers.
  const gyroState = await page.$eval("#g-state", (e) => e.textContent);
  check(gyroState === "(waiting for rest)", `gyro state shows ${gyroState}`);
  await page.waitForFunction(() => window.imulabServe.state.healths > 0, null, { timeout: 5000 });
  check(await canvasIsDrawn(page, "#lateness"), "lateness histogram not drawn");
  check(await canvasIsDrawn(page, "#magplot"), "magnetometer plot not drawn");
  const healthText = await page.$eval("#health", (e) => e.textContent);
  check(/accelerometer/.test(healthText) && /cycles of 2\.5 ms/.test(healthText), `health table: ${healthText}`);

  // A control message on a live stream is refused with an error; the stream goes on.
  await page.evaluate(() => window.imulabServe.send({ type: "control", action: "seek", position_s: 3 }));
  await page.waitForFunction(() => window.imulabServe.state.errors.length > 0, null, { timeout: 5000 });
  const errors = await page.evaluate(() => window.imulabServe.state.errors);
  check(/live stream/.test(errors[0]), `error message: ${errors[0]}`);
  const g1 = await page.evaluate(() => window.imulabServe.state.frames);
  await sleep(500);
  check((await page.evaluate(() => window.imulabServe.state.frames)) > g1 + 10, "the stream stopped after a refused message");

  // By now the board has tumbled several seconds more: more points, and (waited for, since
  // a loaded machine delivers the tumble's seconds late) more covered cells.
  const rose = await coverageRisesAbove(page, s1.cells);
  const s2 = await sphere();
  check(s2.points > s1.points, `no new magnetometer points: ${s1.points} -> ${s2.points}`);
  check(rose && s2.cells > s1.cells, `coverage did not rise as the board tumbled: ${s1.cells} -> ${s2.cells} cells (${s1.points} -> ${s2.points} points)`);
  check(s2.cells < 60 && new RegExp(`coverage ${s2.cells} of 60 cells`).test(s2.note), `coverage note: ${s2.note}`);
  const sp2 = await boardPixels(page, "#magsphere canvas", [0xf4, 0xf6, 0xf8]);
  check(gridDifference(sp, sp2) > 0.005, `the sphere view did not change as cells were covered`);
  console.log(`sphere: ${s1.cells} -> ${s2.cells} cells covered, ${s1.points} -> ${s2.points} points, radius ${s2.radius} µT`);
  await page.locator("#magsphere").scrollIntoViewIfNeeded();
  await page.screenshot({ path: path.join(outDir, "serve_page.png"), fullPage: true });
} catch (e) {
  failures.push(String(e && e.stack ? e.stack : e));
} finally {
  await close();
}
const { code } = await stopServe(serve);
const err = serve.stderr();
check(code === 0, `imulab serve exited ${code} after SIGINT:\n${err}`);
check(/stopped: signal/.test(err) || /\(signal 2\)/.test(err), `no loop summary with the signal stop:\n${err}`);
check(/clients served/.test(err), `no server summary:\n${err}`);
report(failures, `ok: page live, 3D and charts moving; screenshot ${path.join(outDir, "serve_page.png")}`);
