// Sample-to-browser latency of imulab serve (issue 7: "a benchmark of the
// latency from sample to browser at 100 Hz; goal: under 50 ms at the 99th
// percentile on the emulated stick"). Not a pass/fail test: it prints.
//
// One run: `imulab serve --bus sim` (the emulated stick in real time: the
// ADXL345 at 100 Hz, the ITG-3200 at 125 Hz, frames every 20 ms, the EKF),
// the page in Debian's headless Chromium (playwright-core, SwiftShader WebGL,
// as the serve browser tests), and at the same time one C++ WebSocket client
// (bench_serve_latency --connect) as the baseline: what the server and the
// transport cost without a browser. Both map a sample's acquisition stamp to
// the wall clock with the server's hello (realtime_offset_s, PROTOCOL.md);
// the page measures at its message event and at the next drawn animation
// frame (web/src/serve/serve.ts, LatencyRecorder). The mapping is checked
// in the same run against ping round trips (agreement within half the best
// round trip + the browser's 0.1 ms timer coarsening).
//   node bench_serve_browser.mjs IMULAB BENCH_SERVE_LATENCY [--seconds 20] [--warmup 3] [--views worker|main] [--share S]
// (IMULAB_WEB_NODE_MODULES=web/node_modules; `ninja bench_serve_browser` sets it.)
import { spawn } from "node:child_process";
import { launchChromium } from "../tests/web/chromium.mjs";
import { startServe, stopServe, openPage, sleep } from "../tests/serve/serve_helpers.mjs";

const args = process.argv.slice(2);
const [imulab, cppClient] = args;
const option = (name, fallback) => { const i = args.indexOf(name); return i >= 0 ? Number(args[i + 1]) : fallback; };
const seconds = option("--seconds", 20);
const warmup = option("--warmup", 3);
// --views main: the page draws its 3D views on the main thread (its fallback
// where a browser cannot render in a worker); --share S: the render governor's
// share (web/src/serve/render_governor.ts; 1: renders back to back). To compare in one sitting.
const text = (name) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : null; };
const fragment = [text("--views") ? `views=${text("--views")}` : null, text("--share") ? `share=${text("--share")}` : null].filter(Boolean).join("&");
if (!imulab || !cppClient || !(seconds > 0)) {
  console.error("usage: node bench_serve_browser.mjs IMULAB BENCH_SERVE_LATENCY [--seconds 20] [--warmup 3] [--views worker|main] [--share S]");
  process.exit(2);
}

// The same percentile as bench_serve_latency.cpp: sorted[min(n−1, ⌊p·n/100⌋)].
function percentile(values, p) {
  if (values.length === 0) return NaN;
  const v = [...values].sort((a, b) => a - b);
  return v[Math.min(v.length - 1, Math.floor((p / 100) * v.length))];
}
const summary = (v) => ({ n: v.length, p50_ms: percentile(v, 50), p90_ms: percentile(v, 90), p99_ms: percentile(v, 99), max_ms: percentile(v, 100) });

function runCppClient(port) {
  return new Promise((resolve, reject) => {
    const p = spawn(cppClient, ["--connect", String(port), "--seconds", String(seconds)], { stdio: ["ignore", "pipe", "pipe"] });
    let out = "", err = "";
    p.stdout.on("data", (d) => { out += d; });
    p.stderr.on("data", (d) => { err += d; });
    p.on("exit", (code) => (code === 0 ? resolve(JSON.parse(out)) : reject(new Error(`bench_serve_latency --connect exited ${code}: ${err}`))));
  });
}

const serve = startServe(imulab, ["--bus", "sim"], "imulab serve --bus sim");
const { browser, close } = await launchChromium();
const failures = [];
let result;
try {
  const url = await serve.url;
  const port = Number(new URL(url).port);
  const page = await openPage(browser, url, failures);
  await page.goto(fragment ? `${url}#${fragment}` : url, { waitUntil: "load" });
  await page.waitForFunction(() => window.imulabServe && window.imulabServe.state.frames > 10, null, { timeout: 20000 });
  // The page's first frames (three.js shader compiles, uPlot set-up) are not the steady
  // state: both 3D views' first renders (the compiles: seconds with SwiftShader on a loaded
  // machine, and in a worker they do not hold up the page, so they must be waited for), then the warm-up.
  await page.waitForFunction(() => window.imulabServe.view.renders >= 2 && window.imulabServe.mag.sphere.renders >= 2, null, { timeout: 60000, polling: 100 });
  await sleep(warmup * 1000);
  // Where the page's time goes: Chromium's own counters of its main thread
  // (DevTools protocol, Performance.getMetrics: cumulative seconds).
  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Performance.enable");
  const metrics = async () => Object.fromEntries((await cdp.send("Performance.getMetrics")).metrics.map((m) => [m.name, m.value]));
  await page.evaluate(() => window.imulabServe.latencyClear());
  const m0 = await metrics();
  const a0 = await page.evaluate(() => window.imulabServe.state.animationFrames);
  const board0 = await page.evaluate(() => window.imulabServe.view.renders);
  const charts0 = await page.evaluate(() => window.imulabServe.state.chartDraws);
  const cpp = runCppClient(port);
  await sleep(seconds * 1000);
  const m1 = await metrics();
  const a1 = await page.evaluate(() => window.imulabServe.state.animationFrames);
  const charts1 = await page.evaluate(() => window.imulabServe.state.chartDraws);
  const board1 = await page.evaluate(() => ({ renders: window.imulabServe.view.renders, where: window.imulabServe.view.where,
                                              costMs: window.imulabServe.view.costMs, sphereCostMs: window.imulabServe.mag.sphere.costMs,
                                              sphereWhere: window.imulabServe.mag.sphere.where }));
  const browserLatency = await page.evaluate(() => window.imulabServe.latency());
  const clock = await page.evaluate(() => window.imulabServe.clockCheck(50));
  const frames = await page.evaluate(() => window.imulabServe.state.frames);
  const busy = (name) => (m1[name] - m0[name]) / (m1.Timestamp - m0.Timestamp);
  result = { browser: browserLatency, clock, cpp: await cpp, frames,
             fps: (a1 - a0) / (m1.Timestamp - m0.Timestamp),
             chartRate: (charts1 - charts0) / (m1.Timestamp - m0.Timestamp),
             board: { ...board1, rate: (board1.renders - board0) / (m1.Timestamp - m0.Timestamp) },
             mainThread: { task: busy("TaskDuration"), script: busy("ScriptDuration"), layout: busy("LayoutDuration") + busy("RecalcStyleDuration") } };
} finally {
  await close();
  const r = await stopServe(serve);
  if (r.code !== 0) failures.push(`imulab serve exited ${r.code} (${r.signal}):\n${serve.stderr()}`);
}
if (failures.length) {
  console.error(`bench_serve_browser: ${failures.join("\n")}`);
  process.exit(1);
}

const { browser: b, clock, cpp } = result;
const row = (name, s) =>
  `  ${name.padEnd(34)} ${String(s.n).padStart(6)}  ${s.p50_ms.toFixed(2).padStart(7)}  ${s.p90_ms.toFixed(2).padStart(7)}  ` +
  `${s.p99_ms.toFixed(2).padStart(7)}  ${s.max_ms.toFixed(2).padStart(7)}`;
const drawn = (v) => v.filter((x) => x !== null);
console.log(`bench_serve_browser: ${seconds} s of imulab serve --bus sim (real time, frames every 20 ms, EKF) after ${warmup} s of warm-up;`);
console.log(`  headless Chromium (SwiftShader WebGL) and one C++ WebSocket client on the same server at once`);
console.log(`  clock mapping: hello's realtime_offset_s vs ${50} pings (best round trip ${clock.best_rtt_ms.toFixed(2)} ms): ` +
            `${((clock.ping_offset_s - clock.hello_offset_s) * 1000).toFixed(3)} ms apart`);
console.log(`  latency from acquisition to             n      p50      p90      p99      max   (ms)`);
for (const [sensor, rate] of [["accel", "accelerometer 100 Hz"], ["gyro", "gyroscope 125 Hz"]]) {
  const arrival = summary(b[sensor].arrival_ms), draw = summary(drawn(b[sensor].draw_ms)), base = cpp[sensor];
  console.log(`  ${rate}`);
  console.log(row("browser, message event", arrival));
  console.log(row("browser, next drawn frame", draw));
  console.log(row("C++ client (baseline)", base));
  // The goal is sample to browser: the message in the page (arrival).
  // Drawn adds the wait for the next render, which depends on the GPU: reported beside it.
  console.log(`    goal p99 < 50 ms, sample to browser: arrival ${(arrival.p99_ms / 50).toFixed(2)} of it: ` +
              `${arrival.p99_ms < 50 ? "met" : "NOT met"} (drawn: ${(draw.p99_ms / 50).toFixed(2)} of it)` +
              `;  browser / C++: p50 ${(arrival.p50_ms / base.p50_ms).toFixed(2)} (draw ${(draw.p50_ms / base.p50_ms).toFixed(2)}), ` +
              `p99 ${(arrival.p99_ms / base.p99_ms).toFixed(2)} (draw ${(draw.p99_ms / base.p99_ms).toFixed(2)})`);
}
const mt = result.mainThread;
const where = (w) => (w === "worker" ? "in its worker (OffscreenCanvas)" : "on the main thread");
const cost = (c) => (c === null ? "–" : c.toFixed(1));
console.log(`  board: ${result.board.rate.toFixed(1)} renders a second, ${where(result.board.where)}, mean render cost ${cost(result.board.costMs)} ms; ` +
            `sphere ${where(result.board.sphereWhere)}, ${cost(result.board.sphereCostMs)} ms (the governor's measure)` +
            (fragment ? `; page #${fragment}` : ""));
console.log(`  page: ${result.fps.toFixed(1)} animation frames a second, the charts drawn ${result.chartRate.toFixed(1)} times a second; its main thread busy ${(mt.task * 100).toFixed(0)} % of the time (script ${(mt.script * 100).toFixed(0)} %, ` +
            `style and layout ${(mt.layout * 100).toFixed(0)} %; Chromium's Performance.getMetrics)`);
console.log(`  machine load average at the end: ${(await import("node:os")).loadavg()[0].toFixed(1)} (${(await import("node:os")).cpus().length} CPUs)`);
// The acquisition's own account (its stderr at the stop): a loaded machine shows as
// wake-up lateness and skipped periods, and the ITG-3200 (read when due, no FIFO)
// then loses samples that the ADXL345's FIFO keeps.
for (const line of serve.stderr().split("\n"))
  if (/^(wake-up lateness|overruns|loop: period)|^imulab serve: (accelerometer|gyroscope):|clients served/.test(line))
    console.log(`  imulab serve: ${line.replace(/^imulab serve: /, "")}`);
console.log(`  page: ${result.frames} frames received; undrawn samples at the end: ` +
            `${b.accel.draw_ms.length - drawn(b.accel.draw_ms).length + b.gyro.draw_ms.length - drawn(b.gyro.draw_ms).length}`);
