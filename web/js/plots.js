// The time plots (uPlot): error, inputs (three views) and the gain with the closed-loop
// spectral radius. Each takes views of the frame store's columns, so a redraw copies nothing.

import uPlot from 'uplot';
import { Decimator } from './decimate.js';

const FONT = '11px system-ui, sans-serif';
const AXIS = { stroke: '#5c6778', font: FONT, grid: { stroke: '#eceff3', width: 1 }, ticks: { stroke: '#d6dbe3', width: 1, size: 4 } };
const PALETTE = ['#1f5fbf', '#d9730d', '#2e7d32', '#8e24aa', '#c62828', '#00838f', '#6d4c41'];

function series(label, color, scale, width = 1.5) {
  return { label, stroke: color, width, scale, points: { show: false } };
}

class TimePlot {
  // spec: {series: [...], axes: [...], scales: {...}, columns: [...names], draw(u, plot)}
  constructor(el, spec) {
    this.el = el;
    this.spec = spec;
    this.store = null;
    this.shownLength = -1;
    this.shownVersion = -1;
    this.marker = null;      // t of the timeline cursor, or null
    this.duration = 0;
    this.width = el.clientWidth;  // [CSS px], kept by resize(): a redraw reads no layout
    this.observer = new ResizeObserver(() => this.resize());
    this.observer.observe(el);
    this.build();
  }

  build() {
    this.decimator = new Decimator(this.spec.columns, 2000, this.spec.decimate || 'extremes');
    if (this.u) {
      const legend = this.u.root.querySelector('.u-legend');
      if (legend) this.observer.unobserve(legend);
      this.u.destroy();
    }
    const spec = this.spec;
    const plot = this;
    const opts = {
      width: Math.max(100, this.el.clientWidth),
      height: Math.max(60, this.el.clientHeight - 24),
      pxAlign: 1,
      // Hovering one plot shows the same instant on the others.
      cursor: { drag: { x: false, y: false }, points: { size: 5 }, sync: { key: 'ddrive-t' } },
      legend: { live: spec.liveLegend !== false },
      scales: {
        x: { time: false, range: (u, min, max) => [0, Math.max(plot.duration, max || 1)] },
        ...spec.scales,
      },
      series: [{ label: 't [s]', value: (u, v) => (v == null ? '–' : v.toFixed(2)) }, ...spec.series],
      axes: [{ ...AXIS, label: '', size: 30 }, ...spec.axes.map((a) => ({ ...AXIS, ...a }))],
      hooks: {
        draw: [(u) => {
          spec.draw?.(u, plot);
          plot.drawMarker(u);
        }],
      },
    };
    this.u = new uPlot(opts, this.data(), this.el);
    this.shownLength = -1;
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

  // Re-sets the data when the store grew or was reset; returns true when it redrew.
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
    this.u.batch(() => this.u.setData(this.data(), true));
    return true;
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

export function errorPlot(el) {
  return new TimePlot(el, {
    columns: ['error'],
    series: [series('error [m]', PALETTE[0], 'm', 1.5)],
    scales: { m: { range: (u, min, max) => [0, Math.max(max, 0.01) * 1.05] } },
    axes: [{ scale: 'm', size: 46 }],
  });
}

const INPUT_VIEWS = {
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
  constructor(el, view = 'unicycle') {
    super(el, INPUT_VIEWS[view]);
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

export function gainPlot(el) {
  const names = ['k11', 'k12', 'k13', 'k21', 'k22', 'k23'];
  return new TimePlot(el, {
    liveLegend: false,  // seven series: labels only; the caption shows the current values
    decimate: 'stride', // the gain and ρ vary smoothly with the reference
    columns: [...names, 'spectral_radius'],
    series: [
      ...names.map((n, i) => series(n, PALETTE[i], 'k', 1.2)),
      { ...series('ρ(A−BK)', '#17202e', 'rho', 2), dash: [5, 3] },
    ],
    scales: { k: {}, rho: { range: (u, min, max) => [Math.min(min, 0.9), 1.0] } },
    axes: [{ scale: 'k', size: 46 }, { scale: 'rho', side: 1, size: 46, grid: { show: false }, label: 'ρ', labelSize: 14 }],
  });
}
