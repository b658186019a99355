// The messages between `imulab serve`'s page (serve.ts) and the worker that
// renders the board (board_worker.ts). The page keeps the WebSocket and
// the charts; the worker owns the board's canvas (transferControlToOffscreen)
// and renders it, so Chromium's software compositor reads that WebGL canvas
// back on the worker's thread and not on the page's, where messages wait
// behind it (src/serve/README.md, the latency measurements).
import type { Quaternion } from "./board_scene";

export type ToBoardWorker =
  | { type: "init"; canvas: OffscreenCanvas; widthPx: number; heightPx: number; pixelRatio: number }
  | { type: "size"; widthPx: number; heightPx: number; pixelRatio: number }
  | { type: "orientation"; seq: number; q: Quaternion };

export type FromBoardWorker =
  // After each render: the newest frame's orientation drawn, at the wall
  // clock (performance.timeOrigin + now(), seconds), and renders so far.
  | { type: "rendered"; seq: number; wallS: number; renders: number }
  | { type: "error"; message: string };
