// The render-rate governor of imulab serve's 3D views
// (web/src/serve/render_governor.ts) on injected costs and clock readings,
// in node: the next render is due cost/share after the last one (cost the
// running mean), within [minIntervalMs, maxIntervalMs]. Cases worked by hand.
//   node render_governor.mjs   (IMULAB_WEB_NODE_MODULES: esbuild)
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { report } from "./serve_helpers.mjs";

const require = createRequire(import.meta.url);
const esbuild = require(path.resolve(process.env.IMULAB_WEB_NODE_MODULES, "esbuild"));
const source = path.join(path.dirname(fileURLToPath(import.meta.url)), "../../web/src/serve/render_governor.ts");
const built = await esbuild.build({ entryPoints: [source], bundle: true, format: "esm", write: false, logLevel: "warning" });
const { RenderGovernor, kDefaultGovernor } = await import(`data:text/javascript;base64,${Buffer.from(built.outputFiles[0].text).toString("base64")}`);

const failures = [];
const near = (a, b, what) => { if (!(Math.abs(a - b) < 1e-9)) failures.push(`${what}: ${a}, want ${b}`); };
const is = (a, b, what) => { if (a !== b) failures.push(`${what}: ${a}, want ${b}`); };

// Renders per second over `seconds` of 60 Hz display frames from frame
// `first` on, each render costing cost(n) ms.
function rate(g, cost, seconds = 10, first = 0) {
  let n = 0;
  for (let k = first; k < first + seconds * 60; k++) {
    const now = k * (1000 / 60);
    if (g.due(now)) { g.started(now); g.measured(cost(n)); n++; }
  }
  return n / seconds;
}

{
  const g = new RenderGovernor({ share: 0.25, minIntervalMs: 0, maxIntervalMs: 100, smoothing: 1 });
  is(g.intervalMs(), 0, "no cost measured yet: every frame");
  is(g.due(0), true, "the first render");
  g.started(0);
  g.measured(3300);  // the first render compiles the shaders: not counted
  is(g.intervalMs(), 0, "after the first render (not counted)");
  g.measured(2);  // a GPU: 2 ms → 8 ms, under the 16.7 ms display frame
  near(g.intervalMs(), 8, "2 ms at share 0.25");
  is(g.due(7.9), false, "7.9 ms after");
  is(g.due(8), true, "8 ms after");
  g.measured(20);  // software WebGL: 20 ms → 80 ms
  near(g.intervalMs(), 80, "20 ms at share 0.25");
  g.measured(40);  // 160 ms, held at the 100 ms maximum
  near(g.intervalMs(), 100, "40 ms: the maximum interval");
}
{
  // A view's own limit (the sphere: 100 ms) holds even when renders are cheap.
  const g = new RenderGovernor({ share: 0.3, minIntervalMs: 100, maxIntervalMs: 100, smoothing: 0.2 });
  g.measured(1); g.measured(1);
  near(g.intervalMs(), 100, "the view's own 100 ms");
}
{
  // The running mean: 10 then 20 ms at weight 0.2 → 12 ms; one outlier moves it a fifth of the way.
  const g = new RenderGovernor({ share: 0.5, minIntervalMs: 0, maxIntervalMs: 1000, smoothing: 0.2 });
  g.measured(500); g.measured(10); g.measured(20);
  near(g.meanCostMs, 12, "running mean");
  near(g.intervalMs(), 24, "12 ms at share 0.5");
  g.measured(NaN); g.measured(-1);
  near(g.meanCostMs, 12, "a NaN or negative cost is ignored");
}
// At a 60 Hz display: a GPU's 1.5 ms renders run at the display rate (60/s),
// software WebGL's 15 ms at share 0.3 every 50 ms → every 3rd frame (20 a
// second), 40 ms ones at the 100 ms maximum → every 6th frame (10/s); over
// 10 s one more (the first render's cost is not counted, the second follows at once).
near(rate(new RenderGovernor(kDefaultGovernor), () => 1.5), 60, "1.5 ms renders: renders a second");
near(rate(new RenderGovernor(kDefaultGovernor), () => 15), 20.1, "15 ms renders: renders a second");
near(rate(new RenderGovernor(kDefaultGovernor), () => 40), 10.1, "40 ms renders: renders a second");
// Cheap, then expensive (the machine got busy), then cheap again: the rate follows.
{
  const g = new RenderGovernor(kDefaultGovernor);
  // 25 ms at 0.3: 83.3 ms, every 5th frame (12 a second) once the mean has settled.
  const fast = rate(g, () => 1.5, 2, 0), slow = rate(g, () => 25, 5, 120), again = rate(g, () => 1.5, 5, 420);
  is(fast, 60, "cheap at first");
  is(slow >= 12 && slow <= 13, true, `25 ms renders: ${slow} a second, want 12 (a little more while the mean rises)`);
  is(again >= 55 && again <= 60, true, `cheap again: ${again} a second, want back at the display rate`);
}
for (const bad of [{ share: 0 }, { share: 1.5 }, { smoothing: 0 }, { minIntervalMs: 50, maxIntervalMs: 10 }]) {
  let threw = "";
  try { new RenderGovernor({ ...kDefaultGovernor, ...bad }); } catch (e) { threw = String(e.message); }
  is(/^render governor: /.test(threw), true, `options ${JSON.stringify(bad)} refused with a named error (${threw})`);
}

report(failures, "ok: render governor: cost / share within the limits, the running mean, the rate at a 60 Hz display");
