// The worker that renders `imulab serve`'s board in 3D (issue 7): it owns
// the board's OffscreenCanvas (from the page's transferControlToOffscreen)
// and draws the board at the worker's animation frames when a new
// orientation came. Why a worker: with software compositing (a browser
// without a GPU, as the headless tests) Chromium reads every changed WebGL
// canvas back for the compositor on the thread that drew it; on the page's
// main thread the WebSocket's messages waited behind that (arrival p99
// 89 ms, src/serve/README.md). Bundled as board_worker.js (web/CMakeLists.txt).
import { SceneRenderer } from "./three_view";
import { buildBoardScene, kBoardScene, threeQuaternion } from "./board_scene";
import type { ToBoardWorker, FromBoardWorker } from "./board_protocol";

interface WorkerScope {
  postMessage(m: FromBoardWorker): void;
  onmessage: ((e: MessageEvent<ToBoardWorker>) => void) | null;
  requestAnimationFrame?: (cb: (now: number) => void) => number;
}
const scope = self as unknown as WorkerScope;
const post = (m: FromBoardWorker) => scope.postMessage(m);

let view: SceneRenderer | null = null;
let board: ReturnType<typeof buildBoardScene> | null = null;
let dirty = false;
let scheduled = false;
let seq = -1;      // the newest orientation's frame
let renders = 0;

// Chromium, Firefox and Safari give a dedicated worker requestAnimationFrame
// (paced by the canvas's display); without it, a 60 Hz timer.
const nextFrame = (cb: () => void) => (scope.requestAnimationFrame ? scope.requestAnimationFrame(cb) : setTimeout(cb, 1000 / 60));

function schedule(): void {
  if (scheduled) return;
  scheduled = true;
  nextFrame(() => {
    scheduled = false;
    if (!view || !dirty) return;
    dirty = false;
    view.render();
    renders++;
    post({ type: "rendered", seq, wallS: (performance.timeOrigin + performance.now()) / 1000, renders });
  });
}

scope.onmessage = (e) => {
  const m = e.data;
  try {
    switch (m.type) {
      case "init":
        view = new SceneRenderer(kBoardScene, m.canvas);
        board = buildBoardScene(view);
        view.setSize(m.widthPx, m.heightPx, m.pixelRatio);
        break;
      case "size":
        if (view) view.setSize(m.widthPx, m.heightPx, m.pixelRatio);
        break;
      case "orientation":
        if (board) board.quaternion.copy(threeQuaternion(m.q));
        seq = m.seq;
        break;
    }
    dirty = true;
    schedule();
  } catch (err) {
    post({ type: "error", message: `board worker: ${m.type}: ${String(err)}` });
  }
};
