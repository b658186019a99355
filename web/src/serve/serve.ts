// The live view of `imulab serve` (issue 7): the board in 3D turned by the
// fused orientation, the thesis's per-sensor angles beside it, strip charts,
// the magnetometer's calibration picture and the loop's health, fed by the
// WebSocket stream of src/serve/PROTOCOL.md (version 1).
import uPlot from "uplot";
import { coverageCell, kCells } from "./mag_sphere";
import { BoardView, MagSphereView, pageSettings } from "./views";
import { RenderGovernor, kDefaultGovernor } from "./render_governor";
import { LatencyRecorder, wallNowS } from "./latency";

// ---- the messages (src/serve/PROTOCOL.md) --------------------------------
type V3 = [number, number, number];
interface Hello {
  type: "hello"; version: number; source: string; description: string; method: string;
  filter: string | null; calibrated: boolean; frame_period_s: number; sensors: string[];
  replay: { duration_s: number } | null;
  realtime_offset_s?: number | null;  // CLOCK_REALTIME − the stream's clock at connect (absent from older servers)
}
interface Angles {
  method: string; tilt_x_deg: number | null; tilt_y_deg: number | null; heading_deg: number | null;
  rotated_deg: number | null; gyro_angle_deg: V3 | null; gyro_state: string;
}
interface Fused { filter: string; q: [number, number, number, number]; gyro_bias_rad_s: V3; flags: number }
interface Frame {
  type: "frame"; version: number; seq: number; t_s: number | null;
  accel: [number, number, number, number][]; gyro: [number, number, number, number][];
  mag: [number, number, number, number, number, number, number][];
  angles: Angles | null; fused: Fused | null;
}
interface Counters { samples: number; bus_errors: number; saturated: number; overflows: number; config_mismatches: number }
interface SensorHealth { samples: number; gaps: number; saturated: number; processing_errors: number; device: Counters }
interface Health {
  type: "health"; version: number; sensors: Record<string, SensorHealth>;
  loop: { period_us: number; cycles: number; overruns: number; skipped_periods: number; max_lateness_us: number;
          lateness_bin_us: number; lateness_bins: number[] } | null;
  server: { clients: number; frames_dropped: number };
}
interface ReplayState { type: "replay"; version: number; playing: boolean; speed: number; position_s: number; duration_s: number; at_end: boolean }
interface ErrorMessage { type: "error"; version: number; message: string }
interface Pong { type: "pong"; version: number; id: number; server_time_s: number }
type Message = Hello | Frame | Health | ReplayState | ErrorMessage | Pong;
const kVersion = 1;

function el<T extends HTMLElement>(id: string): T {
  const e = document.getElementById(id);
  if (!e) throw new Error(`#${id} missing from index.html`);
  return e as T;
}
const fmt = (v: number | null | undefined, digits = 1): string => (v === null || v === undefined || !isFinite(v) ? "–" : v.toFixed(digits));
const deg = 180 / Math.PI;

// ---- the board in 3D: views.ts (BoardView), board_scene.ts ----------------

// Roll, pitch, heading of the fused orientation in the README's convention
// (heading of board x from north clockwise, pitch x-up positive, roll
// right-side-down positive), from the board axes in ENU.
function eulerFromQuaternion(q: [number, number, number, number]): [number, number, number] {
  const [w, x, y, z] = q;
  // Columns of R (board → ENU): board x and y, and the up components of y and z.
  const xe = 1 - 2 * (y * y + z * z), xn = 2 * (x * y + w * z), xu = 2 * (x * z - w * y);
  const yu = 2 * (y * z + w * x), zu = 1 - 2 * (x * x + y * y);
  const heading = (Math.atan2(xe, xn) * deg + 360) % 360;
  const pitch = Math.asin(Math.max(-1, Math.min(1, xu))) * deg;
  const roll = Math.atan2(yu, zu) * deg;
  return [roll, pitch, heading];
}

// ---- strip charts ------------------------------------------------------------
class Strip {
  readonly plot: uPlot;
  private cols: number[][];
  constructor(host: HTMLElement, title: string, unit: string, names: string[], colors: string[]) {
    this.cols = [[], ...names.map(() => [])];
    const opts: uPlot.Options = {
      title: `${title} (${unit})`, width: 440, height: 200,
      scales: { x: { time: false } },
      axes: [{ label: "t (s)" }, { label: unit, size: 60 }],
      series: [{ label: "t (s)" }, ...names.map((n, i) => ({ label: n, stroke: colors[i], width: 1.5, spanGaps: true }))],
    };
    this.plot = new uPlot(opts, this.cols as uPlot.AlignedData, host);
  }
  push(t: number, values: (number | null)[]): void {
    this.cols[0].push(t);
    values.forEach((v, i) => this.cols[i + 1].push(v === null ? NaN : v));
  }
  trim(windowS: number): void {
    const t = this.cols[0];
    if (t.length === 0) return;
    const cut = t[t.length - 1] - windowS;
    let n = 0;
    while (n < t.length && t[n] < cut) n++;
    if (n > 0) for (const c of this.cols) c.splice(0, n);
  }
  draw(): void {
    // NaN marks an absent value: uPlot draws gaps for null.
    const data = this.cols.map((c, i) => (i === 0 ? c.slice() : c.map((v) => (isNaN(v) ? null : v))));
    this.plot.setData(data as uPlot.AlignedData);
  }
  lastT(): number | null { const t = this.cols[0]; return t.length ? t[t.length - 1] : null; }
}

// ---- magnetometer: points, fit, coverage -----------------------------------
// The thesis calibrates the HMC5883L by min/max over a turn (Figs. 8-9: the
// XY scatter is an off-centre ellipse before, a centred circle after). With
// no calibration file the page fits exactly that, live: hard iron = the
// centre of each axis's min/max, soft iron (diagonal) = the mean half-range
// over this axis's half-range.
// The page keeps the last kMagPoints samples (a ring buffer: 6000 are 33 min
// of the thesis's 3 Hz, 80 s at 75 Hz); the min/max fit uses every sample
// since the page opened (or the last reset).
const kMagPoints = 6000;

class MagView {
  private raw = new Float32Array(kMagPoints * 3);   // ring buffer, measured (µT)
  private cal = new Float32Array(kMagPoints * 3);   // ring buffer, the stream's corrected (µT)
  private head = 0;                                 // next slot to write
  private count = 0;
  private total = 0;                                // samples since the start or the reset
  // Oldest first, recomputed at each draw (the live fit moves).
  private shownRaw = new Float32Array(kMagPoints * 3);
  private shownCal = new Float32Array(kMagPoints * 3);
  private min: V3 = [Infinity, Infinity, Infinity];
  private max: V3 = [-Infinity, -Infinity, -Infinity];
  private cells = new Uint8Array(kCells);
  private radiusUT = 0;
  private spreadRaw = 0;
  private spreadCal = 0;
  private sphere: MagSphereView;
  private dirty = true;

  constructor(private canvas: HTMLCanvasElement, sphereHost: HTMLElement, private note: HTMLElement, private calibrated: () => boolean) {
    this.sphere = new MagSphereView(sphereHost, kMagPoints);
  }

  add(raw: V3, corrected: V3): void {
    if (!raw.every(isFinite) || !corrected.every(isFinite)) return;
    for (let i = 0; i < 3; i++) {
      this.raw[3 * this.head + i] = raw[i]; this.cal[3 * this.head + i] = corrected[i];
      this.min[i] = Math.min(this.min[i], raw[i]); this.max[i] = Math.max(this.max[i], raw[i]);
    }
    this.head = (this.head + 1) % kMagPoints;
    this.count = Math.min(this.count + 1, kMagPoints);
    this.total++;
    this.dirty = true;
  }

  reset(): void {
    this.head = 0; this.count = 0; this.total = 0;
    this.min = [Infinity, Infinity, Infinity]; this.max = [-Infinity, -Infinity, -Infinity];
    this.dirty = true;
  }

  coveredCells(): number { let n = 0; for (const c of this.cells) n += c; return n; }

  // The live min/max fit. Each axis's soft-iron scale is held within
  // [0.5, 2]: from a short arc one axis's range is still near 0 and its
  // unbounded scale would throw the points (and the coverage) anywhere.
  private fit(out: Float32Array, o: number, x: number, y: number, z: number): void {
    const v = [x, y, z];
    const half = [0, 1, 2].map((i) => (this.max[i] - this.min[i]) / 2);
    const mean = (half[0] + half[1] + half[2]) / 3;
    for (let i = 0; i < 3; i++) {
      const scale = half[i] > 0 ? Math.max(0.5, Math.min(2, mean / half[i])) : 1;
      out[o + i] = (v[i] - (this.max[i] + this.min[i]) / 2) * scale;
    }
  }

  // The points oldest first, corrected by the file or by the live fit. The
  // covered cells are the directions of the file's corrected points, or with
  // no file of the measured ones: the live fit moves with every new extreme
  // (from a short arc its centre sits near the arc and the directions from
  // it scatter), so cells from it would light and go dark as the board
  // turns; the measured directions are bent by the hard iron, by at most
  // asin(12/45) ≈ 15° (Table 5's offset on the emulated site's field), half
  // a sector.
  private compute(): void {
    const useFile = this.calibrated();
    const first = this.count < kMagPoints ? 0 : this.head;
    this.cells.fill(0);
    let norms = 0;
    for (let k = 0; k < this.count; k++) {
      const j = 3 * ((first + k) % kMagPoints), o = 3 * k;
      this.shownRaw[o] = this.raw[j]; this.shownRaw[o + 1] = this.raw[j + 1]; this.shownRaw[o + 2] = this.raw[j + 2];
      if (useFile) { this.shownCal[o] = this.cal[j]; this.shownCal[o + 1] = this.cal[j + 1]; this.shownCal[o + 2] = this.cal[j + 2]; }
      else this.fit(this.shownCal, o, this.raw[j], this.raw[j + 1], this.raw[j + 2]);
      const c: V3 = [this.shownCal[o], this.shownCal[o + 1], this.shownCal[o + 2]];
      norms += Math.hypot(c[0], c[1], c[2]);
      this.cells[coverageCell(useFile ? c : [this.raw[j], this.raw[j + 1], this.raw[j + 2]])] = 1;
    }
    this.radiusUT = this.count ? norms / this.count : 0;
    // How far from a sphere each cloud is: the largest |norm − mean norm| / mean norm
    // (corrected: ~0 after a good calibration; measured: the hard iron's share of the field).
    const spread = (pts: Float32Array): number => {
      let sum = 0, worst = 0;
      for (let k = 0; k < this.count; k++) sum += Math.hypot(pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]);
      const mean = this.count ? sum / this.count : 0;
      for (let k = 0; k < this.count; k++) worst = Math.max(worst, Math.abs(Math.hypot(pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]) - mean));
      return mean > 0 ? worst / mean : 0;
    };
    this.spreadRaw = spread(this.shownRaw);
    this.spreadCal = spread(this.shownCal);
  }

  draw(): void {
    if (!this.dirty) return;
    this.dirty = false;
    this.compute();
    this.sphere.update(this.shownRaw, this.shownCal, this.count, this.radiusUT, this.cells);
    const covered = this.coveredCells();
    const host = this.sphere.canvas.parentElement;
    if (host) {
      host.dataset.coveredCells = String(covered);
      host.dataset.points = String(this.count);
      host.dataset.radiusUt = this.radiusUT.toFixed(3);
      host.dataset.spreadMeasured = this.spreadRaw.toFixed(4);
      host.dataset.spreadCorrected = this.spreadCal.toFixed(4);
    }
    const g = this.canvas.getContext("2d");
    if (!g) return;
    const W = this.canvas.width, H = this.canvas.height;
    g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
    const n = this.count;
    let r = 1;
    for (let k = 0; k < n; k++) {
      r = Math.max(r, Math.abs(this.shownRaw[3 * k]), Math.abs(this.shownRaw[3 * k + 1]), Math.abs(this.shownCal[3 * k]), Math.abs(this.shownCal[3 * k + 1]));
    }
    const s = (W / 2 - 20) / r;
    g.strokeStyle = "#ccc"; g.beginPath(); g.moveTo(W / 2, 0); g.lineTo(W / 2, H); g.moveTo(0, H / 2); g.lineTo(W, H / 2); g.stroke();
    const dots = (pts: Float32Array, color: string) => {
      g.fillStyle = color;
      for (let k = 0; k < n; k++) g.fillRect(W / 2 + pts[3 * k] * s - 1, H / 2 - pts[3 * k + 1] * s - 1, 2, 2);
    };
    dots(this.shownRaw, "rgba(200,40,40,0.55)");
    dots(this.shownCal, "rgba(30,70,200,0.55)");
    g.fillStyle = "#333"; g.font = "12px sans-serif";
    g.fillText("x (µT) →   y (µT) ↑", 8, H - 8);
    g.fillStyle = "rgba(200,40,40,1)"; g.fillText("measured", 8, 16);
    g.fillStyle = "rgba(30,70,200,1)"; g.fillText(this.calibrated() ? "corrected (calibration file)" : "corrected (live min/max fit, the thesis's method)", 8, 32);
    this.note.textContent = `coverage ${covered} of ${kCells} cells (${((covered / kCells) * 100).toFixed(0)} % of the sphere) · ` +
      `${n} points shown (the last ${kMagPoints} at most) of ${this.total} · sphere radius ${this.radiusUT.toFixed(1)} µT · ` +
      `norms within ±${(this.spreadCal * 100).toFixed(1)} % corrected, ±${(this.spreadRaw * 100).toFixed(1)} % measured`;
  }
}

// ---- loop health --------------------------------------------------------------
function drawLateness(canvas: HTMLCanvasElement, h: NonNullable<Health["loop"]>): void {
  const g = canvas.getContext("2d");
  if (!g) return;
  const W = canvas.width, H = canvas.height;
  g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
  const bins = h.lateness_bins;
  const logMax = Math.log10(Math.max(...bins, 1) + 1);
  const bw = (W - 40) / bins.length;
  g.fillStyle = "#4a6a9a";
  bins.forEach((c, i) => {
    const y = (Math.log10(c + 1) / logMax) * (H - 30);
    g.fillRect(30 + i * bw, H - 18 - y, Math.max(bw - 1, 1), y);
  });
  g.fillStyle = "#333"; g.font = "11px sans-serif";
  g.fillText(`wake-up lateness, ${h.lateness_bin_us.toFixed(0)} µs bins (last: beyond), log count`, 30, 12);
  g.fillText("0", 30, H - 4);
  g.fillText(`${((bins.length - 1) * h.lateness_bin_us / 1000).toFixed(1)} ms`, W - 50, H - 4);
}

function healthTable(table: HTMLTableElement, h: Health): void {
  const rows: string[] = ["<tr><th></th><th>samples</th><th>gaps</th><th>I2C errors</th><th>saturated</th><th>overflows</th><th>config mismatches</th><th>processing errors</th></tr>"];
  for (const [name, s] of Object.entries(h.sensors))
    rows.push(`<tr><th>${name}</th><td>${s.samples}</td><td>${s.gaps}</td><td>${s.device.bus_errors}</td><td>${s.saturated}</td><td>${s.device.overflows}</td><td>${s.device.config_mismatches}</td><td>${s.processing_errors}</td></tr>`);
  if (h.loop)
    rows.push(`<tr><th>loop</th><td colspan="7" style="text-align:left">${h.loop.cycles} cycles of ${(h.loop.period_us / 1000).toFixed(1)} ms · ${h.loop.overruns} overruns · ${h.loop.skipped_periods} skipped periods · max lateness ${h.loop.max_lateness_us.toFixed(0)} µs</td></tr>`);
  rows.push(`<tr><th>server</th><td colspan="7" style="text-align:left">${h.server.clients} clients · ${h.server.frames_dropped} frames dropped for slow clients</td></tr>`);
  table.innerHTML = rows.join("");
}

// ---- the page ---------------------------------------------------------------------
const state = {
  frames: 0, healths: 0, lastSeq: 0, animationFrames: 0, chartDraws: 0, paused: false, windowS: 10, hello: null as Hello | null,
  replay: null as ReplayState | null, errors: [] as string[], lastQuaternion: null as [number, number, number, number] | null,
};

function main(): void {
  const latency = new LatencyRecorder();
  const view = new BoardView(el("board"), (seq, wallS) => latency.boardDrawn(seq, wallS));
  const colors = ["#d22", "#1a1", "#23d"];
  const charts = {
    accel: new Strip(el("chart-accel"), "acceleration", "m/s²", ["x", "y", "z"], colors),
    gyro: new Strip(el("chart-gyro"), "angular rate", "rad/s", ["x", "y", "z"], colors),
    mag: new Strip(el("chart-mag"), "magnetic field", "µT", ["x", "y", "z"], colors),
    angles: new Strip(el("chart-angles"), "angles", "°", ["tilt x", "tilt y", "heading", "fused roll", "fused pitch", "fused heading"],
      ["#d22", "#1a1", "#23d", "#f90", "#0aa", "#a0a"]),
  };
  let onData = () => {};  // new data for the charts (set with the drawing loop below)
  const mag = new MagView(el<HTMLCanvasElement>("magplot"), el("magsphere"), el("mag-note"), () => state.hello?.calibrated ?? false);
  el<HTMLButtonElement>("mag-reset").onclick = () => { mag.reset(); onData(); };
  const status = el("status");
  // ping → pong waiters, by id (clockCheck below).
  const pongWaiters = new Map<number, (p: Pong, receivedWallS: number) => void>();
  let lastMessageWallS = 0;

  const pauseButton = el<HTMLButtonElement>("pause");
  pauseButton.onclick = () => { state.paused = !state.paused; pauseButton.textContent = state.paused ? "Resume charts" : "Pause charts"; };
  const windowSelect = el<HTMLSelectElement>("window");
  windowSelect.onchange = () => { state.windowS = Number(windowSelect.value); onData(); };

  let socket: WebSocket | null = null;
  const send = (m: object) => { if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify({ version: kVersion, ...m })); };
  const play = el<HTMLButtonElement>("play"), seek = el<HTMLInputElement>("seek"), speed = el<HTMLSelectElement>("speed");
  play.onclick = () => send({ type: "control", action: state.replay?.playing ? "pause" : "play" });
  speed.onchange = () => send({ type: "control", action: "speed", speed: Number(speed.value) });
  let seeking = false;
  seek.oninput = () => { seeking = true; };
  seek.onchange = () => { seeking = false; send({ type: "control", action: "seek", position_s: Number(seek.value) }); };

  const onFrame = (f: Frame) => {
    state.frames++;
    onData();
    state.lastSeq = f.seq;
    // The charts keep collecting while paused only up to their window; the drawing stops.
    for (const s of f.accel) charts.accel.push(s[0], [s[1], s[2], s[3]]);
    for (const s of f.gyro) charts.gyro.push(s[0], [s[1], s[2], s[3]]);
    for (const s of f.mag) { charts.mag.push(s[0], [s[1], s[2], s[3]]); mag.add([s[4], s[5], s[6]], [s[1], s[2], s[3]]); }
    const a = f.angles;
    let euler: [number, number, number] | null = null;
    if (f.fused) {
      state.lastQuaternion = f.fused.q;
      view.setOrientation(f.fused.q, f.seq);
      euler = eulerFromQuaternion(f.fused.q);
    }
    if (f.t_s !== null && a) {
      charts.angles.push(f.t_s, [a.tilt_x_deg, a.tilt_y_deg, a.heading_deg, euler ? euler[0] : null, euler ? euler[1] : null, euler ? euler[2] : null]);
      el("a-x").textContent = fmt(a.tilt_x_deg); el("a-y").textContent = fmt(a.tilt_y_deg);
      el("m-heading").textContent = fmt(a.heading_deg); el("m-rotated").textContent = fmt(a.rotated_deg);
      el("g-x").textContent = fmt(a.gyro_angle_deg?.[0]); el("g-y").textContent = fmt(a.gyro_angle_deg?.[1]); el("g-z").textContent = fmt(a.gyro_angle_deg?.[2]);
      el("g-state").textContent = a.gyro_state ? `(${a.gyro_state})` : "";
    }
    if (euler) { el("f-roll").textContent = fmt(euler[0]); el("f-pitch").textContent = fmt(euler[1]); el("f-heading").textContent = fmt(euler[2]); }
  };

  const onReplay = (r: ReplayState) => {
    const previous = state.replay;
    state.replay = r;
    el("replay").hidden = false;
    play.textContent = r.playing ? "Pause" : "Play";
    seek.max = String(r.duration_s);
    if (!seeking) seek.value = String(r.position_s);
    el("position").textContent = `${r.position_s.toFixed(1)} / ${r.duration_s.toFixed(1)} s`;
    if (previous && r.position_s < previous.position_s - 1e-6) { for (const c of Object.values(charts)) c.trim(-Infinity); mag.reset(); onData(); }  // seeked back: start the charts and the points again
  };

  const onMessage = (m: Message) => {
    if (m.version !== kVersion) { state.errors.push(`version ${m.version} (this page knows ${kVersion})`); return; }
    switch (m.type) {
      case "hello":
        state.hello = m;
        latency.offsetS = typeof m.realtime_offset_s === "number" ? m.realtime_offset_s : null;
        el("source").textContent = `${m.source}: ${m.description}`;
        el("filter").textContent = m.filter ? `(${m.filter})` : "(no fusion filter)";
        el("fused-name").textContent = m.filter ? `(${m.filter})` : "";
        el("method-note").textContent = m.method === "thesis"
          ? "Thesis method (SPEC §1): tilt = angle of the x and y axes, level heading, gyro bias from the first 200 samples."
          : "Product method: aerospace roll and pitch, tilt-compensated heading, gyro bias at rest.";
        break;
      case "frame": latency.onFrame(lastMessageWallS, m); onFrame(m); break;
      case "health":
        state.healths++;
        healthTable(el<HTMLTableElement>("health"), m);
        if (m.loop) drawLateness(el<HTMLCanvasElement>("lateness"), m.loop);
        break;
      case "replay": onReplay(m); break;
      case "error": state.errors.push(m.message); el("error").textContent = m.message; break;
      case "pong": { const w = pongWaiters.get(m.id); if (w) { pongWaiters.delete(m.id); w(m, lastMessageWallS); } break; }
    }
  };

  const connect = () => {
    const ws = new WebSocket(`ws://${location.host}/ws`);
    socket = ws;
    ws.onopen = () => { status.textContent = "live"; status.className = "status live"; };
    ws.onclose = () => { status.textContent = "disconnected: retrying"; status.className = "status down"; setTimeout(connect, 1000); };
    ws.onmessage = (e: MessageEvent) => {
      lastMessageWallS = wallNowS();  // before the parse: the latency at arrival
      try { onMessage(JSON.parse(String(e.data)) as Message); } catch (err) { state.errors.push(String(err)); }
    };
  };
  connect();

  // Drawing at the display's rate, not the stream's.
  // The charts and the magnetometer's plots are drawn when a frame brought
  // data, as often as a render governor allows (render_governor.ts: their
  // drawing, uPlot's paths and the 2-D canvases' rasterization at the
  // frame's commit, may take a share of the time; on a GPU machine that is
  // every display frame). Cost: from the draw calls to the first task after
  // the frame (its commit included).
  const chartGovernor = new RenderGovernor({ ...kDefaultGovernor, share: pageSettings(0).share });
  let chartsDirty = false;
  onData = () => { chartsDirty = true; };
  const draw = (nowMs: number) => {
    if (chartsDirty && (state.paused || chartGovernor.due(nowMs))) {
      chartsDirty = false;
      for (const c of Object.values(charts)) c.trim(state.windowS * (state.paused ? 3 : 1));
      if (!state.paused) {
        chartGovernor.started(nowMs);
        const t0 = performance.now();
        for (const c of Object.values(charts)) c.draw();
        mag.draw();
        setTimeout(() => chartGovernor.measured(performance.now() - t0), 0);
        state.chartDraws++;
      }
      // The charts' draw calls for every sample received are issued (paused: held on
      // purpose); the board's render is stamped by BoardView.
      latency.drawn(wallNowS());
    }
    state.animationFrames++;  // the display frames the page got (bench_serve_browser prints their rate)
    requestAnimationFrame(draw);
  };
  requestAnimationFrame(draw);

  // For the browser tests and the curious (read-only use).
  (window as unknown as { imulabServe: object }).imulabServe = {
    state, charts, view, mag,
    chartLastT: (name: keyof typeof charts) => { const t = charts[name].plot.data[0]; return t.length ? t[t.length - 1] : null; },
    send,
    // Sample-to-browser latency per accelerometer and gyroscope sample (LatencyRecorder).
    latency: () => latency.snapshot(),
    latencyClear: () => latency.clear(),
    // The clock mapping measured independently of `hello`: `n` pings one after
    // another; with the quickest round trip, the server's clock read at
    // server_time_s is taken at the midpoint of send and receive (error at
    // most half that round trip), so this offset should agree with hello's.
    clockCheck: async (n = 20) => {
      let best: { rtt_ms: number; offset_s: number } | null = null;
      for (let k = 0; k < n; k++) {
        const id = 1e6 + k;
        const sent = wallNowS();
        const answer = new Promise<[Pong, number]>((resolve, reject) => {
          pongWaiters.set(id, (p, at) => resolve([p, at]));
          setTimeout(() => { pongWaiters.delete(id); reject(new Error(`no pong for ping ${id} within 2 s`)); }, 2000);
        });
        send({ type: "ping", id });
        const [p, received] = await answer;
        const rtt = (received - sent) * 1000;
        if (!best || rtt < best.rtt_ms) best = { rtt_ms: rtt, offset_s: (sent + received) / 2 - p.server_time_s };
      }
      return { hello_offset_s: latency.offsetS, ping_offset_s: best?.offset_s ?? null, best_rtt_ms: best?.rtt_ms ?? null };
    },
  };
}

main();
