// The time plots (uPlot): error, inputs (three views) and the gain with the closed-loop
// spectral radius. Each takes views of the frame store's columns, so a redraw copies nothing.
// Apart from them, a tune's convergence plot (ConvergencePlot), in the same style.
//
// The plots share one time axis (TimeAxis): a drag on any plot zooms all of them to that
// span, a double click (or the zoom buttons) zooms out; the cursor over one shows the same
// instant on the others (uPlot's cursor sync). A second run (the overlay, B) is drawn over
// each plot in its own colour, shifted by the overlay's time offset.

import uPlot from 'uplot';
import { Decimator } from './decimate.js';

const FONT = '11px system-ui, sans-serif';
const AXIS = { stroke: '#5c6778', font: FONT, grid: { stroke: '#eceff3', width: 1 }, ticks: { stroke: '#d6dbe3', width: 1, size: 4 } };
const PALETTE = ['#1f5fbf', '#d9730d', '#2e7d32', '#8e24aa', '#c62828', '#00838f', '#6d4c41'];
// Run B: one colour for all its series, each series in its own dash so they stay apart.
export const B_COLOR = '#d81b9c';
const B_DASHES = [[], [6, 3], [2, 3], [8, 3, 2, 3], [1, 2], [4, 4], [10, 4]];
const DRAG_PX = 4;  // a drag shorter than this is a click

function series(label, color, scale, width = 1.5) {
  return { label, stroke: color, width, scale, points: { show: false } };
}

// The zoom of the time axis every plot shares: null shows the whole run.
export class TimeAxis {
  constructor() {
    this.plots = [];
    this.zoom = null;      // {min, max} [s]
    this.onChange = null;  // (zoom) after every change
  }

  add(plot) { this.plots.push(plot); }

  // The whole span the plots show when not zoomed [s].
  full() {
    let max = 1;
    for (const p of this.plots) max = Math.max(max, p.fullEnd());
    return { min: 0, max };
  }

  set(min, max) {
    const full = this.full();
    min = Math.max(full.min, min);
    max = Math.min(full.max, max);
    this.zoom = max - min < 0.05 || (min <= full.min && max >= full.max) ? null : { min, max };
    for (const p of this.plots) p.applyZoom();
    this.onChange?.(this.zoom);
  }

  reset() { this.set(-Infinity, Infinity); }

  // Zooms by `factor` (< 1 in, > 1 out) around time `at` [s], or the middle of the view.
  zoomBy(factor, at = null) {
    const { min, max } = this.zoom || this.full();
    const c = at ?? (min + max) / 2;
    this.set(c - (c - min) * factor, c + (max - c) * factor);
  }
}

class TimePlot {
  // spec: {series: [...], axes: [...], scales: {...}, columns: [...names], draw(u, plot)}
  // axis: the shared TimeAxis; hooks: {onHover(t | null), onPick(t)}.
  constructor(el, spec, axis, hooks = {}) {
    this.el = el;
    this.spec = spec;
    this.axis = axis;
    this.hooks = hooks;
    this.store = null;
    this.overlay = null;     // run B: {store, offset, version}
    this.overlayKey = '';
    this.overlayData = null; // [t + offset, ...columns], decimated
    this.overlayRange = {};  // scale -> [min, max] of B's series
    this.shownLength = -1;
    this.shownVersion = -1;
    this.marker = null;      // t of the timeline cursor, or null
    this.duration = 0;
    this.width = el.clientWidth;  // [CSS px], kept by resize(): a redraw reads no layout
    this.observer = new ResizeObserver(() => this.resize());
    this.observer.observe(el);
    axis.add(this);
    this.build();
  }

  // The end of the time axis unzoomed: the run's duration, its last frame, B's end [s].
  fullEnd() {
    const n = this.store ? this.store.length : 0;
    let end = Math.max(this.duration, n ? this.store.value('t', n - 1) : 0);
    const o = this.overlay;
    if (o && o.store.length) end = Math.max(end, o.store.value('t', o.store.length - 1) + o.offset);
    return end;
  }

  build() {
    this.decimator = new Decimator(this.spec.columns, 2000, this.spec.decimate || 'extremes');
    this.overlayKey = null;
    if (this.u) {
      const legend = this.u.root.querySelector('.u-legend');
      if (legend) this.observer.unobserve(legend);
      this.u.destroy();
    }
    const spec = this.spec;
    const plot = this;
    const scales = {
      x: { time: false, range: () => { const z = plot.axis.zoom || plot.axis.full(); return [z.min, z.max]; } },
    };
    // Every y scale also spans run B's series.
    for (const [key, sc] of Object.entries(spec.scales)) {
      if (Array.isArray(sc.range)) { scales[key] = sc; continue; }
      const range = sc.range || ((u, min, max) => uPlot.rangeNum(min, max, 0.1, true));
      scales[key] = {
        ...sc,
        range: (u, min, max) => {
          const b = plot.overlayRange[key];
          if (b) {
            min = min === null || min === undefined ? b[0] : Math.min(min, b[0]);
            max = max === null || max === undefined ? b[1] : Math.max(max, b[1]);
          }
          if (min === null || min === undefined) { min = 0; max = 1; }
          return range(u, min, max);
        },
      };
    }
    const opts = {
      width: Math.max(100, this.el.clientWidth),
      height: Math.max(60, this.el.clientHeight - 24),
      pxAlign: 1,
      cursor: {
        // A drag selects a span of time: every plot zooms to it (setSelect below).
        drag: { x: true, y: false, setScale: false },
        points: { size: 5 },
        // Hovering one plot shows the same instant on the others.
        sync: { key: 'ddrive-t', setSeries: false, filters: { pub: (type) => type === 'mousemove' || type === 'mouseleave' } },
        bind: {
          dblclick: () => () => { plot.axis.reset(); return null; },
        },
      },
      legend: { live: spec.liveLegend !== false },
      scales,
      series: [{ label: 't [s]', value: (u, v) => (v == null ? '–' : v.toFixed(2)) }, ...spec.series],
      axes: [{ ...AXIS, label: '', size: 30 }, ...spec.axes.map((a) => ({ ...AXIS, ...a }))],
      hooks: {
        draw: [(u) => {
          spec.draw?.(u, plot);
          plot.drawOverlay(u);
          plot.drawMarker(u);
        }],
        setSelect: [(u) => {
          if (u.select.width >= DRAG_PX) {
            const min = u.posToVal(u.select.left, 'x');
            const max = u.posToVal(u.select.left + u.select.width, 'x');
            plot.dragged = true;
            plot.axis.set(min, max);
          }
          if (u.select.width > 0) u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
        }],
        setCursor: [(u) => {
          const left = u.cursor.left;
          plot.hooks.onHover?.(left === undefined || left < 0 ? null : u.posToVal(left, 'x'));
        }],
      },
    };
    this.u = new uPlot(opts, this.data(), this.el);
    this.shownLength = -1;
    // A click (not the end of a drag) on a plot moves the timeline's cursor there.
    this.u.over.addEventListener('mousedown', () => { plot.dragged = false; });
    this.u.over.addEventListener('click', (event) => {
      if (plot.dragged) return;
      const rect = plot.u.over.getBoundingClientRect();
      plot.hooks.onPick?.(plot.u.posToVal(event.clientX - rect.left, 'x'));
    });
    // The legend settles its height after layout; follow it.
    const legend = this.u.root.querySelector('.u-legend');
    if (legend) this.observer.observe(legend);
    // The time is on the axis; its legend entry only takes room.
    const first = legend?.querySelector('.u-series');
    if (first && first.textContent.includes('t [s]')) first.style.display = 'none';
    this.resize();
  }

  data() {
    // Smooth series: about a sample per pixel of plot width is all a line can show.
    if (this.spec.decimate === 'stride') this.decimator.setBudget(Math.max(200, Math.round(this.width)));
    if (this.store) return this.decimator.data(this.store);
    return [new Float64Array(0), ...this.spec.columns.map(() => new Float64Array(0))];
  }

  setStore(store) { this.store = store; this.shownLength = -1; }
  setDuration(d) { this.duration = d; this.shownLength = -1; }

  // Run B (null for none): {store, offset, version}; redrawn on the next update.
  setOverlay(overlay) {
    this.overlay = overlay && overlay.store.length ? overlay : null;
    this.overlayKey = null;  // made again on the next update, even for none
    this.shownLength = -1;
  }

  // B's decimated series and their ranges per scale, made again when B or its offset changed.
  prepareOverlay() {
    const o = this.overlay;
    const key = o ? `${o.version}:${o.offset}:${this.spec.columns.join()}` : '';
    if (key === this.overlayKey) return;
    this.overlayKey = key;
    this.overlayData = null;
    this.overlayRange = {};
    if (!o) return;
    const data = new Decimator(this.spec.columns, 2000, this.spec.decimate || 'extremes').data(o.store);
    const t = Float64Array.from(data[0], (v) => v + o.offset);
    this.overlayData = [t, ...data.slice(1)];
    this.spec.columns.forEach((name, c) => {
      const scale = this.spec.series[c].scale;
      const col = data[c + 1];
      let lo = Infinity;
      let hi = -Infinity;
      for (let i = 0; i < col.length; i++) { if (col[i] < lo) lo = col[i]; if (col[i] > hi) hi = col[i]; }
      const r = this.overlayRange[scale];
      this.overlayRange[scale] = r ? [Math.min(r[0], lo), Math.max(r[1], hi)] : [lo, hi];
    });
  }

  // Whether the plot has something new to draw.
  stale() {
    const store = this.store;
    return !!store && (store.length !== this.shownLength || store.version !== this.shownVersion);
  }

  // Re-sets the data when the store grew or was reset, and draws now (not in uPlot's
  // microtask, so the caller can time it); returns true when it redrew.
  update() {
    if (!this.stale()) return false;
    this.shownLength = this.store.length;
    this.shownVersion = this.store.version;
    this.prepareOverlay();
    this.u.batch(() => this.u.setData(this.data(), true));
    return true;
  }

  applyZoom() {
    const z = this.axis.zoom || this.axis.full();
    this.u.setScale('x', { min: z.min, max: z.max });
  }

  setMarker(t) {
    if (t === this.marker) return;
    this.marker = t;
    this.u.redraw(false, false);
  }

  drawMarker(u) {
    if (this.marker === null) return;
    const x = u.valToPos(this.marker, 'x', true);
    const { ctx, bbox } = u;
    ctx.save();
    ctx.strokeStyle = '#ffb000';
    ctx.lineWidth = 2 * devicePixelRatio;
    ctx.beginPath();
    ctx.moveTo(x, bbox.top);
    ctx.lineTo(x, bbox.top + bbox.height);
    ctx.stroke();
    ctx.restore();
  }

  drawOverlay(u) {
    const d = this.overlayData;
    if (!d || d[0].length < 2) return;
    const { ctx, bbox } = u;
    const dpr = devicePixelRatio;
    ctx.save();
    ctx.beginPath();
    ctx.rect(bbox.left, bbox.top, bbox.width, bbox.height);
    ctx.clip();
    ctx.strokeStyle = B_COLOR;
    ctx.lineJoin = 'round';
    const t = d[0];
    this.spec.columns.forEach((name, c) => {
      const s = this.spec.series[c];
      const v = d[c + 1];
      ctx.lineWidth = (s.width || 1.5) * dpr;
      ctx.setLineDash(B_DASHES[c % B_DASHES.length].map((x) => x * dpr));
      ctx.beginPath();
      for (let i = 0; i < t.length; i++) {
        const X = u.valToPos(t[i], 'x', true);
        const Y = u.valToPos(v[i], s.scale, true);
        if (i === 0) ctx.moveTo(X, Y); else ctx.lineTo(X, Y);
      }
      ctx.stroke();
    });
    ctx.restore();
  }

  resize() {
    const legend = this.u.root.querySelector('.u-legend');
    const lh = legend ? legend.offsetHeight : 0;
    this.width = this.el.clientWidth;
    const width = Math.max(100, Math.floor(this.width));
    const height = Math.max(60, Math.floor(this.el.clientHeight - lh - 2));
    if (width !== this.u.width || height !== this.u.height) this.u.setSize({ width, height });
  }

  canvas() { return this.u.ctx.canvas; }

  seriesLabels() { return this.spec.series.map((s) => s.label); }
}

export function errorPlot(el, axis, hooks) {
  return new TimePlot(el, {
    columns: ['error'],
    series: [series('error [m]', PALETTE[0], 'm', 1.5)],
    scales: { m: { range: (u, min, max) => [0, Math.max(max, 0.01) * 1.05] } },
    axes: [{ scale: 'm', size: 46 }],
  }, axis, hooks);
}

export const INPUT_VIEWS = {
  unicycle: {
    columns: ['v', 'omega'],
    series: [series('V [m/s]', PALETTE[0], 'v'), series('ω [rad/s]', PALETTE[1], 'w')],
    scales: { v: {}, w: {} },
    axes: [{ scale: 'v', size: 46, label: 'V', labelSize: 14 }, { scale: 'w', side: 1, size: 46, label: 'ω', labelSize: 14, grid: { show: false } }],
  },
  wheels: {
    columns: ['omega_left', 'omega_right'],
    series: [series('ω_L [rad/s]', PALETTE[2], 'w'), series('ω_R [rad/s]', PALETTE[3], 'w')],
    scales: { w: {} },
    axes: [{ scale: 'w', size: 46 }],
  },
  commands: {
    columns: ['cmd_left', 'cmd_right'],
    series: [series('cmd_L', PALETTE[2], 'n'), series('cmd_R', PALETTE[3], 'n')],
    scales: { n: { range: [-300, 300] } },
    axes: [{ scale: 'n', size: 46, splits: () => [-255, -100, 0, 100, 255] }],
    draw: drawCommandLimits,
  },
};

// ±255 limits as dashed lines and each saturated sample as a red dot.
function drawCommandLimits(u, plot) {
  const { ctx, bbox } = u;
  ctx.save();
  ctx.strokeStyle = '#c62828';
  ctx.lineWidth = devicePixelRatio;
  ctx.setLineDash([6 * devicePixelRatio, 4 * devicePixelRatio]);
  for (const limit of [255, -255]) {
    const y = u.valToPos(limit, 'n', true);
    ctx.beginPath();
    ctx.moveTo(bbox.left, y);
    ctx.lineTo(bbox.left + bbox.width, y);
    ctx.stroke();
  }
  ctx.setLineDash([]);
  const store = plot.store;
  if (store && store.saturatedCount > 0) {
    const { t, saturated, cmd_left: l, cmd_right: r } = store.cols;
    ctx.fillStyle = '#c62828';
    const rad = 2.2 * devicePixelRatio;
    const yTop = u.valToPos(255, 'n', true);
    const yBottom = u.valToPos(-255, 'n', true);
    let lastTop = -Infinity;     // one dot per pixel column and limit, however long the run
    let lastBottom = -Infinity;
    ctx.beginPath();
    for (let i = 0; i < store.length; i++) {
      if (!saturated[i]) continue;
      const x = Math.round(u.valToPos(t[i], 'x', true));
      if ((l[i] >= 255 || r[i] >= 255) && x !== lastTop) {
        ctx.moveTo(x + rad, yTop);
        ctx.arc(x, yTop, rad, 0, 2 * Math.PI);
        lastTop = x;
      }
      if ((l[i] <= -255 || r[i] <= -255) && x !== lastBottom) {
        ctx.moveTo(x + rad, yBottom);
        ctx.arc(x, yBottom, rad, 0, 2 * Math.PI);
        lastBottom = x;
      }
    }
    ctx.fill();
  }
  ctx.restore();
}

export class InputPlot extends TimePlot {
  constructor(el, axis, hooks, view = 'unicycle') {
    super(el, INPUT_VIEWS[view], axis, hooks);
    this.view = view;
  }

  setView(view) {
    if (!INPUT_VIEWS[view] || view === this.view) return;
    this.view = view;
    this.spec = INPUT_VIEWS[view];
    this.build();
    this.update();
  }
}

export const GAIN_COLUMNS = ['k11', 'k12', 'k13', 'k21', 'k22', 'k23'];

export function gainPlot(el, axis, hooks) {
  return new TimePlot(el, {
    liveLegend: false,  // seven series: labels only; the caption shows the current values
    decimate: 'stride', // the gain and ρ vary smoothly with the reference
    columns: [...GAIN_COLUMNS, 'spectral_radius'],
    series: [
      ...GAIN_COLUMNS.map((n, i) => series(n, PALETTE[i], 'k', 1.2)),
      { ...series('ρ(A−BK)', '#17202e', 'rho', 2), dash: [5, 3] },
    ],
    scales: { k: {}, rho: { range: (u, min, max) => [Math.min(min, 0.9), 1.0] } },
    axes: [{ scale: 'k', size: 46 }, { scale: 'rho', side: 1, size: 46, grid: { show: false }, label: 'ρ', labelSize: 14 }],
  }, axis, hooks);
}

// A tune's convergence: the best score so far against the evaluation (a line), and each
// evaluation's own score (points), on a log scale: the scores of a search span decades (a
// refused or penalized candidate scores far above the rest). A score of 0 or less is not drawn.
export class ConvergencePlot {
  // height [CSS px] is fixed: the plot may be built in a hidden view, whose height is 0.
  constructor(el, { height = 200 } = {}) {
    this.el = el;
    this.data = [[], [], []];  // evaluation, best so far, this evaluation's score
    const positive = (v) => (Number.isFinite(v) && v > 0 ? v : null);
    this.positive = positive;
    const value = (u, v) => (v == null ? '–' : v.toPrecision(4));
    this.u = new uPlot({
      width: Math.max(100, el.clientWidth),
      height,
      pxAlign: 1,
      cursor: { drag: { x: false, y: false }, points: { size: 5 } },
      scales: { x: { time: false }, y: { distr: 3 } },
      series: [
        { label: 'evaluation', value: (u, v) => (v == null ? '–' : String(v)) },
        { ...series('best so far', PALETTE[0], 'y', 2), value },
        { label: 'score', stroke: PALETTE[1], scale: 'y', width: 0, value, paths: () => null, points: { show: true, size: 4, stroke: PALETTE[1], fill: PALETTE[1] } },
      ],
      axes: [{ ...AXIS, label: '', size: 30 }, { ...AXIS, size: 56, values: (u, ticks) => ticks.map((t) => (t == null ? '' : t.toPrecision(2))) }],
    }, this.data, el);
    this.observer = new ResizeObserver(() => {
      const width = Math.max(100, el.clientWidth);
      if (el.clientWidth > 0 && width !== this.u.width) this.u.setSize({ width, height });
    });
    this.observer.observe(el);
  }

  // Trace entries ({evaluation, score, best}) to add; `reset` starts a new tune.
  append(entries, { reset = false } = {}) {
    if (reset) this.data = [[], [], []];
    for (const e of entries) {
      this.data[0].push(e.evaluation);
      this.data[1].push(this.positive(e.best));
      this.data[2].push(this.positive(e.score));
    }
    this.u.setData(this.data);
  }

  get length() { return this.data[0].length; }
}
