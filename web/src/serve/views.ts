// The page side of `imulab serve`'s two 3D views (issue 7), the board and the
// magnetometer sphere: each rendered in its own worker (view_worker.ts)
// where the browser can hand a canvas to one (transferControlToOffscreen:
// Chromium 69+, Firefox 105+, Safari 17+), so the page's main thread never
// waits for their WebGL frames and the WebSocket's messages do not queue
// behind them (the measured reason the latency goal was missed:
// src/serve/README.md). Where it cannot, or a worker fails (no WebGL in
// workers), the view is drawn on the main thread from the same scene code.
// Both ways a render governor (render_governor.ts) keeps each view's
// renders to a share of the time.
//
// The page's address can say, after `#` (the server sees no fragment):
// `views=main` draws both views on the main thread anyway, `share=S` sets
// the governor's share (0 < S <= 1); bench_serve_browser --views/--share.
import { ThreeView, SceneOptions, hostSize } from "./three_view";
import { BoardScene, kBoardScene, Quaternion } from "./board_scene";
import { SphereScene, kSphereScene, kSphereMinIntervalMs } from "./mag_sphere";
import { kDefaultGovernor } from "./render_governor";
import type { Scene, SceneKind, SceneMessage, ToViewWorker, FromViewWorker, ViewSettings, MiddleOfPatch } from "./view_protocol";

const fragment = () => new URLSearchParams(typeof location !== "undefined" ? location.hash.slice(1) : "");

export function pageSettings(minIntervalMs: number): ViewSettings {
  const share = Number(fragment().get("share"));
  return { minIntervalMs, share: share > 0 && share <= 1 ? share : kDefaultGovernor.share };
}

// One 3D view in `host`. `onRendered(seq, wallS)`: a render happened at wall
// time `wallS` with the board orientation of frame `seq` (−1: none).
export class SceneView {
  where: "worker" | "main" = "main";
  renders = 0;
  costMs: number | null = null;  // the governor's mean render cost, ms
  private worker: Worker | null = null;
  private main: { view: ThreeView; scene: Scene } | null = null;
  private last = new Map<string, SceneMessage>();  // the newest of each kind, for a late switch to the main thread
  private waiting = new Map<number, (m: FromViewWorker) => void>();

  constructor(private host: HTMLElement, private kind: SceneKind, private options: SceneOptions, private capacity: number,
              private settings: ViewSettings, private onRendered: (seq: number, wallS: number) => void = () => {}) {
    const canvas = document.createElement("canvas");
    if (fragment().get("views") !== "main" && typeof Worker !== "undefined" && typeof canvas.transferControlToOffscreen === "function") {
      try { this.startWorker(canvas); return; } catch (err) { this.worker = null; console.warn(`${kind} view: no worker (${String(err)}); drawn on the main thread`); }
    }
    this.startMain();
  }

  private startWorker(canvas: HTMLCanvasElement): void {
    canvas.style.width = "100%"; canvas.style.height = "100%"; canvas.style.display = "block";
    this.host.appendChild(canvas);
    const offscreen = canvas.transferControlToOffscreen();
    const worker = new Worker("view_worker.js");
    this.worker = worker;
    this.where = "worker";
    this.host.dataset.renderer = this.where;  // for the tests
    const post = (m: ToViewWorker, transfer: Transferable[] = []) => worker.postMessage(m, transfer);
    const [w, h] = hostSize(this.host);
    post({ type: "init", scene: this.kind, canvas: offscreen, widthPx: w, heightPx: h, pixelRatio: window.devicePixelRatio || 1,
           capacity: this.capacity, settings: this.settings }, [offscreen]);
    new ResizeObserver(() => {
      if (this.worker !== worker) return;
      const [w, h] = hostSize(this.host);
      post({ type: "size", widthPx: w, heightPx: h, pixelRatio: window.devicePixelRatio || 1 });
    }).observe(this.host);
    const fail = (why: string) => {
      if (this.worker !== worker) return;
      console.warn(`${this.kind} view: its worker failed (${why}); drawn on the main thread`);
      worker.terminate();
      this.worker = null;
      canvas.remove();  // its control went to the worker: a new canvas for the main thread
      this.startMain();
    };
    worker.onmessage = (e: MessageEvent<FromViewWorker>) => {
      const m = e.data;
      if (m.type === "rendered") { this.renders = m.renders; this.costMs = m.costMs; this.onRendered(m.seq, m.wallS); }
      else if (m.type === "inspected") { const w = this.waiting.get(m.id); this.waiting.delete(m.id); if (w) w(m); }
      else fail(m.message);
    };
    worker.onerror = (e: ErrorEvent) => { e.preventDefault(); fail(e.message || "error event"); };
  }

  private startMain(): void {
    this.where = "main";
    this.host.dataset.renderer = this.where;
    const view = new ThreeView(this.host, { ...this.options, minFrameIntervalMs: this.settings.minIntervalMs, share: this.settings.share });
    const scene: Scene = this.kind === "board" ? new BoardScene(view) : new SphereScene(view, this.capacity);
    view.onRender = () => { this.renders++; this.costMs = view.costMs; this.onRendered(scene.seq, (performance.timeOrigin + performance.now()) / 1000); };
    this.main = { view, scene };
    for (const m of this.last.values()) scene.handle(m);
    view.invalidate();
  }

  send(m: SceneMessage): void {
    if (m.type !== "inspect") this.last.set(m.type, m);
    if (this.worker) this.worker.postMessage(m satisfies ToViewWorker);
    else if (this.main) {
      const reply = this.main.scene.handle(m);
      if (reply?.type === "inspected") { const w = this.waiting.get(reply.id); this.waiting.delete(reply.id); if (w) w(reply); }
      this.main.view.invalidate();
    }
  }

  // The sphere's patches as drawn (for the tests).
  private nextId = 1;
  inspect(): Promise<MiddleOfPatch[]> {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      const timer = setTimeout(() => { this.waiting.delete(id); reject(new Error(`${this.kind} view: no answer to inspect within 5 s`)); }, 5000);
      this.waiting.set(id, (m) => { clearTimeout(timer); resolve(m.type === "inspected" ? m.patches : []); });
      this.send({ type: "inspect", id });
    });
  }

  get canvas(): HTMLCanvasElement { return this.host.querySelector("canvas") as HTMLCanvasElement; }
}

// The board, turned by the fused orientation of frame `seq`.
export class BoardView extends SceneView {
  constructor(host: HTMLElement, onRendered: (seq: number, wallS: number) => void) {
    super(host, "board", kBoardScene, 0, pageSettings(0), onRendered);
  }
  setOrientation(q: Quaternion, seq: number): void { this.send({ type: "orientation", seq, q }); }
}

// The magnetometer sphere (mag_sphere.ts), turned by dragging.
export class MagSphereView extends SceneView {
  private yaw = 0;
  private pitch = 0;
  constructor(host: HTMLElement, capacity: number) {
    super(host, "sphere", kSphereScene, capacity, pageSettings(kSphereMinIntervalMs));
    // Drag to turn the view (the back of the sphere is otherwise hidden); on
    // the host, which keeps its events whichever canvas is in it.
    let drag: { x: number; y: number } | null = null;
    host.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY }; host.setPointerCapture(e.pointerId); });
    host.addEventListener("pointerup", () => { drag = null; });
    host.addEventListener("pointermove", (e) => {
      if (!drag) return;
      this.yaw += (e.clientX - drag.x) * 0.01;
      this.pitch = Math.max(-1.5, Math.min(1.5, this.pitch + (e.clientY - drag.y) * 0.01));
      drag = { x: e.clientX, y: e.clientY };
      this.send({ type: "turn", yaw: this.yaw, pitch: this.pitch });
    });
  }

  // `raw`, `corrected`: `count` points in µT, x y z packed; `radiusUT`: the
  // reference sphere's radius; `cells[i]` non-zero: cell i is covered. Copied
  // (the caller reuses its buffers) and cloned to the worker, not
  // transferred: the newest copy is kept for a switch to the main thread.
  update(raw: Float32Array, corrected: Float32Array, count: number, radiusUT: number, cells: Uint8Array): void {
    this.send({ type: "points", raw: raw.slice(0, 3 * count), corrected: corrected.slice(0, 3 * count), count, radiusUT, cells: cells.slice() });
  }
}
