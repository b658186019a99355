// The worker that renders one of `imulab serve`'s 3D views (issue 7), the
// board or the magnetometer sphere: it owns the view's OffscreenCanvas
// (from the page's transferControlToOffscreen) and renders it at the
// worker's animation frames when a message changed it, as often as the
// render governor allows (render_governor.ts). Why a worker: with software
// compositing (a browser without a GPU, as the headless tests) Chromium
// reads every changed WebGL canvas back for the compositor on the thread
// that drew it; on the page's main thread the WebSocket's messages waited
// behind that (arrival p99 89 ms, src/serve/README.md). Bundled as
// view_worker.js (web/CMakeLists.txt); the messages: view_protocol.ts.
import { SceneRenderer, governedLoop } from "./three_view";
import { BoardScene, kBoardScene } from "./board_scene";
import { SphereScene, kSphereScene } from "./mag_sphere";
import { RenderGovernor, kDefaultGovernor } from "./render_governor";
import type { Scene, ToViewWorker, FromViewWorker } from "./view_protocol";

interface WorkerScope {
  postMessage(m: FromViewWorker): void;
  onmessage: ((e: MessageEvent<ToViewWorker>) => void) | null;
  requestAnimationFrame?: (cb: (nowMs: number) => void) => number;
}
const scope = self as unknown as WorkerScope;
const post = (m: FromViewWorker) => scope.postMessage(m);

let view: SceneRenderer | null = null;
let scene: Scene | null = null;
let dirty = false;
let renders = 0;
let schedule: () => void = () => {};

// Chromium, Firefox and Safari give a dedicated worker requestAnimationFrame
// (paced by the display); without it, a 60 Hz timer.
const nextFrame = (cb: (nowMs: number) => void) => {
  if (scope.requestAnimationFrame) scope.requestAnimationFrame(cb);
  else setTimeout(() => cb(performance.now()), 1000 / 60);
};

scope.onmessage = (e) => {
  const m = e.data;
  try {
    switch (m.type) {
      case "init": {
        const v = new SceneRenderer(m.scene === "board" ? kBoardScene : kSphereScene, m.canvas);
        scene = m.scene === "board" ? new BoardScene(v) : new SphereScene(v, m.capacity);
        v.setSize(m.widthPx, m.heightPx, m.pixelRatio);
        view = v;
        const governor = new RenderGovernor({ ...kDefaultGovernor, minIntervalMs: m.settings.minIntervalMs, share: m.settings.share });
        schedule = governedLoop(nextFrame, governor, () => dirty, () => { dirty = false; v.render(); }, () => {
          renders++;
          post({ type: "rendered", seq: scene ? scene.seq : -1, wallS: (performance.timeOrigin + performance.now()) / 1000, renders, costMs: governor.meanCostMs });
        });
        break;
      }
      case "size":
        if (view) view.setSize(m.widthPx, m.heightPx, m.pixelRatio);
        break;
      default: {
        if (!scene) throw new Error("a scene message before init");
        const reply = scene.handle(m);
        if (reply) { post(reply); return; }  // an inspection changes nothing
      }
    }
    dirty = true;
    schedule();
  } catch (err) {
    post({ type: "error", message: `view worker: ${m.type}: ${String(err)}` });
  }
};
