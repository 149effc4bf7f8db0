// The fleet map: every session's robot on one field, from the fleet stream's 5 Hz summaries,
// with a short trail, coloured by state; a robot-bound session is drawn as a filled marker in
// a ring, a simulated one as an outline. Hover (or pick with the arrow keys) for the figures,
// click (or Enter) to open the session.
//
// One canvas, redrawn only when a summary arrived or the pointer moved: the grid, then a path
// per state colour for the trails and for the markers, so 500 robots are a dozen strokes.

import { TERMINAL } from './fleet.js';

export const STATE_COLORS = {
  running: '#2e7d32', paused: '#a86400', created: '#5c6778',
  finished: '#1f5fbf', stopped: '#6b7688', faulted: '#c62828',
};
// The trails in each state's colour at 45 % over white, opaque: translucent strokes cost
// about twice as much to rasterize. The trails are 1 px wide: the rasterizer draws those as
// hairlines, several times faster than 1.5 px for 500 robots. The markers keep 1.5 px, so that
// their outline shows the state's colour itself rather than an antialiased blend of it.
const TRAIL_COLORS = Object.fromEntries(Object.entries(STATE_COLORS).map(([state, hex]) => {
  const mix = (i) => Math.round(255 - 0.45 * (255 - parseInt(hex.slice(i, i + 2), 16)));
  return [state, `rgb(${mix(1)}, ${mix(3)}, ${mix(5)})`];
}));
const TRAIL = 8;         // poses kept per session (1.6 s of summaries at 5 Hz)
const HIT_PX = 12;
const MIN_SPAN_M = 2;    // [m] the smallest field shown
const PAD = 0.12;        // share of the span kept around the robots

const fmt = (v, digits) => (Number.isFinite(v) ? v.toFixed(digits) : '–');
const pct = (v) => (Number.isFinite(v) ? `${(100 * v).toFixed(0)} %` : '–');

// The figures of one session as the tooltip (and a screen reader) says them.
export function describe(s) {
  const lines = [`session ${s.id} · ${s.state}${s.stopReason ? ` (${s.stopReason})` : ''}`];
  lines.push(s.robot ? `robot ${s.robot}` : `simulated (${s.plant})`);
  lines.push(`t ${fmt(s.t, 1)} s · error ${fmt(s.error, 3)} m`);
  lines.push(`saturated ${pct(s.saturated)} of the run, ${pct(s.recent)} of the last 20 steps`);
  if (s.link) {
    lines.push(`link ${s.link.connected ? 'connected' : 'lost'} · latency ${fmt(s.link.command_latency_ms, 1)} ms · ${fmt(s.link.line_rate, 0)} lines/s`);
  }
  return lines;
}

export class FleetMap {
  // tip: the element that shows the figures of the robot under the pointer; onOpen(id).
  constructor(canvas, tip, { onOpen, requestDraw }) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.tip = tip;
    this.onOpen = onOpen;
    this.requestDraw = requestDraw;
    this.entries = new Map();   // id -> {s, trail: Float64Array, n, head, step}
    this.showEnded = false;
    this.alerted = new Set();
    this.visible = false;
    this.dirty = true;
    this.view = { cx: 0, cy: 0, s: 50 };
    this.bounds = null;         // the world rectangle shown, kept while the robots stay inside
    this.hover = null;          // id under the pointer, or picked with the keyboard
    this.keyed = false;         // the hover comes from the keyboard
    this.shownIds = [];         // drawn, in draw order
    this.px = new Float32Array(0);
    this.width = 1;
    this.height = 1;
    this.dpr = 1;
    new ResizeObserver(() => { this.resize(); this.changed(); }).observe(canvas);
    this.bindInput();
  }

  changed() {
    this.dirty = true;
    if (this.visible) this.requestDraw();
  }

  setVisible(visible) {
    this.visible = visible;
    if (visible) { this.resize(); this.changed(); }
  }

  setShowEnded(show) { this.showEnded = show; this.bounds = null; this.changed(); }

  setAlerted(ids) { this.alerted = ids; this.changed(); }

  // A fleet summary: every session, as summarize() reads it.
  update(list) {
    const seen = new Set();
    for (const s of list) {
      seen.add(s.id);
      let e = this.entries.get(s.id);
      if (!e) {
        e = { s, trail: new Float64Array(2 * TRAIL), n: 0, head: 0, step: -1 };
        this.entries.set(s.id, e);
      }
      e.s = s;
      if (s.step < e.step) { e.n = 0; e.head = 0; }  // reset: a new run
      if (s.x !== null && s.step !== e.step) {
        e.trail[2 * e.head] = s.x;
        e.trail[2 * e.head + 1] = s.y;
        e.head = (e.head + 1) % TRAIL;
        if (e.n < TRAIL) e.n += 1;
      }
      e.step = s.step;
    }
    for (const id of this.entries.keys()) if (!seen.has(id)) this.entries.delete(id);
    this.changed();
  }

  // A state event between summaries (a fault shows at once).
  state(event) {
    const e = this.entries.get(String(event.id));
    if (!e) return;
    e.s.state = event.state;
    e.s.stopReason = event.stop_reason;
    if ('robot' in event) e.s.robot = event.robot;
    this.changed();
  }

  deleted(id) { this.entries.delete(String(id)); this.changed(); }

  shown(e) {
    return e.s.x !== null && (this.showEnded || !TERMINAL.has(e.s.state) || e.s.state === 'faulted');
  }

  resize() {
    const rect = this.canvas.getBoundingClientRect();
    this.dpr = window.devicePixelRatio || 1;
    this.width = Math.max(1, rect.width);
    this.height = Math.max(1, rect.height);
    this.canvas.width = Math.round(this.width * this.dpr);
    this.canvas.height = Math.round(this.height * this.dpr);
    this.bounds = null;
  }

  // Keeps the view while every robot shown stays inside it and fills a fair share of it.
  fit(list) {
    let x0 = Infinity; let x1 = -Infinity; let y0 = Infinity; let y1 = -Infinity;
    for (const e of list) {
      const { x, y } = e.s;
      if (x < x0) x0 = x; if (x > x1) x1 = x;
      if (y < y0) y0 = y; if (y > y1) y1 = y;
    }
    if (!list.length) { x0 = -1; x1 = 1; y0 = -1; y1 = 1; }
    const b = this.bounds;
    const inside = b && x0 >= b.x0 && x1 <= b.x1 && y0 >= b.y0 && y1 <= b.y1;
    const tight = b && (x1 - x0) * (y1 - y0) * 6 >= (b.x1 - b.x0) * (b.y1 - b.y0);
    if (inside && (tight || (b.x1 - b.x0) <= MIN_SPAN_M + 1e-9)) return;
    const span = Math.max(MIN_SPAN_M, x1 - x0, y1 - y0);
    const m = span * PAD;
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    const w = Math.max(x1 - x0 + 2 * m, MIN_SPAN_M);
    const h = Math.max(y1 - y0 + 2 * m, MIN_SPAN_M);
    this.bounds = { x0: cx - w / 2, x1: cx + w / 2, y0: cy - h / 2, y1: cy + h / 2 };
    this.view = { cx, cy, s: Math.min(this.width / w, this.height / h) };
  }

  X(x) { return this.width / 2 + (x - this.view.cx) * this.view.s; }
  Y(y) { return this.height / 2 - (y - this.view.cy) * this.view.s; }

  draw() {
    if (!this.dirty || !this.visible) return;
    this.dirty = false;
    const list = [];
    for (const e of this.entries.values()) if (this.shown(e)) list.push(e);
    this.fit(list);
    const ctx = this.ctx;
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, this.width, this.height);
    this.drawGrid(ctx);
    // Per state colour: the trails, then the markers (outlines for simulated robots, filled
    // in a ring for real ones).
    const groups = new Map();
    for (const e of list) {
      let g = groups.get(e.s.state);
      if (!g) { g = []; groups.set(e.s.state, g); }
      g.push(e);
    }
    if (this.px.length < 2 * list.length) this.px = new Float32Array(4 * list.length + 64);
    const ids = [];
    let k = 0;
    for (const [state, group] of groups) {
      const color = STATE_COLORS[state] || '#5c6778';
      ctx.strokeStyle = TRAIL_COLORS[state] || '#c8ccd4';
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (const e of group) {
        if (e.n < 2) continue;
        for (let j = 0; j < e.n; j++) {
          const i = (e.head - e.n + j + TRAIL) % TRAIL;
          const X = this.X(e.trail[2 * i]);
          const Y = this.Y(e.trail[2 * i + 1]);
          if (j === 0) ctx.moveTo(X, Y); else ctx.lineTo(X, Y);
        }
      }
      ctx.stroke();
      const sim = new Path2D();
      const real = new Path2D();
      const rings = new Path2D();
      for (const e of group) {
        const X = this.X(e.s.x);
        const Y = this.Y(e.s.y);
        this.px[2 * k] = X;
        this.px[2 * k + 1] = Y;
        ids.push(e.s.id);
        k += 1;
        const th = e.s.theta || 0;
        const c = Math.cos(th);
        const sn = Math.sin(th);
        // A triangle pointing along the heading (y up in the world, down on the canvas),
        // closed by a line back to its tip: closePath() costs ten times a lineTo() here (the
        // tip's corner is then two butt ends rather than a mitre, a fraction of a pixel).
        const path = e.s.plant === 'robot' ? real : sim;
        const tipX = X + 8 * c;
        const tipY = Y - 8 * sn;
        path.moveTo(tipX, tipY);
        path.lineTo(X - 5 * c + 4.5 * sn, Y + 5 * sn + 4.5 * c);
        path.lineTo(X - 5 * c - 4.5 * sn, Y + 5 * sn - 4.5 * c);
        path.lineTo(tipX, tipY);
        if (e.s.plant === 'robot') {
          rings.moveTo(X + 10.5, Y);
          rings.arc(X, Y, 10.5, 0, 2 * Math.PI);
        }
      }
      ctx.fillStyle = color;
      ctx.fill(real);
      ctx.lineWidth = 1.5;
      ctx.strokeStyle = color;
      ctx.stroke(rings);
      ctx.fillStyle = '#ffffff';
      ctx.fill(sim);
      ctx.stroke(sim);
    }
    // What needs attention, and what the pointer or the keyboard picked.
    if (this.alerted.size || this.hover !== null) {
      const alerts = new Path2D();
      for (let i = 0; i < ids.length; i++) {
        if (!this.alerted.has(ids[i])) continue;
        alerts.moveTo(this.px[2 * i] + 14, this.px[2 * i + 1]);
        alerts.arc(this.px[2 * i], this.px[2 * i + 1], 14, 0, 2 * Math.PI);
      }
      ctx.setLineDash([3, 2]);
      ctx.strokeStyle = '#c62828';
      ctx.lineWidth = 2;
      ctx.stroke(alerts);
      ctx.setLineDash([]);
      const h = ids.indexOf(this.hover);
      if (h >= 0) {
        ctx.beginPath();
        ctx.arc(this.px[2 * h], this.px[2 * h + 1], 16, 0, 2 * Math.PI);
        ctx.strokeStyle = '#17202e';
        ctx.lineWidth = 2.5;
        ctx.stroke();
      }
    }
    this.shownIds = ids;
    this.drawTip();
  }

  drawGrid(ctx) {
    const s = this.view.s;
    let step = 1;
    while (step * s < 24) step *= step === 1 ? 5 : 2;
    const wx = (px) => this.view.cx + (px - this.width / 2) / s;
    const wy = (py) => this.view.cy - (py - this.height / 2) / s;
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#e3e7ee';
    ctx.beginPath();
    for (let x = Math.floor(wx(0) / step) * step; x <= wx(this.width); x += step) {
      const X = Math.round(this.X(x)) + 0.5;
      ctx.moveTo(X, 0); ctx.lineTo(X, this.height);
    }
    for (let y = Math.floor(wy(this.height) / step) * step; y <= wy(0); y += step) {
      const Y = Math.round(this.Y(y)) + 0.5;
      ctx.moveTo(0, Y); ctx.lineTo(this.width, Y);
    }
    ctx.stroke();
    ctx.fillStyle = '#5c6778';
    ctx.font = '11px system-ui, sans-serif';
    ctx.fillText(`grid ${step} m`, this.width - 62, 14);
  }

  // The nearest robot drawn within HIT_PX of a canvas point, or null.
  hit(x, y) {
    let best = null;
    let bestD = HIT_PX * HIT_PX;
    for (let i = 0; i < this.shownIds.length; i++) {
      const dx = this.px[2 * i] - x;
      const dy = this.px[2 * i + 1] - y;
      const d = dx * dx + dy * dy;
      if (d <= bestD) { bestD = d; best = this.shownIds[i]; }
    }
    return best;
  }

  // Where the robot `id` is drawn [CSS px], or null.
  positionOf(id) {
    const i = this.shownIds.indexOf(id);
    return i < 0 ? null : [this.px[2 * i], this.px[2 * i + 1]];
  }

  drawTip() {
    const e = this.hover !== null ? this.entries.get(this.hover) : null;
    const at = e ? this.positionOf(this.hover) : null;
    if (!e || !at) {
      if (!this.tip.hidden) this.tip.hidden = true;
      return;
    }
    const text = describe(e.s).join('\n');
    if (this.tip.textContent !== text) this.tip.textContent = text;
    this.tip.hidden = false;
    const left = Math.min(at[0] + 18, this.width - 360);
    const top = at[1] + 18 > this.height - 90 ? Math.max(0, at[1] - 100) : at[1] + 18;
    this.tip.style.transform = `translate(${Math.max(0, left)}px, ${top}px)`;
  }

  setHover(id, keyed = false) {
    if (id === this.hover && keyed === this.keyed) return;
    this.hover = id;
    this.keyed = keyed;
    this.changed();
  }

  bindInput() {
    const c = this.canvas;
    const local = (event) => {
      const rect = c.getBoundingClientRect();
      return [event.clientX - rect.left, event.clientY - rect.top];
    };
    c.addEventListener('pointermove', (event) => this.setHover(this.hit(...local(event))));
    c.addEventListener('pointerleave', () => { if (!this.keyed) this.setHover(null); });
    c.addEventListener('click', (event) => {
      const id = this.hit(...local(event));
      if (id !== null) this.onOpen(id);
    });
    c.addEventListener('blur', () => { if (this.keyed) this.setHover(null); });
    c.addEventListener('keydown', (event) => {
      const ids = [...this.shownIds].sort((a, b) => a.localeCompare(b, undefined, { numeric: true }));
      if (!ids.length) return;
      const k = event.key;
      const i = ids.indexOf(this.hover);
      if (k === 'ArrowRight' || k === 'ArrowDown') {
        event.preventDefault();
        this.setHover(ids[(i + 1) % ids.length], true);
      } else if (k === 'ArrowLeft' || k === 'ArrowUp') {
        event.preventDefault();
        this.setHover(ids[(i - 1 + ids.length) % ids.length], true);
      } else if (k === 'Home' || k === 'End') {
        event.preventDefault();
        this.setHover(ids[k === 'Home' ? 0 : ids.length - 1], true);
      } else if (k === 'Enter' && this.hover !== null) {
        event.preventDefault();
        this.onOpen(this.hover);
      } else if (k === 'Escape') {
        this.setHover(null);
      }
    });
  }
}
