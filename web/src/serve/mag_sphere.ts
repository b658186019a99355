// The magnetometer's samples in 3D for `imulab serve` (issue 7): the
// measured and the corrected points around a reference sphere whose radius
// is the corrected field's mean norm, and the 60 coverage cells of the
// sphere of directions drawn on it, green once a corrected sample points
// into them, so a person turning the board sees which directions are still
// missing (the picture PJRC's MotionCal gives; the thesis's Figs. 8-9 are
// its XY projection, kept beside it in serve.ts).
import * as THREE from "three";
import { SceneRenderer, SceneOptions, label } from "./three_view";
import type { Scene, SceneMessage, FromViewWorker, MiddleOfPatch } from "./view_protocol";

export type V3 = [number, number, number];

// The coverage cells: 5 bands of equal area × 12 sectors of 30° of azimuth.
// Equal steps in z/|v| give equal areas (Archimedes: a sphere's zone has
// the area 2πR·h of its height h), so every cell is 1/60 of the sphere.
export const kBands = 5;
export const kSectors = 12;
export const kCells = kBands * kSectors;

export function coverageCell(v: V3): number {
  const n = Math.hypot(v[0], v[1], v[2]) || 1;
  const band = Math.min(kBands - 1, Math.floor(((v[2] / n + 1) / 2) * kBands));
  const az = Math.atan2(v[1], v[0]);
  const sector = Math.min(kSectors - 1, Math.floor(((az + Math.PI) / (2 * Math.PI)) * kSectors));
  return band * kSectors + sector;
}

// Board axes into three.js as BoardView maps them (serve.ts): board z up
// (three y), board x right (three x), board y into the screen (three −z).
const toThree = (x: number, y: number, z: number): THREE.Vector3 => new THREE.Vector3(x, z, -y);

// One cell's patch on the unit sphere, a little inside its bounds so the
// grid between cells shows.
function cellGeometry(band: number, sector: number): THREE.BufferGeometry {
  const steps = 4, gapZ = 0.012, gapAz = 0.02;
  const z0 = -1 + (2 * band) / kBands + gapZ, z1 = -1 + (2 * (band + 1)) / kBands - gapZ;
  const a0 = -Math.PI + (2 * Math.PI * sector) / kSectors + gapAz, a1 = -Math.PI + (2 * Math.PI * (sector + 1)) / kSectors - gapAz;
  const pos: number[] = [];
  for (let i = 0; i <= steps; i++) for (let j = 0; j <= steps; j++) {
    const z = z0 + ((z1 - z0) * i) / steps, a = a0 + ((a1 - a0) * j) / steps;
    const r = Math.sqrt(Math.max(0, 1 - z * z));
    const p = toThree(r * Math.cos(a), r * Math.sin(a), z);
    pos.push(p.x, p.y, p.z);
  }
  const index: number[] = [];
  for (let i = 0; i < steps; i++) for (let j = 0; j < steps; j++) {
    const k = i * (steps + 1) + j;
    index.push(k, k + 1, k + steps + 1, k + 1, k + steps + 2, k + steps + 1);
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
  g.setIndex(index);
  return g;
}

export const kSphereBackground = 0xf4f6f8;
export const kSphereScene: SceneOptions = { background: kSphereBackground, fov: 35, near: 0.05, far: 100 };
// At most 10 renders a second: its 6000-point clouds change at the
// magnetometer's rate (3-75 Hz), and software WebGL renders on the CPU.
export const kSphereMinIntervalMs = 100;

// The sphere as a Scene (view_protocol.ts), rendered in its worker or on
// the main thread: `points` puts the clouds and the cells' colours, `turn`
// the dragged view, `inspect` reports each patch's middle vertex and colour
// (the browser test checks every patch is drawn in its own cell).
export class SphereScene implements Scene {
  readonly seq = -1;
  private world = new THREE.Group();  // turned by dragging
  private patches: THREE.Mesh[] = [];
  private covered = new THREE.MeshBasicMaterial({ color: 0x2f9a4a, transparent: true, opacity: 0.55, side: THREE.DoubleSide, depthWrite: false });
  private missing = new THREE.MeshBasicMaterial({ color: 0xb8bec6, transparent: true, opacity: 0.28, side: THREE.DoubleSide, depthWrite: false });
  private rawPoints: THREE.Points;
  private calPoints: THREE.Points;

  // `capacity`: the most points either cloud will hold (the ring buffer's size).
  constructor(private view: SceneRenderer, capacity: number) {
    for (let b = 0; b < kBands; b++) for (let s = 0; s < kSectors; s++) {
      const m = new THREE.Mesh(cellGeometry(b, s), this.missing);
      this.patches.push(m);
      this.world.add(m);
    }
    // The board's axes through the sphere, coloured as on the board view.
    const axes: [V3, number, string, string][] = [
      [[1, 0, 0], 0xdd2222, "#dd2222", "x"], [[0, 1, 0], 0x11aa11, "#11aa11", "y"], [[0, 0, 1], 0x2233dd, "#2233dd", "z"]];
    for (const [v, color, css, name] of axes) {
      const d = toThree(v[0], v[1], v[2]);
      const line = new THREE.BufferGeometry().setFromPoints([d.clone().multiplyScalar(-1.25), d.clone().multiplyScalar(1.25)]);
      this.world.add(new THREE.Line(line, new THREE.LineBasicMaterial({ color })));
      const l = label(name, css, 44, 0.22);
      l.position.copy(d.clone().multiplyScalar(1.38));
      this.world.add(l);
    }
    const cloud = (color: number) => {
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(capacity * 3), 3));
      g.setDrawRange(0, 0);
      const p = new THREE.Points(g, new THREE.PointsMaterial({ color, size: 3, sizeAttenuation: false }));
      p.frustumCulled = false;  // the positions change in place; the bounding sphere is not kept up
      this.world.add(p);
      return p;
    };
    this.rawPoints = cloud(0xc82828);
    this.calPoints = cloud(0x1e46c8);
    view.scene.add(this.world);

    this.fit(1.3);
  }

  handle(m: SceneMessage): FromViewWorker | null {
    switch (m.type) {
      case "points": this.update(m.raw, m.corrected, m.count, m.radiusUT, m.cells); return null;
      case "turn": this.world.rotation.set(m.pitch, m.yaw, 0, "XYZ"); return null;
      case "inspect": {
        const patches: MiddleOfPatch[] = this.patches.map((p) => {
          const a = p.geometry.getAttribute("position");
          const k = Math.floor(a.count / 2);
          return { middle: [a.getX(k), a.getY(k), a.getZ(k)], green: p.material === this.covered };
        });
        return { type: "inspected", id: m.id, patches };
      }
      default: return null;
    }
  }

  // The camera far enough to see points out to `extent` sphere radii.
  private fit(extent: number): void {
    const camera = this.view.camera;
    const d = (Math.max(extent, 1.3) * 1.15) / Math.sin((camera.fov * Math.PI) / 360);
    camera.position.copy(new THREE.Vector3(2.6, 2.2, 3.4).normalize().multiplyScalar(d));  // as the board view
    camera.lookAt(0, 0, 0);
  }

  // `raw`, `corrected`: `count` points in µT, x y z packed; `radiusUT`: the
  // reference sphere's radius (1 unit in the scene); `cells[i]` non-zero:
  // cell i is covered.
  private update(raw: Float32Array, corrected: Float32Array, count: number, radiusUT: number, cells: Uint8Array): void {
    const r = radiusUT > 0 ? radiusUT : 1;
    // The camera frames the sphere and the corrected points, and the measured
    // ones out to 1.6 radii only: the live fit from a short arc has a sphere
    // far smaller than the field (its centre sits near the arc), and framing
    // the measured points then left the sphere a dot. The XY plot shows them all.
    let extent = 1;
    const put = (p: THREE.Points, src: Float32Array, limit: number) => {
      const a = p.geometry.getAttribute("position") as THREE.BufferAttribute;
      const dst = a.array as Float32Array;
      for (let i = 0; i < count; i++) {
        const x = src[3 * i] / r, y = src[3 * i + 1] / r, z = src[3 * i + 2] / r;
        dst[3 * i] = x; dst[3 * i + 1] = z; dst[3 * i + 2] = -y;  // toThree, unrolled
        extent = Math.max(extent, Math.min(limit, Math.hypot(x, y, z)));
      }
      a.needsUpdate = true;
      p.geometry.setDrawRange(0, count);
    };
    put(this.rawPoints, raw, 1.6);
    put(this.calPoints, corrected, Infinity);
    cells.forEach((c, i) => { this.patches[i].material = c ? this.covered : this.missing; });
    this.fit(extent);
  }
}
