// The messages between `imulab serve`'s page (serve.ts, worker_view.ts) and
// the workers that render its 3D views (view_worker.ts): the board and the
// magnetometer sphere, one worker each. The page keeps the WebSocket and the
// charts; a worker owns its view's canvas (transferControlToOffscreen) and
// renders it, so Chromium's software compositor reads that WebGL canvas back
// on the worker's thread, not on the page's, where messages waited behind it
// (src/serve/README.md, the latency measurements). The same scene messages
// drive a view drawn on the main thread (where a browser cannot hand a
// canvas to a worker).
import type { Quaternion } from "./board_scene";

export type SceneKind = "board" | "sphere";

export interface MiddleOfPatch { middle: [number, number, number]; green: boolean }  // three.js axes

export type SceneMessage =
  | { type: "orientation"; seq: number; q: Quaternion }                       // board
  | { type: "points"; raw: Float32Array; corrected: Float32Array; count: number; radiusUT: number; cells: Uint8Array }  // sphere
  | { type: "turn"; yaw: number; pitch: number }                               // sphere, dragged
  | { type: "inspect"; id: number };                                          // sphere, for the tests

export interface ViewSettings {
  minIntervalMs: number;  // the view's own limit (the sphere: 100 ms)
  share: number;          // the render governor's share (render_governor.ts)
}

export type ToViewWorker =
  | { type: "init"; scene: SceneKind; canvas: OffscreenCanvas; widthPx: number; heightPx: number; pixelRatio: number; capacity: number; settings: ViewSettings }
  | { type: "size"; widthPx: number; heightPx: number; pixelRatio: number }
  | SceneMessage;

export type FromViewWorker =
  // After each render: the newest board orientation's frame drawn (−1: none,
  // or not a board), at the wall clock (performance.timeOrigin + now(), s),
  // the renders so far and the governor's mean render cost (ms).
  | { type: "rendered"; seq: number; wallS: number; renders: number; costMs: number | null }
  | { type: "inspected"; id: number; patches: MiddleOfPatch[] }
  | { type: "error"; message: string };

// A scene built on a SceneRenderer: takes the scene messages; `seq` is the
// newest board orientation's frame (−1 for the sphere). A reply goes back to the page.
export interface Scene {
  readonly seq: number;
  handle(m: SceneMessage): FromViewWorker | null;
}
