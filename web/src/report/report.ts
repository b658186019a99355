// The study report's figures. `imulab study` writes report.html with the
// document's JSON (src/report/document.cpp, to_json) in
// <script id="imulab-report-data"> and this bundle inlined; every
// <figure data-figure-id> is drawn here with uPlot. Once drawn a figure's
// container says data-drawn="true"; one that cannot be drawn (no data, bad
// data) shows why in its place and says data-drawn="error", so the browser
// test (tests/report/check_report.mjs) and a reader both see it.
import uPlot from "uplot";

type Style = "line" | "points" | "line+points";
type Num = number | null;

interface SeriesJson {
  label: string;
  style: Style;
  x: Num[];
  y: Num[];
  y_low?: Num[];
  y_high?: Num[];
}

interface FigureJson {
  type: "figure";
  id: string;
  title: string;
  caption: string;
  x_label: string;
  y_label: string;
  log_x: boolean;
  log_y: boolean;
  equal_aspect: boolean;
  series: SeriesJson[];
}

interface DocumentJson {
  sections: { blocks: { type: string }[] }[];
}

// Okabe & Ito's colour-blind-safe palette (2008), darkest first: the
// figures are read on paper and by people with deuteranopia too.
const PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"];
const BAND_ALPHA = 0.18;
const DEFAULT_HEIGHT = 360;
const PRINT_WIDTH = 680; // A4 minus 14 mm margins at 96 px/in (document.cpp @page)

interface Prepared {
  mode: 1 | 2;
  data: uPlot.AlignedData;
  // Each series' own points, for the bands and the path builder in mode 2.
  raw: { x: number[]; y: Num[]; low: Num[] | null; high: Num[] | null }[];
  yExtra: [number, number] | null; // band extremes, which the y range must include
}

class FigureError extends Error {}

function finite(v: Num | undefined): v is number {
  return typeof v === "number" && Number.isFinite(v);
}

function check(f: FigureJson): void {
  if (!Array.isArray(f.series) || f.series.length === 0) throw new FigureError("no series");
  if (f.equal_aspect && (f.log_x || f.log_y)) throw new FigureError("equal aspect on a logarithmic axis");
  let points = 0;
  for (const s of f.series) {
    const name = `series "${s.label}"`;
    if (!Array.isArray(s.x) || !Array.isArray(s.y)) throw new FigureError(`${name}: no x or y`);
    if (s.x.length !== s.y.length) throw new FigureError(`${name}: ${s.x.length} x values but ${s.y.length} y values`);
    for (const band of [s.y_low, s.y_high])
      if (band && band.length !== s.x.length)
        throw new FigureError(`${name}: band of ${band.length} values for ${s.x.length} points`);
    if ((s.y_low === undefined) !== (s.y_high === undefined)) throw new FigureError(`${name}: band with one edge only`);
    for (let i = 0; i < s.x.length; i++) {
      const x = s.x[i];
      const y = s.y[i];
      if (finite(x) && finite(y)) points++;
      if (f.log_x && finite(x) && x <= 0) throw new FigureError(`${name}: x[${i}] = ${x} on a logarithmic axis`);
      if (f.log_y)
        for (const v of [y, s.y_low?.[i], s.y_high?.[i]])
          if (finite(v) && v <= 0) throw new FigureError(`${name}: y value ${v} at index ${i} on a logarithmic axis`);
    }
  }
  if (points === 0) throw new FigureError("no data: every point is missing");
}

function increasing(x: Num[]): boolean {
  let last = -Infinity;
  for (const v of x) {
    if (!finite(v)) continue;
    if (v <= last) return false;
    last = v;
  }
  return true;
}

// uPlot's mode 1 wants one ascending x shared by every series; series with
// different x vectors are merged by uPlot.join (a series is undefined where
// only another has a point, and the path builder steps over those). A
// series whose x goes back (a magnetometer ellipse, a turn drawn as x–y)
// needs mode 2, where each series has its own x.
function prepare(f: FigureJson): Prepared {
  const raw = f.series.map((s) => {
    const keep: number[] = [];
    for (let i = 0; i < s.x.length; i++) if (finite(s.x[i])) keep.push(i);
    return {
      x: keep.map((i) => s.x[i] as number),
      y: keep.map((i) => (finite(s.y[i]) ? s.y[i] : null)),
      low: s.y_low ? keep.map((i) => (finite(s.y_low![i]) ? s.y_low![i] : null)) : null,
      high: s.y_high ? keep.map((i) => (finite(s.y_high![i]) ? s.y_high![i] : null)) : null,
    };
  });
  let lo = Infinity;
  let hi = -Infinity;
  for (const r of raw)
    for (const band of [r.low, r.high])
      if (band)
        for (const v of band)
          if (finite(v)) {
            lo = Math.min(lo, v);
            hi = Math.max(hi, v);
          }
  const yExtra: [number, number] | null = lo <= hi ? [lo, hi] : null;
  if (raw.every((r) => increasing(r.x))) {
    const tables = raw.map((r) => [r.x, r.y] as uPlot.AlignedData);
    const data = raw.length === 1 ? tables[0] : uPlot.join(tables);
    return { mode: 1, data, raw, yExtra };
  }
  const data = [null, ...raw.map((r) => [r.x, r.y])] as unknown as uPlot.AlignedData;
  return { mode: 2, data, raw, yExtra };
}

// One path builder for both modes: a polyline broken at missing values
// (null) but not at alignment holes (undefined, from uPlot.join), and round
// markers for the point styles. Drawn in the order of the data, so an
// ellipse closes as it was measured.
function pathBuilder(style: Style, prepared: Prepared): uPlot.Series.PathBuilder {
  return (u, si, idx0, idx1) => {
    let xs: ArrayLike<number | null | undefined>;
    let ys: ArrayLike<number | null | undefined>;
    if (prepared.mode === 1) {
      xs = u.data[0] as ArrayLike<number>;
      ys = u.data[si] as ArrayLike<number | null | undefined>;
    } else {
      const r = prepared.raw[si - 1];
      xs = r.x;
      ys = r.y;
      idx0 = 0;
      idx1 = r.x.length - 1;
    }
    const sx = prepared.mode === 1 ? u.series[0].scale! : "x";
    const line = new Path2D();
    const dots = new Path2D();
    // Smaller markers when they would overlap (more than one per 4 px).
    const count = prepared.raw[si - 1].x.length;
    const crowded = count * 4 * devicePixelRatio > u.bbox.width;
    const radius = (crowded ? 1.3 : style === "points" ? 2.6 : 2.2) * devicePixelRatio;
    const dot = (px: number, py: number) => {
      dots.moveTo(px + radius, py);
      dots.arc(px, py, radius, 0, 2 * Math.PI);
    };
    // A point with no neighbour to join (one reading between two gaps)
    // would vanish from a line: it gets a dot.
    let run = 0;
    let lastX = 0;
    let lastY = 0;
    const endRun = () => {
      if (style === "line" && run === 1) dot(lastX, lastY);
      run = 0;
    };
    for (let i = idx0; i <= idx1; i++) {
      const xv = xs[i];
      const yv = ys[i];
      if (yv === undefined) continue;
      if (yv === null || !finite(xv)) {
        endRun();
        continue;
      }
      const px = u.valToPos(xv, sx, true);
      const py = u.valToPos(yv, "y", true);
      if (style !== "points") {
        if (run > 0) line.lineTo(px, py);
        else line.moveTo(px, py);
        run++;
        lastX = px;
        lastY = py;
      }
      if (style !== "line") dot(px, py);
    }
    endRun();
    if (style === "line") {
      line.addPath(dots);
      return { stroke: line, fill: dots, clip: null };
    }
    if (style === "points") return { stroke: dots, fill: dots, clip: null };
    line.addPath(dots);
    return { stroke: line, fill: dots, clip: null };
  };
}

// Intervals of discrete readings (style "points", or any series whose x
// goes back) are error bars with caps, as measurement intervals are drawn
// (NIST SP 1065 Fig. 14); a line's interval is a shaded band.
function errorBars(u: uPlot, r: Prepared["raw"][number], sx: string, colour: string): void {
  const ctx = u.ctx;
  const cap = 3 * devicePixelRatio;
  ctx.strokeStyle = colour;
  ctx.globalAlpha = 0.75;
  ctx.lineWidth = Math.max(1, devicePixelRatio);
  ctx.beginPath();
  for (let i = 0; i < r.x.length; i++) {
    const lo = r.low![i];
    const hi = r.high![i];
    if (!finite(lo) || !finite(hi)) continue;
    const px = u.valToPos(r.x[i], sx, true);
    const p0 = u.valToPos(lo, "y", true);
    const p1 = u.valToPos(hi, "y", true);
    ctx.moveTo(px, p0);
    ctx.lineTo(px, p1);
    ctx.moveTo(px - cap, p0);
    ctx.lineTo(px + cap, p0);
    ctx.moveTo(px - cap, p1);
    ctx.lineTo(px + cap, p1);
  }
  ctx.stroke();
}

function bandsHook(prepared: Prepared, colours: string[], styles: Style[]) {
  return (u: uPlot) => {
    const ctx = u.ctx;
    const sx = prepared.mode === 1 ? u.series[0].scale! : "x";
    ctx.save();
    ctx.beginPath();
    ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
    ctx.clip();
    prepared.raw.forEach((r, k) => {
      if (!r.low || !r.high || u.series[k + 1].show === false) return;
      // Bars for points unless they stand closer than 4 px (a thousand
      // readings in a figure): then a band, which stays readable.
      const dense = r.x.length * 4 * devicePixelRatio > u.bbox.width;
      if (!increasing(r.x) || (styles[k] === "points" && !dense)) {
        errorBars(u, r, sx, colours[k]);
        return;
      }
      ctx.fillStyle = colours[k];
      ctx.globalAlpha = BAND_ALPHA;
      // One polygon per run of points with both edges: along the upper edge,
      // back along the lower one.
      let run: number[] = [];
      const flush = () => {
        if (run.length >= 2) {
          ctx.beginPath();
          run.forEach((i, j) => {
            const px = u.valToPos(r.x[i], sx, true);
            const py = u.valToPos(r.high![i] as number, "y", true);
            if (j === 0) ctx.moveTo(px, py);
            else ctx.lineTo(px, py);
          });
          for (let j = run.length - 1; j >= 0; j--)
            ctx.lineTo(u.valToPos(r.x[run[j]], sx, true), u.valToPos(r.low![run[j]] as number, "y", true));
          ctx.closePath();
          ctx.fill();
        }
        run = [];
      };
      for (let i = 0; i < r.x.length; i++) {
        if (finite(r.low[i]) && finite(r.high[i])) run.push(i);
        else flush();
      }
      flush();
    });
    ctx.restore();
  };
}

// Same length per pixel on both axes (the magnetometer's ellipse turning
// into a circle, thesis Figures 8–9): widen the range of the axis whose data
// is relatively narrower, about its centre.
function equalAspect(u: uPlot, prepared: Prepared): void {
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const r of prepared.raw)
    r.x.forEach((x, i) => {
      const y = r.y[i];
      if (!finite(y)) return;
      x0 = Math.min(x0, x); x1 = Math.max(x1, x);
      y0 = Math.min(y0, y); y1 = Math.max(y1, y);
    });
  if (prepared.yExtra) {
    y0 = Math.min(y0, prepared.yExtra[0]);
    y1 = Math.max(y1, prepared.yExtra[1]);
  }
  const pad = 1.08;
  // The axes' widths depend on the tick labels, which depend on the ranges:
  // two passes settle it.
  for (let pass = 0; pass < 2; pass++) {
    const w = u.bbox.width;
    const h = u.bbox.height;
    const perPixel = Math.max((x1 - x0) / w, (y1 - y0) / h, 1e-300) * pad;
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    u.batch(() => {
      u.setScale("x", { min: cx - (perPixel * w) / 2, max: cx + (perPixel * w) / 2 });
      u.setScale("y", { min: cy - (perPixel * h) / 2, max: cy + (perPixel * h) / 2 });
    });
  }
}

function axisSize(u: uPlot, values: string[] | null, axisIdx: number): number {
  if (axisIdx === 0) return 44;
  const longest = (values ?? []).reduce((n, v) => Math.max(n, String(v ?? "").length), 0);
  return Math.max(40, 14 + longest * 7.2);
}

interface Drawn {
  plot: uPlot;
  figure: FigureJson;
}

const plots: Record<string, uPlot> = {};
const errors: Record<string, string> = {};
const drawn: Drawn[] = [];

function plotWidth(el: HTMLElement): number {
  return Math.max(320, Math.floor(el.clientWidth || 800));
}

function heightFor(f: FigureJson, width: number): number {
  return f.equal_aspect ? Math.min(width, 560) : DEFAULT_HEIGHT;
}

function draw(f: FigureJson, container: HTMLElement): uPlot {
  check(f);
  const prepared = prepare(f);
  const target = (container.querySelector(".plot") as HTMLElement | null) ?? container;
  target.replaceChildren();
  const colours = f.series.map((_, k) => PALETTE[k % PALETTE.length]);
  const series: uPlot.Series[] = [prepared.mode === 1 ? { label: f.x_label } : ({} as uPlot.Series)];
  f.series.forEach((s, k) => {
    const c = colours[k];
    const entry: uPlot.Series = {
      label: s.label,
      stroke: c,
      width: s.style === "points" ? 1 : 1.6,
      fill: s.style === "line" ? undefined : c,
      paths: pathBuilder(s.style, prepared),
      points: { show: false },
      spanGaps: false,
    };
    if (prepared.mode === 2) entry.facets = [{ scale: "x", auto: true }, { scale: "y", auto: true }];
    series.push(entry);
  });
  const extra = prepared.yExtra;
  const yScale: uPlot.Scale = f.log_y ? { distr: 3, log: 10 } : {};
  if (extra && !f.equal_aspect)
    yScale.range = (_u, min, max) => {
      const lo = Math.min(min ?? extra[0], extra[0]);
      const hi = Math.max(max ?? extra[1], extra[1]);
      // On a log axis a margin of a quarter of a factor, not a whole decade.
      return f.log_y ? [lo / 1.25, hi * 1.25] : uPlot.rangeNum(lo, hi, 0.05, true);
    };
  const font = '12px "DejaVu Sans", "Liberation Sans", sans-serif';
  const labelFont = '13px "DejaVu Sans", "Liberation Sans", sans-serif';
  const grid = { stroke: "rgba(0,0,0,0.09)", width: 1 };
  const ticks = { stroke: "rgba(0,0,0,0.35)", width: 1, size: 5 };
  const width = plotWidth(target);
  const opts: uPlot.Options = {
    mode: prepared.mode,
    width,
    height: heightFor(f, width),
    series,
    scales: {
      x: f.log_x ? { time: false, distr: 3, log: 10 } : { time: false },
      y: yScale,
    },
    axes: [
      { label: f.x_label, font, labelFont, grid, ticks, stroke: "#1b1f24", size: axisSize, labelSize: 22 },
      { label: f.y_label, font, labelFont, grid, ticks, stroke: "#1b1f24", size: axisSize, labelSize: 24 },
    ],
    legend: { show: true, live: prepared.mode === 1 },
    cursor: prepared.mode === 1 ? { drag: { x: true, y: false } } : { show: false },
    padding: [12, 18, 0, 0],
    hooks: {
      drawAxes: [bandsHook(prepared, colours, f.series.map((s) => s.style))],
      draw: [
        // A frame round the plotting area, as on a printed graph.
        (u: uPlot) => {
          const ctx = u.ctx;
          ctx.save();
          ctx.strokeStyle = "rgba(0,0,0,0.55)";
          ctx.lineWidth = Math.max(1, devicePixelRatio);
          const b = u.bbox;
          ctx.strokeRect(b.left + 0.5, b.top + 0.5, b.width - 1, b.height - 1);
          ctx.restore();
        },
        () => {
          if (container.dataset.drawn !== "error") container.dataset.drawn = "true";
        },
      ],
    },
  };
  const plot = new uPlot(opts, prepared.data, target);
  if (f.equal_aspect) equalAspect(plot, prepared);
  drawn.push({ plot, figure: f });
  return plot;
}

function showError(container: HTMLElement, id: string, message: string): void {
  errors[id] = message;
  const target = (container.querySelector(".plot") as HTMLElement | null) ?? container;
  const box = document.createElement("div");
  box.className = "figure-error";
  box.setAttribute("role", "alert");
  box.textContent = `Figure "${id}" could not be drawn: ${message}`;
  target.replaceChildren(box);
  container.dataset.drawn = "error";
}

function figures(doc: DocumentJson): FigureJson[] {
  const out: FigureJson[] = [];
  for (const s of doc.sections ?? []) for (const b of s.blocks ?? []) if (b.type === "figure") out.push(b as FigureJson);
  return out;
}

function resizeAll(print: boolean): void {
  for (const { plot, figure } of drawn) {
    const box = plot.root.parentElement as HTMLElement;
    const width = print ? PRINT_WIDTH : plotWidth(box);
    const height = print && !figure.equal_aspect ? 300 : heightFor(figure, width);
    plot.setSize({ width, height });
    if (figure.equal_aspect) equalAspect(plot, prepare(figure));
  }
}

function main(): void {
  const containers = Array.from(document.querySelectorAll<HTMLElement>("[data-figure-id]"));
  let doc: DocumentJson;
  try {
    const text = document.getElementById("imulab-report-data")?.textContent;
    if (!text) throw new Error("the report's data block is missing");
    doc = JSON.parse(text) as DocumentJson;
  } catch (e) {
    for (const c of containers) showError(c, c.dataset.figureId ?? "?", `cannot read the report's data: ${String(e)}`);
    return;
  }
  const byId = new Map(figures(doc).map((f) => [f.id, f]));
  for (const c of containers) {
    const id = c.dataset.figureId ?? "";
    const f = byId.get(id);
    if (!f) {
      showError(c, id, "no figure of this id in the report's data");
      continue;
    }
    try {
      plots[id] = draw(f, c);
    } catch (e) {
      showError(c, id, e instanceof Error ? e.message : String(e));
    }
  }
  // Paper is narrower than the screen: redraw at the printed width.
  window.addEventListener("beforeprint", () => resizeAll(true));
  window.addEventListener("afterprint", () => resizeAll(false));
  let pending = 0;
  window.addEventListener("resize", () => {
    window.clearTimeout(pending);
    pending = window.setTimeout(() => resizeAll(false), 150);
  });
}

// For the browser test and for anyone inspecting the page.
(window as unknown as { imulabReport: object }).imulabReport = { uPlot, plots, errors };

if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", main);
else main();
