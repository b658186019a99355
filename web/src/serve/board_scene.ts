// The board's 3D scene for `imulab serve` (issue 7): the SEN-10724 with its
// silkscreen axes, a level grid and a north mark, turned by the fused
// orientation. Built where it is rendered: in its worker (view_worker.ts,
// the page's usual path) or on the main thread (views.ts, where a browser
// cannot hand a canvas to a worker).
import * as THREE from "three";
import { SceneRenderer, SceneOptions, label } from "./three_view";
import type { Scene, SceneMessage, FromViewWorker } from "./view_protocol";

export type V3 = [number, number, number];
export type Quaternion = [number, number, number, number];  // scalar first, board → ENU

export const kBoardBackground = 0xeef1f4;
export const kBoardScene: SceneOptions = { background: kBoardBackground, fov: 40, near: 0.1, far: 100 };

// Frames. The stream's quaternion q rotates board → ENU (x east, y north,
// z up), scalar first. three.js is x right, y up, z towards the viewer; we
// map ENU into it with the proper rotation M: (e, n, u) → (e, u, −n), so
// east is right, up is up, north goes into the screen. A vector then maps as
// v₃ = M·R·v_board. The board's mesh is built with its own axes mapped by
// the same M (board x → three x, board y → three −z, board z → three y), so
// the object's rotation is M·R·Mᵀ, whose quaternion is (w, x, z, −y) of q:
// conjugating by M moves the vector part as M moves any vector.
export function threeQuaternion(q: Quaternion): THREE.Quaternion {
  const [w, x, y, z] = q;
  return new THREE.Quaternion(x, z, -y, w).normalize();  // three.js takes (x, y, z, w)
}
const boardAxis = (v: V3): THREE.Vector3 => new THREE.Vector3(v[0], v[2], -v[1]);  // M applied to board axes

// Fills `view`'s scene and places its camera; returns the board, to be turned.
export function buildBoardScene(view: SceneRenderer): THREE.Group {
  const scene = view.scene, camera = view.camera;
  camera.position.set(2.6, 2.2, 3.4);  // from the south-east, above
  camera.lookAt(0, 0, 0);
  scene.add(new THREE.AmbientLight(0xffffff, 0.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(3, 6, 4);
  scene.add(sun);
  const grid = new THREE.GridHelper(4, 8, 0x9aa4ae, 0xc8ced4);
  grid.position.y = -0.9;
  scene.add(grid);
  const north = label("N", "#555", 48, 0.35);
  north.position.set(0, -0.85, -2.1);  // ENU north → three −z
  scene.add(north);

  // The SEN-10724 is a 35 × 10 mm red board with the three chips in a row
  // along x; drawn 3.5 × 1 units, 0.1 thick.
  const board = new THREE.Group();
  const pcb = new THREE.Mesh(new THREE.BoxGeometry(3.5, 0.1, 1.0), new THREE.MeshStandardMaterial({ color: 0xc0262d, roughness: 0.7 }));
  board.add(pcb);
  const chip = new THREE.MeshStandardMaterial({ color: 0x222222, roughness: 0.5 });
  for (const x of [-1.1, 0, 1.1]) {
    const c = new THREE.Mesh(new THREE.BoxGeometry(0.45, 0.08, 0.45), chip);
    c.position.set(x, 0.09, 0);
    board.add(c);
  }
  // The silkscreen's axis arrows, from the board's centre.
  const axes: [V3, number, string, string][] = [
    [[1, 0, 0], 0xdd2222, "#dd2222", "x"], [[0, 1, 0], 0x11aa11, "#11aa11", "y"], [[0, 0, 1], 0x2233dd, "#2233dd", "z"]];
  for (const [v, color, css, name] of axes) {
    const dir = boardAxis(v);
    const length = name === "x" ? 2.3 : 1.3;
    board.add(new THREE.ArrowHelper(dir, new THREE.Vector3(0, 0.06, 0), length, color, 0.22, 0.12));
    const l = label(name, css, 48, 0.35);
    l.position.copy(dir.clone().multiplyScalar(length + 0.2)).add(new THREE.Vector3(0, 0.06, 0));
    board.add(l);
  }
  scene.add(board);
  return board;
}

// The board as a Scene (view_protocol.ts): turned by `orientation` messages.
export class BoardScene implements Scene {
  seq = -1;
  private board: THREE.Group;
  constructor(view: SceneRenderer) { this.board = buildBoardScene(view); }
  handle(m: SceneMessage): FromViewWorker | null {
    if (m.type === "orientation") { this.board.quaternion.copy(threeQuaternion(m.q)); this.seq = m.seq; }
    return null;
  }
}
