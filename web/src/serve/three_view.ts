// The one three.js canvas set-up of `imulab serve`'s page (issue 7), shared
// by the board view (serve.ts) and the magnetometer sphere (mag_sphere.ts):
// a WebGL renderer in a host element, kept at the host's size, and a render
// loop on requestAnimationFrame that draws only when something changed
// (invalidate()), at most once per `minFrameIntervalMs`.
import * as THREE from "three";

export interface ThreeViewOptions {
  background: number;          // the scene's clear colour (the browser tests compare pixels to it)
  fov: number;                 // the camera's vertical field of view, degrees
  near: number;
  far: number;
  minFrameIntervalMs?: number; // 0 (default): every display frame that has a change
}

export class ThreeView {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera: THREE.PerspectiveCamera;
  private dirty = true;
  private lastRender = -Infinity;

  constructor(private host: HTMLElement, o: ThreeViewOptions) {
    // preserveDrawingBuffer: the browser tests read the pixels back.
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    host.appendChild(this.renderer.domElement);
    this.scene.background = new THREE.Color(o.background);
    this.camera = new THREE.PerspectiveCamera(o.fov, 1, o.near, o.far);
    new ResizeObserver(() => this.resize()).observe(host);
    this.resize();
    const interval = o.minFrameIntervalMs ?? 0;
    const loop = (now: number) => {
      if (this.dirty && now - this.lastRender >= interval) {
        this.renderer.render(this.scene, this.camera);
        this.dirty = false;
        this.lastRender = now;
      }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  // Draw again at the next display frame the interval allows.
  invalidate(): void { this.dirty = true; }

  get canvas(): HTMLCanvasElement { return this.renderer.domElement; }

  private resize(): void {
    const w = Math.max(this.host.clientWidth, 100), h = Math.max(this.host.clientHeight, 100);
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }
}

// A text label that always faces the camera: `fontPx` on a 64 px canvas,
// `size` scene units across.
export function label(text: string, color: string, fontPx: number, size: number): THREE.Sprite {
  const c = document.createElement("canvas");
  c.width = 64; c.height = 64;
  const g = c.getContext("2d");
  if (g) { g.fillStyle = color; g.font = `bold ${fontPx}px sans-serif`; g.textAlign = "center"; g.textBaseline = "middle"; g.fillText(text, 32, 34); }
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  s.scale.set(size, size, size);
  return s;
}
