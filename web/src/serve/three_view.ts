// The three.js canvas set-up of `imulab serve`'s page (issue 7), shared by
// the board view (serve.ts on the page, board_worker.ts in a worker) and the
// magnetometer sphere (mag_sphere.ts): one WebGL renderer and its scene and
// camera (SceneRenderer, which runs on the page's main thread or in a
// worker), and on the main thread a view kept at its host element's size
// with a render loop on requestAnimationFrame that draws only when
// something changed (invalidate()), at most once per `minFrameIntervalMs`.
import * as THREE from "three";
import { RenderGovernor, kDefaultGovernor } from "./render_governor";

export interface SceneOptions {
  background: number;          // the scene's clear colour (the browser tests compare pixels to it)
  fov: number;                 // the camera's vertical field of view, degrees
  near: number;
  far: number;
}

export interface ThreeViewOptions extends SceneOptions {
  minFrameIntervalMs?: number; // 0 (default): every display frame that has a change
  share?: number;              // the render governor's share of the time (render_governor.ts)
}

// Renders `render` at the display's frames (`nextFrame`) while `dirty()`,
// as often as `governor` allows. A render's cost is measured from the start
// of its frame callback to the first task after it: with the frame's
// submission, where software compositing reads the WebGL canvas back (on a
// main thread that includes the page's other drawing of that frame, which
// delays messages just the same). `rendered()` after each render.
export function governedLoop(nextFrame: (cb: (nowMs: number) => void) => void, governor: RenderGovernor,
                             dirty: () => boolean, render: () => void, rendered: () => void): () => void {
  let scheduled = false;
  const frame = (nowMs: number) => {
    scheduled = false;
    if (!dirty()) return;
    if (!governor.due(nowMs)) { schedule(); return; }
    governor.started(nowMs);
    const t0 = performance.now();
    render();
    setTimeout(() => governor.measured(performance.now() - t0), 0);
    rendered();
  };
  const schedule = () => { if (!scheduled) { scheduled = true; nextFrame(frame); } };
  return schedule;  // call when something changed
}

// The renderer, scene and camera, on a canvas of the page or an
// OffscreenCanvas a worker got from transferControlToOffscreen().
export class SceneRenderer {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera: THREE.PerspectiveCamera;

  constructor(o: SceneOptions, canvas?: OffscreenCanvas) {
    // preserveDrawingBuffer: the browser tests read the pixels back (from a
    // worker's canvas too: the page's placeholder shows its last frame).
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true, ...(canvas ? { canvas } : {}) });
    this.scene.background = new THREE.Color(o.background);
    this.camera = new THREE.PerspectiveCamera(o.fov, 1, o.near, o.far);
  }

  // The drawing buffer `widthPx` × `heightPx` CSS pixels at `pixelRatio`
  // device pixels each. The element's CSS size is not touched (an
  // OffscreenCanvas has none; the page sizes its canvas by style).
  setSize(widthPx: number, heightPx: number, pixelRatio: number): void {
    this.renderer.setPixelRatio(pixelRatio);
    this.renderer.setSize(widthPx, heightPx, false);
    this.camera.aspect = widthPx / heightPx;
    this.camera.updateProjectionMatrix();
  }

  render(): void { this.renderer.render(this.scene, this.camera); }
}

// A host element's size in CSS pixels, at least 100 × 100.
export const hostSize = (host: HTMLElement): [number, number] => [Math.max(host.clientWidth, 100), Math.max(host.clientHeight, 100)];

// A canvas rendered on the main thread: kept at its host's size, drawn on
// requestAnimationFrame when invalidated.
export class ThreeView extends SceneRenderer {
  private dirty = true;
  private governor: RenderGovernor;
  private schedule: () => void;
  onRender: (() => void) | null = null;  // after each render

  constructor(private host: HTMLElement, o: ThreeViewOptions) {
    super(o);
    const c = this.renderer.domElement;
    c.style.width = "100%"; c.style.height = "100%"; c.style.display = "block";
    host.appendChild(c);
    this.governor = new RenderGovernor({ ...kDefaultGovernor, minIntervalMs: o.minFrameIntervalMs ?? 0, share: o.share ?? kDefaultGovernor.share });
    this.schedule = governedLoop((cb) => requestAnimationFrame(cb), this.governor, () => this.dirty,
                                 () => { this.dirty = false; this.render(); }, () => this.onRender?.());
    new ResizeObserver(() => this.resize()).observe(host);
    this.resize();
  }

  // Draw again at the next display frame the governor allows.
  invalidate(): void { this.dirty = true; this.schedule(); }

  get costMs(): number | null { return this.governor.meanCostMs; }

  get canvas(): HTMLCanvasElement { return this.renderer.domElement; }

  private resize(): void {
    const [w, h] = hostSize(this.host);
    this.setSize(w, h, window.devicePixelRatio || 1);
    this.invalidate();
  }
}

// A text label that always faces the camera: `fontPx` on a 64 px canvas,
// `size` scene units across. An OffscreenCanvas where there is no document
// (in a worker).
export function label(text: string, color: string, fontPx: number, size: number): THREE.Sprite {
  const c = typeof document !== "undefined" ? Object.assign(document.createElement("canvas"), { width: 64, height: 64 }) : new OffscreenCanvas(64, 64);
  const g = c.getContext("2d") as CanvasRenderingContext2D | OffscreenCanvasRenderingContext2D | null;
  if (g) { g.fillStyle = color; g.font = `bold ${fontPx}px sans-serif`; g.textAlign = "center"; g.textBaseline = "middle"; g.fillText(text, 32, 34); }
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  s.scale.set(size, size, size);
  return s;
}
