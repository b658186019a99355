// How often a 3D view of `imulab serve`'s page may render (issue 7): at
// every display frame where rendering is cheap (a GPU: a render and its
// frame cost ~1–2 ms), less often where one costs a large share of the frame
// budget (software WebGL, as the headless tests' SwiftShader: 10–25 ms with
// the compositor's read-back). The rule: the views' renders may take at
// most `share` of the time, so the next render is due `cost / share` after
// the last one, with `cost` a running mean of the measured costs; never
// sooner than `minIntervalMs` (a view's own limit) and never later than
// `maxIntervalMs` (so the board still moves at 10 renders a second on the
// slowest machine). A view's first render is not counted: it compiles the
// shaders (seen: 3.3 s with SwiftShader on a loaded machine), once. Pure: tests/serve/render_governor.mjs drives it with
// injected costs and clock readings.

export interface GovernorOptions {
  share: number;          // the largest share of the time renders may take, (0, 1]
  minIntervalMs: number;  // a view's own lower limit (0: every display frame)
  maxIntervalMs: number;  // the upper limit
  smoothing: number;      // the running mean's weight of a new cost, (0, 1]
}

export const kDefaultGovernor: GovernorOptions = { share: 0.3, minIntervalMs: 0, maxIntervalMs: 100, smoothing: 0.2 };

export class RenderGovernor {
  private costMs: number | null = null;
  private lastRenderMs = -Infinity;
  private first = true;
  constructor(readonly o: GovernorOptions = kDefaultGovernor) {
    if (!(o.share > 0 && o.share <= 1)) throw new Error(`render governor: share ${o.share} is not in (0, 1]`);
    if (!(o.smoothing > 0 && o.smoothing <= 1)) throw new Error(`render governor: smoothing ${o.smoothing} is not in (0, 1]`);
    if (!(o.minIntervalMs >= 0 && o.maxIntervalMs >= o.minIntervalMs))
      throw new Error(`render governor: intervals min ${o.minIntervalMs} ms, max ${o.maxIntervalMs} ms`);
  }

  // The least time between the starts of two renders, ms.
  intervalMs(): number {
    const byCost = this.costMs === null ? 0 : this.costMs / this.o.share;
    return Math.min(this.o.maxIntervalMs, Math.max(this.o.minIntervalMs, byCost));
  }

  // May a render start at `nowMs`?
  due(nowMs: number): boolean { return nowMs - this.lastRenderMs >= this.intervalMs(); }

  // A render started at `startMs`.
  started(startMs: number): void { this.lastRenderMs = startMs; }

  // A render (with its frame's submission) took `costMs`.
  measured(costMs: number): void {
    if (!(costMs >= 0) || !isFinite(costMs)) return;
    if (this.first) { this.first = false; return; }  // the shaders' compilation
    this.costMs = this.costMs === null ? costMs : this.costMs + this.o.smoothing * (costMs - this.costMs);
  }

  get meanCostMs(): number | null { return this.costMs; }
}
