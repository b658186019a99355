// The page's latency recorder (web/src/serve/latency.ts) on injected times,
// in node (no browser): a sample's latency at arrival is the arrival's wall
// time − (its stamp + hello's offset), and it counts as drawn only once the
// page's animation frame and a board render of its frame (or a later one)
// have both happened, at the later of the two. Worked by hand below.
//   node latency_recorder.mjs   (IMULAB_WEB_NODE_MODULES: esbuild)
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { report } from "./serve_helpers.mjs";

const require = createRequire(import.meta.url);
const esbuild = require(path.resolve(process.env.IMULAB_WEB_NODE_MODULES, "esbuild"));
const source = path.join(path.dirname(fileURLToPath(import.meta.url)), "../../web/src/serve/latency.ts");
const built = await esbuild.build({ entryPoints: [source], bundle: true, format: "esm", write: false, logLevel: "warning" });
const { LatencyRecorder, kLatencyCapacity } = await import(`data:text/javascript;base64,${Buffer.from(built.outputFiles[0].text).toString("base64")}`);

const failures = [];
const near = (a, b) => a !== null && b !== null && Math.abs(a - b) < 1e-6;
const same = (got, want, what) => {
  const ok = got.length === want.length && got.every((g, i) => (want[i] === null ? g === null : near(g, want[i])));
  if (!ok) failures.push(`${what}: got ${JSON.stringify(got)}, want ${JSON.stringify(want)}`);
};
const q = [1, 0, 0, 0];

// No mapping (a replay, an old server): nothing is recorded.
{
  const r = new LatencyRecorder();
  r.onFrame(100.03, { seq: 1, accel: [[0, 0, 0, 9.8]], gyro: [], fused: { q } });
  same(r.snapshot().accel.arrival_ms, [], "without an offset");
}

// Offset 100 s: the stick's t = 0 is wall 100.000.
{
  const r = new LatencyRecorder();
  r.offsetS = 100;
  // Frame 1: accelerometer at 0 and 10 ms, gyroscope at 4 ms, arriving at 100.030.
  r.onFrame(100.030, { seq: 1, accel: [[0.000, 0, 0, 9.8], [0.010, 0, 0, 9.8]], gyro: [[0.004, 0, 0, 0]], fused: { q } });
  let s = r.snapshot();
  same(s.accel.arrival_ms, [30, 20], "frame 1 accel at arrival");
  same(s.gyro.arrival_ms, [26], "frame 1 gyro at arrival");
  same(s.accel.draw_ms, [null, null], "nothing drawn yet");
  r.drawn(100.035);  // the page's animation frame: the board not yet
  same(r.snapshot().accel.draw_ms, [null, null], "drawn by the page, not yet by the board");
  r.boardDrawn(0, 100.036);  // a render of an earlier frame's orientation: not these samples
  same(r.snapshot().accel.draw_ms, [null, null], "a board render of frame 0");
  r.boardDrawn(1, 100.040);
  s = r.snapshot();
  same(s.accel.draw_ms, [40, 30], "frame 1 accel drawn at the board's 100.040");
  same(s.gyro.draw_ms, [36], "frame 1 gyro drawn");

  // Frame 2 (20 ms), then frame 3 (30 ms) without an orientation: frame 3 needs no board render.
  r.onFrame(100.050, { seq: 2, accel: [[0.020, 0, 0, 9.8]], gyro: [], fused: { q } });
  r.onFrame(100.052, { seq: 3, accel: [[0.030, 0, 0, 9.8]], gyro: [], fused: null });
  r.boardDrawn(1, 100.054);  // frame 1 again: frame 2 still waits
  r.drawn(100.055);
  s = r.snapshot();
  same(s.accel.arrival_ms, [30, 20, 30, 22], "frames 1-3 at arrival");
  same(s.accel.draw_ms, [40, 30, null, 25], "frame 2 waits for the board, frame 3 drawn by the page alone");
  r.boardDrawn(2, 100.070);
  same(r.snapshot().accel.draw_ms, [40, 30, 50, 25], "frame 2 drawn at the board's 100.070");

  // Board first, page later: drawn at the page's time. A render of a later frame covers earlier ones.
  r.onFrame(100.080, { seq: 4, accel: [[0.040, 0, 0, 9.8]], gyro: [], fused: { q } });
  r.onFrame(100.085, { seq: 5, accel: [[0.050, 0, 0, 9.8]], gyro: [], fused: { q } });
  r.boardDrawn(5, 100.090);
  same(r.snapshot().accel.draw_ms.slice(4), [null, null], "the board drew frames 4-5, the page not yet");
  r.drawn(100.100);
  same(r.snapshot().accel.draw_ms.slice(4), [60, 50], "frames 4-5 drawn at the page's 100.100");

  r.clear();
  same(r.snapshot().accel.arrival_ms, [], "after clear");
}

// The ring: past its capacity the oldest go, and the snapshot stays oldest first.
{
  const r = new LatencyRecorder();
  r.offsetS = 0;
  const extra = 5;
  for (let k = 0; k < kLatencyCapacity + extra; k++) r.onFrame(k * 0.01 + 0.001 * (k % 7), { seq: k, accel: [[k * 0.01, 0, 0, 0]], gyro: [], fused: { q } });
  r.boardDrawn(kLatencyCapacity + extra, 1e6);
  r.drawn(1e6);
  const s = r.snapshot();
  if (s.accel.arrival_ms.length !== kLatencyCapacity) failures.push(`ring holds ${s.accel.arrival_ms.length}, want ${kLatencyCapacity}`);
  // Slot j holds sample k = j + extra: arrival latency (k % 7) ms.
  const bad = s.accel.arrival_ms.findIndex((a, j) => !near(a, (j + extra) % 7));
  if (bad >= 0) failures.push(`ring slot ${bad}: ${s.accel.arrival_ms[bad]} ms, want ${(bad + extra) % 7}`);
  if (s.accel.draw_ms.some((d) => d === null)) failures.push("ring: samples left undrawn after renders of every frame");
}

report(failures, "ok: latency recorder: arrival, page and board draws, frames without orientation, the ring");
