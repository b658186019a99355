// Sample-to-browser latency of `imulab serve`'s page (issue 7;
// bench/bench_serve_browser.mjs). The server stamps every sample with its
// acquisition clock (CLOCK_MONOTONIC since the stick started) and says in
// `hello` how that clock maps to CLOCK_REALTIME (realtime_offset_s,
// src/serve/PROTOCOL.md). On the same machine the browser's
// performance.timeOrigin (the wall clock when the page, or the worker,
// started) + performance.now() (monotonic since) is that wall clock, so a
// sample's latency is the browser's time minus t_s + offset. Measured per
// accelerometer and gyroscope sample at two points: when its frame's message
// event starts (before the JSON parse), and when it is drawn: both the end
// of the page's next requestAnimationFrame callback (the charts' draw calls
// issued) and the board's render of that frame's orientation or a later one
// (in the board's worker, or on the main thread; its draw calls issued) have
// happened. The compositor's presentation, up to a vsync later, is not seen
// by a page. A fixed ring: nothing grows, a few operations a sample.
// Pure (no DOM): tests/serve/latency_recorder.mjs drives it with known times.

export const wallNowS = (): number => (performance.timeOrigin + performance.now()) / 1000;
export const kLatencyCapacity = 1 << 15;  // 5 min of the 100 Hz accelerometer and 125 Hz gyroscope
export const kSensorCodes = { accel: 0, gyro: 1 } as const;

// What the recorder needs of a frame (PROTOCOL.md's `frame`): its sequence
// number, the samples' stamps (element 0 of each), and whether it moves the
// board (a fused orientation).
export interface LatencyFrame { seq: number; accel: number[][]; gyro: number[][]; fused: unknown }

export interface LatencySnapshot {
  offset_s: number | null;
  accel: { arrival_ms: number[]; draw_ms: (number | null)[] };
  gyro: { arrival_ms: number[]; draw_ms: (number | null)[] };
}

export class LatencyRecorder {
  offsetS: number | null = null;
  private sensor = new Uint8Array(kLatencyCapacity);
  private seq = new Float64Array(kLatencyCapacity);
  private arrivalMs = new Float64Array(kLatencyCapacity);
  private arrivalWallS = new Float64Array(kLatencyCapacity);
  private pageDrawnWallS = new Float64Array(kLatencyCapacity);   // NaN: not yet
  private boardDrawnWallS = new Float64Array(kLatencyCapacity);  // NaN: not yet
  private head = 0;          // next slot
  private count = 0;         // filled slots
  private pageUndrawn = 0;   // the newest `pageUndrawn` slots wait for the page's drawn frame
  private boardUndrawn = 0;  // the newest `boardUndrawn` slots wait for a board render

  onFrame(arrivalWallS: number, f: LatencyFrame): void {
    if (this.offsetS === null) return;  // a replay or an old server: no mapping
    // A frame without an orientation does not change the board: nothing to wait for.
    const boardWallS = f.fused ? NaN : arrivalWallS;
    for (const s of f.accel) this.push(kSensorCodes.accel, f.seq, arrivalWallS, s[0], boardWallS);
    for (const s of f.gyro) this.push(kSensorCodes.gyro, f.seq, arrivalWallS, s[0], boardWallS);
  }

  private push(sensor: number, seq: number, arrivalWallS: number, tS: number, boardWallS: number): void {
    const i = this.head;
    this.sensor[i] = sensor;
    this.seq[i] = seq;
    this.arrivalWallS[i] = arrivalWallS;
    this.arrivalMs[i] = (arrivalWallS - (tS + (this.offsetS as number))) * 1000;
    this.pageDrawnWallS[i] = NaN;
    this.boardDrawnWallS[i] = boardWallS;
    this.head = (i + 1) % kLatencyCapacity;
    this.count = Math.min(this.count + 1, kLatencyCapacity);
    this.pageUndrawn = Math.min(this.pageUndrawn + 1, kLatencyCapacity);
    // Slots that need no render are skipped over when a render comes (below).
    this.boardUndrawn = Math.min(this.boardUndrawn + 1, kLatencyCapacity);
  }

  // The page's animation frame ended at `wallS`: every sample received so far is in its charts.
  drawn(wallS: number): void {
    for (let k = 1; k <= this.pageUndrawn; k++) this.pageDrawnWallS[(this.head - k + kLatencyCapacity) % kLatencyCapacity] = wallS;
    this.pageUndrawn = 0;
  }

  // The board was rendered at `wallS` with the orientation of frame `seq`:
  // the samples of that frame and of earlier ones are on it. Oldest first,
  // up to the first slot of a later frame (frames arrive in order).
  boardDrawn(seq: number, wallS: number): void {
    while (this.boardUndrawn > 0) {
      const i = (this.head - this.boardUndrawn + kLatencyCapacity) % kLatencyCapacity;
      if (this.seq[i] > seq) break;
      if (isNaN(this.boardDrawnWallS[i])) this.boardDrawnWallS[i] = wallS;
      this.boardUndrawn--;
    }
  }

  clear(): void { this.head = 0; this.count = 0; this.pageUndrawn = 0; this.boardUndrawn = 0; }

  // Oldest first, per sensor: latency at arrival and at draw (null: not drawn yet), ms.
  snapshot(): LatencySnapshot {
    const out: LatencySnapshot = { offset_s: this.offsetS, accel: { arrival_ms: [], draw_ms: [] }, gyro: { arrival_ms: [], draw_ms: [] } };
    const first = this.count < kLatencyCapacity ? 0 : this.head;
    for (let k = 0; k < this.count; k++) {
      const i = (first + k) % kLatencyCapacity;
      const o = this.sensor[i] === kSensorCodes.accel ? out.accel : out.gyro;
      o.arrival_ms.push(this.arrivalMs[i]);
      const drawnWallS = Math.max(this.pageDrawnWallS[i], this.boardDrawnWallS[i]);  // NaN if either is
      o.draw_ms.push(isNaN(drawnWallS) ? null : this.arrivalMs[i] + (drawnWallS - this.arrivalWallS[i]) * 1000);
    }
    return out;
  }
}
