// Shared by the browser tests of imulab serve: start the program on a free
// port (--port 0: the kernel picks one, the program prints it), collect its
// stderr, stop it with SIGINT as Ctrl-C would, and read the WebGL canvas.
import { spawn } from "node:child_process";

export function startServe(imulab, args, what = "imulab serve") {
  const proc = spawn(imulab, ["serve", "--port", "0", ...args], { stdio: ["ignore", "pipe", "pipe"] });
  let stderr = "";
  const exited = new Promise((resolve) => proc.on("exit", (code, signal) => resolve({ code, signal })));
  const url = new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`${what}: no address printed within 20 s:\n${stderr}`)), 20000);
    proc.stderr.on("data", (d) => {
      stderr += d.toString();
      const m = /imulab serve: (http:\/\/127\.0\.0\.1:\d+\/)/.exec(stderr);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    exited.then(({ code }) => reject(new Error(`${what} exited (${code}) before serving:\n${stderr}`)));
  });
  url.catch(() => {});  // awaited by the test, which reports it
  return { proc, url, exited, stderr: () => stderr };
}

export async function stopServe(s) {
  s.proc.kill("SIGINT");
  const timer = setTimeout(() => s.proc.kill("SIGKILL"), 10000);
  const r = await s.exited;
  clearTimeout(timer);
  return r;
}

// A WebGL view's pixels (the board's by default, drawn with preserveDrawingBuffer): copied
// into a 2-D canvas, then a 64 × 48 grid of samples and the share of pixels
// that are not the background.
export async function boardPixels(page, selector = "#board canvas", background = [0xee, 0xf1, 0xf4]) {
  return page.evaluate(([selector, bg]) => {
    const gl = document.querySelector(selector);
    const c = document.createElement("canvas");
    c.width = gl.width; c.height = gl.height;
    const g = c.getContext("2d");
    g.drawImage(gl, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let other = 0;
    for (let i = 0; i < d.length; i += 4)
      if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30) other++;
    const grid = [];
    for (let y = 0; y < 48; y++) for (let x = 0; x < 64; x++) {
      const i = (Math.floor((y + 0.5) * c.height / 48) * c.width + Math.floor((x + 0.5) * c.width / 64)) * 4;
      grid.push(d[i], d[i + 1], d[i + 2]);
    }
    return { width: c.width, height: c.height, nonBackground: other / (c.width * c.height), grid };
  }, [selector, background]);
}

export function gridDifference(a, b) {
  let n = 0;
  for (let i = 0; i < a.grid.length; i += 3)
    if (Math.abs(a.grid[i] - b.grid[i]) + Math.abs(a.grid[i + 1] - b.grid[i + 1]) + Math.abs(a.grid[i + 2] - b.grid[i + 2]) > 30) n++;
  return n / (a.grid.length / 3);
}

export function quaternionAngleDeg(p, q) {
  const dot = Math.abs(p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3]);
  return 2 * Math.acos(Math.min(1, dot)) * 180 / Math.PI;
}

// A page that refuses every request not to the server under test, and
// records console errors.
export async function openPage(browser, url, failures) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  page.on("console", (m) => { if (m.type() === "error") failures.push(`console error: ${m.text()}`); });
  page.on("pageerror", (e) => failures.push(`page error: ${e.message}`));
  const origin = new URL(url).origin;
  await page.route("**/*", (route) => {
    const u = route.request().url();
    if (u.startsWith(origin)) return route.continue();
    failures.push(`network request outside the server: ${u}`);
    return route.abort();
  });
  return page;
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Waits until the magnetometer sphere covers more than `cells` cells, up to
// `timeoutMs`; true when it did. The tumble reaches a new cell after some
// seconds of emulated time, and on a loaded machine the page may see them
// late: a fixed sleep before comparing was flaky (CI, stop 12: 4 -> 4 cells).
export async function coverageRisesAbove(page, cells, timeoutMs = 40000) {
  try {
    await page.waitForFunction((n) => Number(document.querySelector("#magsphere").dataset.coveredCells) > n, cells,
                               { timeout: timeoutMs, polling: 200 });
    return true;
  } catch {
    return false;
  }
}

// The end of every serve browser test: each failure on its own FAIL line
// and exit status 1, or the test's one ok line.
export function report(failures, okMessage) {
  if (failures.length) {
    for (const f of failures) console.log(`FAIL ${f}`);
    process.exit(1);
  }
  console.log(okMessage);
}
