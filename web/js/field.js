// The main plot on a plain canvas: equal axes in metres on a 1 m grid, the robot to scale
// (body, two wheels, heading), the desired pose, both histories, and the waypoints with
// their tolerance circles, which can be added, dragged and deleted with the pointer.
//
// Three layers keep a redraw cheap with a long history: the grid and waypoints (redrawn when
// the view or the waypoints change), the histories (extended incrementally), and the poses
// (drawn every frame). The canvas shown is composed from the layers in full only when one of
// them was redrawn; otherwise only the rectangles that changed (the poses, old and new, and
// the new pieces of history) are composed again.

import { bindFieldInput } from './field-input.js';
import { B_COLOR } from './plots.js';

const COLORS = {
  grid: '#e3e7ee', axis: '#aeb7c5', label: '#6b7688',
  robot: '#1f5fbf', robotFill: 'rgba(31, 95, 191, 0.18)', wheel: '#17202e',
  // The desired history: the reference colour at 45 % over white, as an opaque colour (the
  // legend's swatch); opaque strokes rasterize at about half the cost of translucent ones.
  ref: '#d9730d', refTrail: '#f2c59a', refPreview: '#d9730d',  // refPreview: dashed, as in the legend
  wp: '#2e7d32', wpDone: '#9bbf9d', wpFill: 'rgba(46, 125, 50, 0.08)', select: '#ffb000',
  b: B_COLOR, bFill: 'rgba(216, 27, 156, 0.16)',
  ghost: '#8a94a6', ghostFill: 'rgba(138, 148, 166, 0.15)',
};
const ROBOT_A = { line: COLORS.robot, fill: COLORS.robotFill, wheel: COLORS.wheel };
const ROBOT_B = { line: COLORS.b, fill: COLORS.bFill, wheel: COLORS.b };
const ROBOT_GHOST = { line: COLORS.ghost, fill: COLORS.ghostFill, wheel: COLORS.ghost };
// The robot's twin, beside the robot: where the commands should have taken it.
const ROBOT_TWIN = { line: '#0f8b8d', fill: 'rgba(15, 139, 141, 0.12)', wheel: '#0f8b8d' };
const HIT_PX = 10;
const PAD_M = 0.35;         // [m] room around the fitted bounds for the robot and the tolerance circles
const BOUNDS_SLACK = 0.15;  // [m] how far into that room the run may go before the view refits
const REBUILD_SLICE = 400;  // frames of history redrawn per animation frame by a crisp rebuild

export class FieldView {
  constructor(canvas, { onWaypointsChange, onCoords } = {}) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.onWaypointsChange = onWaypointsChange || (() => {});
    this.onCoords = onCoords || (() => {});
    this.scene = {
      mode: 'trajectory', waypoints: [], tolerance: 0.05, point: null,
      robot: { wheel_radius: 0.0325, half_track: 0.063 }, pose: { x: 0, y: 0, theta: 0 }, editable: false,
    };
    this.store = null;
    this.preview = null;      // {x, y}: the reference path of the form's config, before a run
    this.previewVersion = 0;
    this.cursor = null;       // index of the last frame shown; null follows the run
    this.overlay = null;      // run B: {store, offset, version}, drawn in its own colour
    this.hoverT = null;       // [s] the instant a time plot's cursor points at, or null
    this.view = { cx: 0, cy: 0, s: 100 };
    this.autoFit = true;
    this.bounds = null;       // fitted world bounds, grown as the run leaves them
    this.boundsIndex = 0;     // frames already inside the bounds
    this.selected = -1;
    this.drag = null;
    this.width = 0;
    this.height = 0;
    this.dpr = 1;
    this.staticLayer = document.createElement('canvas');
    this.trailLayer = document.createElement('canvas');
    this.staticKey = '';
    this.trail = { key: '', drawn: 0, version: -1 };
    this.layersChanged = true;  // compose the whole canvas on the next render
    this.poseRects = [];        // where the poses were drawn [CSS px]
    this.dirty = true;
    this.requestRender = () => {};
    this.resize();
    new ResizeObserver(() => { this.resize(); this.requestRender(); }).observe(canvas);
    bindFieldInput(this);
  }

  // Scene: {mode, waypoints: [[x, y]...], tolerance, point: [x, y] | null, robot, pose, editable}
  // A scene equal to the one shown changes nothing (state changes set it again).
  setScene(scene, { refit = false } = {}) {
    if (refit) this.fit();
    if (sameScene(this.scene, scene)) return;
    Object.assign(this.scene, scene);
    this.staticKey = '';
    this.dirty = true;
  }

  setStore(store) { this.store = store; this.fit(); }

  // The reference path to show while no run is on the plot (null for none).
  setPreview(points) {
    this.preview = points;
    this.previewVersion += 1;
    this.staticKey = '';
    if (this.autoFit && (!this.store || this.store.length === 0)) { this.bounds = null; this.boundsIndex = 0; }
    this.dirty = true;
    this.requestRender();
  }

  setCursor(index) {
    this.cursor = index;
    this.dirty = true;
  }

  // Run B over the run shown: its path, and its robot at the time shown less B's offset.
  setOverlay(overlay) {
    this.overlay = overlay && overlay.store.length ? overlay : null;
    this.staticKey = '';
    if (this.autoFit) { this.bounds = null; this.boundsIndex = 0; }
    this.dirty = true;
  }

  // A faded robot where the run was at time t [s] (a time plot's cursor), or none.
  setHoverTime(t) {
    if (t === this.hoverT) return;
    this.hoverT = t;
    this.dirty = true;
  }

  fit() {
    this.autoFit = true;
    this.bounds = null;
    this.boundsIndex = 0;
    this.dirty = true;
  }

  resize() {
    const rect = this.canvas.getBoundingClientRect();
    this.dpr = window.devicePixelRatio || 1;
    this.width = Math.max(1, rect.width);
    this.height = Math.max(1, rect.height);
    for (const c of [this.canvas, this.staticLayer, this.trailLayer]) {
      c.width = Math.round(this.width * this.dpr);
      c.height = Math.round(this.height * this.dpr);
    }
    this.staticKey = '';
    this.trail.key = '';
    this.layersChanged = true;
    if (this.autoFit) { this.bounds = null; this.boundsIndex = 0; }
    this.dirty = true;
  }

  // World <-> canvas (CSS pixels).
  px(x) { return this.width / 2 + (x - this.view.cx) * this.view.s; }
  py(y) { return this.height / 2 - (y - this.view.cy) * this.view.s; }
  wx(px) { return this.view.cx + (px - this.width / 2) / this.view.s; }
  wy(py) { return this.view.cy - (py - this.height / 2) / this.view.s; }

  shown() {
    const n = this.store ? this.store.length : 0;
    return this.cursor === null ? n : Math.min(n, this.cursor + 1);
  }

  // Grows the fitted bounds over the scene and the frames shown; true when the view moved.
  updateBounds(n) {
    if (!this.autoFit) return false;
    let b = this.bounds;
    const fresh = !b;
    if (fresh) {
      b = { x0: Infinity, x1: -Infinity, y0: Infinity, y1: -Infinity };
      const add = (x, y) => {
        if (x < b.x0) b.x0 = x; if (x > b.x1) b.x1 = x;
        if (y < b.y0) b.y0 = y; if (y > b.y1) b.y1 = y;
      };
      add(this.scene.pose.x, this.scene.pose.y);
      for (const [x, y] of this.scene.waypoints) add(x, y);
      if (this.scene.point) add(this.scene.point[0], this.scene.point[1]);
      if (this.preview) for (let i = 0; i < this.preview.x.length; i++) add(this.preview.x[i], this.preview.y[i]);
      if (this.overlay) {
        const { x, y } = this.overlay.store.cols;
        for (let i = 0; i < this.overlay.store.length; i++) add(x[i], y[i]);
      }
      this.boundsIndex = 0;
      this.bounds = b;
      this.scanInto(b, 0, n, add);
      this.frameBounds();
      return true;
    }
    if (n <= this.boundsIndex) return false;
    let grew = false;
    // A point within the view's padding needs no refit: it is drawn whole already.
    const e = BOUNDS_SLACK;
    const add = (x, y) => {
      if (x < b.x0 - e || x > b.x1 + e || y < b.y0 - e || y > b.y1 + e) {
        b.x0 = Math.min(b.x0, x); b.x1 = Math.max(b.x1, x);
        b.y0 = Math.min(b.y0, y); b.y1 = Math.max(b.y1, y);
        grew = true;
      }
    };
    this.scanInto(b, this.boundsIndex, n, add);
    this.boundsIndex = n;
    if (grew) {
      // Grow with room to spare, so a run that keeps widening refits rarely.
      const mx = (b.x1 - b.x0) * 0.15;
      const my = (b.y1 - b.y0) * 0.15;
      b.x0 -= mx; b.x1 += mx; b.y0 -= my; b.y1 += my;
      this.frameBounds();
    }
    return grew;
  }

  scanInto(b, from, to, add) {
    if (!this.store) return;
    const { x, y, x_ref: xr, y_ref: yr } = this.store.cols;
    for (let i = from; i < to; i++) { add(x[i], y[i]); add(xr[i], yr[i]); }
    this.boundsIndex = Math.max(this.boundsIndex, to);
  }

  frameBounds() {
    const b = this.bounds;
    const pad = PAD_M;
    const w = Math.max(2, b.x1 - b.x0 + 2 * pad);
    const h = Math.max(2, b.y1 - b.y0 + 2 * pad);
    this.view.cx = (b.x0 + b.x1) / 2;
    this.view.cy = (b.y0 + b.y1) / 2;
    this.view.s = Math.min(this.width / w, this.height / h) * 0.94;
  }

  sizeKey() { return `${this.width}x${this.height}@${this.dpr}`; }

  // Maps the trail layer drawn for view `old` onto the current view (a zoom out).
  rescaleTrails(old) {
    const a = this.view.s / old.s;
    const bx = (this.width / 2) * (1 - a) + (old.cx - this.view.cx) * this.view.s;
    const by = (this.height / 2) * (1 - a) - (old.cy - this.view.cy) * this.view.s;
    if (!this.scratch) this.scratch = document.createElement('canvas');
    const scratch = this.scratch;
    scratch.width = this.trailLayer.width;
    scratch.height = this.trailLayer.height;
    scratch.getContext('2d').drawImage(this.trailLayer, 0, 0);
    this.clearLayer(this.trailLayer);
    const ctx = this.trailLayer.getContext('2d');
    ctx.setTransform(a, 0, 0, a, bx * this.dpr, by * this.dpr);
    ctx.drawImage(scratch, 0, 0);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
  }

  viewKey() { return `${this.width}x${this.height}@${this.dpr}:${this.view.cx},${this.view.cy},${this.view.s}`; }

  // Draws the plot; cheap when nothing changed.
  render() {
    const n = this.shown();
    const store = this.store;
    const version = store ? store.version : -1;
    // Nothing new to show: the canvas stays as it is.
    if (!this.dirty && !this.rebuild && n === this.renderedN && version === this.renderedVersion) return;
    this.renderedN = n;
    this.renderedVersion = version;
    const moved = this.updateBounds(n);
    const vk = this.viewKey();
    const current = n > 0 ? store.value('waypoint', n - 1) : -1;
    const previewing = this.preview !== null;
    const sk = `${vk}|${this.scene.waypoints.length}|${current}|${this.selected}|${this.scene.tolerance}|${this.scene.point}|${this.wpVersion || 0}|${previewing}|${this.previewVersion}|${this.overlay ? this.overlay.version : -1}`;
    if (sk !== this.staticKey) {
      this.drawStatic(current, previewing);
      this.staticKey = sk;
      this.layersChanged = true;
    }
    const t = this.trail;
    const sameRun = t.version === version && n >= t.drawn && t.drawn > 0;
    if (t.key !== vk && sameRun && moved && t.view && t.size === this.sizeKey() && this.view.s <= t.view.s) {
      // The run grew out of the view: zoom the drawn histories out with the view (one blit)
      // rather than redrawing every segment, and redraw them crisp once the view settles.
      this.rescaleTrails(t.view);
      this.layersChanged = true;
      t.key = vk;
      t.view = { ...this.view };
      this.rebuild = null;
      clearTimeout(this.crispTimer);
      this.crispTimer = setTimeout(() => this.startRebuild(), 1000);
    } else if (t.key !== vk || t.version !== version || n < t.drawn) {
      this.rebuild = null;
      this.clearLayer(this.trailLayer);
      this.trail = { key: vk, drawn: 0, version, view: { ...this.view }, size: this.sizeKey() };
      this.layersChanged = true;
    }
    const rects = [];
    if (n > this.trail.drawn) {
      const box = this.drawTrails(this.trailLayer, this.trail.drawn, n);
      if (box) rects.push(box);
      this.trail.drawn = n;
    }
    this.stepRebuild(n, vk, version);
    // The poses now, and where they go.
    let robot;
    let desired = null;
    let plan = null;
    let twin = null;
    if (n > 0) {
      const i = n - 1;
      const c = store.cols;
      robot = [c.x[i], c.y[i], c.theta[i]];
      desired = [c.x_ref[i], c.y_ref[i], c.theta_ref[i]];
      plan = store.mpcPath ? store.mpcPath(i) : null;
      if (store.hasTwin) twin = [c.x_twin[i], c.y_twin[i], c.theta_twin[i]];
    } else {
      const p = this.scene.pose;
      robot = [p.x, p.y, p.theta];
    }
    const poseRects = [this.robotRect(robot[0], robot[1])];
    if (desired) poseRects.push(this.desiredRect(desired[0], desired[1]));
    if (plan) poseRects.push(this.planRect(robot, plan));
    if (twin) poseRects.push(this.robotRect(twin[0], twin[1]));
    // Run B at the same instant, shifted by its offset; the instant a time plot points at.
    const tShown = n > 0 ? store.value('t', n - 1) : 0;
    const b = this.overlay ? this.poseAt(this.overlay.store, tShown - this.overlay.offset) : null;
    if (b) poseRects.push(this.robotRect(b[0], b[1]));
    const ghost = this.hoverT !== null && store && store.length ? this.poseAt(store, this.hoverT) : null;
    if (ghost) poseRects.push(this.robotRect(ghost[0], ghost[1]));
    const ctx = this.ctx;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    if (this.layersChanged) {
      ctx.clearRect(0, 0, this.canvas.width, this.canvas.height);
      ctx.drawImage(this.staticLayer, 0, 0);
      ctx.drawImage(this.trailLayer, 0, 0);
      this.layersChanged = false;
    } else {
      for (const r of [...this.poseRects, ...rects, ...poseRects]) this.compose(r);
    }
    this.poseRects = poseRects;
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    if (ghost) this.drawRobot(...ghost, ROBOT_GHOST);
    if (twin) this.drawRobot(...twin, ROBOT_TWIN);
    if (b) this.drawRobot(...b, ROBOT_B);
    if (desired) this.drawDesired(...desired);
    if (plan) this.drawPlan(robot, plan);
    this.drawRobot(...robot, ROBOT_A);
    this.dirty = false;
  }

  // The pose [x, y, theta] of `store` at time t, held at its first and last frames.
  poseAt(store, t) {
    if (!store.length) return null;
    const i = t <= store.value('t', 0) ? 0 : store.indexAt(t + 1e-9);
    const c = store.cols;
    return [c.x[i], c.y[i], c.theta[i]];
  }

  // Composes the layers again inside rectangle r [CSS px], on whole device pixels.
  compose(r) {
    const d = this.dpr;
    const W = this.canvas.width;
    const H = this.canvas.height;
    const x0 = Math.max(0, Math.floor(r.x0 * d));
    const y0 = Math.max(0, Math.floor(r.y0 * d));
    const x1 = Math.min(W, Math.ceil(r.x1 * d));
    const y1 = Math.min(H, Math.ceil(r.y1 * d));
    if (x1 <= x0 || y1 <= y0) return;
    const w = x1 - x0;
    const h = y1 - y0;
    const ctx = this.ctx;
    ctx.clearRect(x0, y0, w, h);
    ctx.drawImage(this.staticLayer, x0, y0, w, h, x0, y0, w, h);
    ctx.drawImage(this.trailLayer, x0, y0, w, h, x0, y0, w, h);
  }

  // What drawRobot and drawDesired cover around a pose [CSS px], with a margin.
  robotRect(x, y) {
    const R = this.scene.robot.half_track * this.view.s;
    const r = this.scene.robot.wheel_radius * this.view.s;
    const reach = Math.max(Math.max(1.6 * R, 14) + 6, Math.hypot(Math.max(R, r), R) + 0.3 * R + 2) + 3;
    return square(this.px(x), this.py(y), reach);
  }

  // What drawPlan covers: the robot's position and the plan's points [CSS px], with a margin.
  planRect(robot, plan) {
    let x0 = this.px(robot[0]);
    let x1 = x0;
    let y0 = this.py(robot[1]);
    let y1 = y0;
    for (const [x, y] of plan) {
      const X = this.px(x);
      const Y = this.py(y);
      x0 = Math.min(x0, X); x1 = Math.max(x1, X);
      y0 = Math.min(y0, Y); y1 = Math.max(y1, Y);
    }
    return { x0: x0 - 4, y0: y0 - 4, x1: x1 + 4, y1: y1 + 4 };
  }

  // MPC's predicted path over its horizon: a dashed line from the robot through the plan's
  // points (the frame's mpc_path).
  drawPlan(robot, plan) {
    const ctx = this.ctx;
    ctx.save();
    ctx.strokeStyle = COLORS.robot;
    ctx.globalAlpha = 0.8;
    ctx.lineWidth = 1.5;
    ctx.setLineDash([4, 3]);
    ctx.beginPath();
    ctx.moveTo(this.px(robot[0]), this.py(robot[1]));
    for (const [x, y] of plan) ctx.lineTo(this.px(x), this.py(y));
    ctx.stroke();
    ctx.restore();
  }

  desiredRect(x, y) {
    const R = Math.max(this.scene.robot.half_track * this.view.s, 5);
    return square(this.px(x), this.py(y), Math.max(R, 1.6 * R, 14) + 4);
  }

  clearLayer(layer) {
    const ctx = layer.getContext('2d');
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, layer.width, layer.height);
  }

  drawStatic(current, previewing) {
    const ctx = this.staticLayer.getContext('2d');
    this.clearLayer(this.staticLayer);
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, this.width, this.height);
    this.drawGrid(ctx);
    if (previewing && this.preview.x.length > 1) {
      const { x, y } = this.preview;
      ctx.strokeStyle = COLORS.refPreview;
      ctx.lineWidth = 1.2;
      ctx.setLineDash([5, 5]);
      ctx.beginPath();
      ctx.moveTo(this.px(x[0]), this.py(y[0]));
      for (let i = 1; i < x.length; i++) ctx.lineTo(this.px(x[i]), this.py(y[i]));
      ctx.stroke();
      ctx.setLineDash([]);
    }
    const { waypoints, tolerance, point } = this.scene;
    const rTol = tolerance * this.view.s;
    if (waypoints.length && this.scene.mode === 'path') {
      ctx.lineWidth = 1;
      ctx.strokeStyle = 'rgba(46, 125, 50, 0.35)';
      ctx.setLineDash([4, 4]);
      ctx.beginPath();
      waypoints.forEach(([x, y], i) => (i ? ctx.lineTo(this.px(x), this.py(y)) : ctx.moveTo(this.px(x), this.py(y))));
      ctx.stroke();
      ctx.setLineDash([]);
      const labels = waypoints.length <= 200;
      ctx.font = '11px system-ui, sans-serif';
      waypoints.forEach(([x, y], i) => {
        const done = current >= 0 && i < current;
        const color = done ? COLORS.wpDone : COLORS.wp;
        const X = this.px(x);
        const Y = this.py(y);
        ctx.beginPath();
        ctx.arc(X, Y, Math.max(rTol, 1.5), 0, 2 * Math.PI);
        ctx.fillStyle = COLORS.wpFill;
        ctx.fill();
        ctx.lineWidth = i === current ? 2 : 1;
        ctx.strokeStyle = color;
        ctx.stroke();
        ctx.beginPath();
        ctx.arc(X, Y, i === this.selected ? 5 : 3.5, 0, 2 * Math.PI);
        ctx.fillStyle = i === this.selected ? COLORS.select : color;
        ctx.fill();
        if (labels) {
          ctx.fillStyle = color;
          ctx.fillText(String(i + 1), X + 6, Y - 6);
        }
      });
    }
    if (this.overlay) this.drawOverlayPath(ctx);
    if (point && this.scene.mode === 'trajectory') {
      const X = this.px(point[0]);
      const Y = this.py(point[1]);
      ctx.beginPath();
      ctx.arc(X, Y, Math.max(rTol, 1.5), 0, 2 * Math.PI);
      ctx.fillStyle = COLORS.wpFill;
      ctx.fill();
      ctx.strokeStyle = COLORS.wp;
      ctx.lineWidth = 1.5;
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(X - 6, Y); ctx.lineTo(X + 6, Y); ctx.moveTo(X, Y - 6); ctx.lineTo(X, Y + 6);
      ctx.stroke();
    }
  }

  // Run B's robot path, thin in B's colour; points closer than a pixel are skipped.
  drawOverlayPath(ctx) {
    const { store } = this.overlay;
    const { x, y } = store.cols;
    ctx.strokeStyle = COLORS.b;
    ctx.lineWidth = 1.6;
    ctx.lineJoin = 'round';
    ctx.setLineDash([6, 3]);
    ctx.beginPath();
    let X = this.px(x[0]);
    let Y = this.py(y[0]);
    ctx.moveTo(X, Y);
    for (let i = 1; i < store.length; i++) {
      const nx = this.px(x[i]);
      const ny = this.py(y[i]);
      if (Math.abs(nx - X) + Math.abs(ny - Y) < 0.7 && i < store.length - 1) continue;
      X = nx;
      Y = ny;
      ctx.lineTo(X, Y);
    }
    ctx.stroke();
    ctx.setLineDash([]);
  }

  drawGrid(ctx) {
    const s = this.view.s;
    let step = 1;
    while (step * s < 14) step *= step === 1 ? 5 : 2;  // 1 m, else 5, 10, 20 m…
    const x0 = Math.floor(this.wx(0) / step) * step;
    const x1 = this.wx(this.width);
    const y0 = Math.floor(this.wy(this.height) / step) * step;
    const y1 = this.wy(0);
    ctx.lineWidth = 1;
    ctx.font = '11px system-ui, sans-serif';
    ctx.fillStyle = COLORS.label;
    const labelEvery = Math.max(1, Math.ceil(36 / (step * s)));
    for (let x = x0, k = Math.round(x0 / step); x <= x1; x += step, k++) {
      const X = Math.round(this.px(x)) + 0.5;
      ctx.strokeStyle = Math.abs(x) < 1e-9 ? COLORS.axis : COLORS.grid;
      ctx.beginPath(); ctx.moveTo(X, 0); ctx.lineTo(X, this.height); ctx.stroke();
      if (k % labelEvery === 0) ctx.fillText(`${+x.toFixed(3)}`, X + 3, this.height - 5);
    }
    for (let y = y0, k = Math.round(y0 / step); y <= y1; y += step, k++) {
      const Y = Math.round(this.py(y)) + 0.5;
      ctx.strokeStyle = Math.abs(y) < 1e-9 ? COLORS.axis : COLORS.grid;
      ctx.beginPath(); ctx.moveTo(0, Y); ctx.lineTo(this.width, Y); ctx.stroke();
      if (k % labelEvery === 0) ctx.fillText(`${+y.toFixed(3)}`, 4, Y - 3);
    }
    ctx.fillText(`grid ${step} m`, this.width - 62, 16);
  }

  // A crisp redraw of the histories, a slice per frame on a layer of its own, swapped in once
  // it has caught up: a long run never redraws its whole history in one frame.
  startRebuild() {
    const layer = this.spareLayer || document.createElement('canvas');
    layer.width = this.trailLayer.width;
    layer.height = this.trailLayer.height;
    this.clearLayer(layer);
    this.rebuild = { layer, drawn: 0, key: this.trail.key, version: this.trail.version };
    this.requestRender();
  }

  stepRebuild(n, vk, version) {
    const r = this.rebuild;
    if (!r) return;
    if (r.key !== vk || r.version !== version) { this.rebuild = null; return; }
    const to = Math.min(n, r.drawn + REBUILD_SLICE);
    if (to > r.drawn) {
      this.drawTrails(r.layer, r.drawn, to);
      // Paths are rasterized when a canvas is next read: reading a pixel here keeps each
      // slice's share in its own frame rather than all of it in the frame of the swap.
      r.layer.getContext('2d').getImageData(0, 0, 1, 1);
    }
    r.drawn = to;
    if (to >= n) {
      this.spareLayer = this.trailLayer;
      this.trailLayer = r.layer;
      this.trail.drawn = n;
      this.rebuild = null;
      this.layersChanged = true;
    } else {
      this.requestRender();
    }
  }

  // Draws the histories from frame `from` to `to`; returns the rectangle they cover [CSS px].
  drawTrails(layer, from, to) {
    const ctx = layer.getContext('2d');
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    ctx.lineJoin = 'round';
    ctx.lineCap = 'round';
    const c = this.store.cols;
    const start = Math.max(0, from - 1);
    const box = { x0: Infinity, y0: Infinity, x1: -Infinity, y1: -Infinity };
    const line = (xs, ys, color, width, cap) => {
      ctx.strokeStyle = color;
      ctx.lineWidth = width;
      ctx.lineCap = cap;
      ctx.beginPath();
      let X = this.px(xs[start]);
      let Y = this.py(ys[start]);
      ctx.moveTo(X, Y);
      let x0 = X;
      let x1 = X;
      let y0 = Y;
      let y1 = Y;
      for (let i = start + 1; i < to; i++) {
        X = this.px(xs[i]);
        Y = this.py(ys[i]);
        ctx.lineTo(X, Y);
        if (X < x0) x0 = X; else if (X > x1) x1 = X;
        if (Y < y0) y0 = Y; else if (Y > y1) y1 = Y;
      }
      ctx.stroke();
      // Round joins and caps reach half the width past the points; antialiasing a pixel more.
      const m = width / 2 + 2;
      box.x0 = Math.min(box.x0, x0 - m); box.x1 = Math.max(box.x1, x1 + m);
      box.y0 = Math.min(box.y0, y0 - m); box.y1 = Math.max(box.y1, y1 + m);
    };
    // The desired history wide and light underneath, the robot's thin on top: both stay
    // visible where the robot tracks well.
    // (Opaque, butt-ended: the pieces drawn frame by frame join without marks.)
    line(c.x_ref, c.y_ref, COLORS.refTrail, 4, 'butt');
    line(c.x, c.y, COLORS.robot, 1.6, 'round');
    return Number.isFinite(box.x0) ? box : null;
  }

  // The robot to scale: wheels at ±half_track, each 2·wheel_radius long; the body between them.
  drawRobot(x, y, theta, colors = ROBOT_A) {
    const ctx = this.ctx;
    const s = this.view.s;
    const R = this.scene.robot.half_track * s;
    const r = this.scene.robot.wheel_radius * s;
    ctx.save();
    ctx.translate(this.px(x), this.py(y));
    ctx.rotate(-theta);
    // body
    ctx.fillStyle = colors.fill;
    ctx.strokeStyle = colors.line;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    roundRect(ctx, -0.9 * R, -0.78 * R, 1.9 * R, 1.56 * R, 0.25 * R);
    ctx.fill();
    ctx.stroke();
    // wheels
    ctx.fillStyle = colors.wheel;
    const ww = Math.max(1.5, 0.28 * R);
    ctx.fillRect(-r, -R - ww / 2, 2 * r, ww);
    ctx.fillRect(-r, R - ww / 2, 2 * r, ww);
    // heading
    const len = Math.max(1.6 * R, 14);
    ctx.strokeStyle = colors.line;
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(0, 0);
    ctx.lineTo(len, 0);
    ctx.stroke();
    ctx.fillStyle = colors.line;
    ctx.beginPath();
    ctx.moveTo(len + 5, 0); ctx.lineTo(len - 3, -4); ctx.lineTo(len - 3, 4);
    ctx.closePath();
    ctx.fill();
    ctx.restore();
  }

  drawDesired(x, y, theta) {
    const ctx = this.ctx;
    const R = Math.max(this.scene.robot.half_track * this.view.s, 5);
    const X = this.px(x);
    const Y = this.py(y);
    ctx.save();
    ctx.strokeStyle = COLORS.ref;
    ctx.lineWidth = 1.5;
    ctx.setLineDash([3, 3]);
    ctx.beginPath();
    ctx.arc(X, Y, R, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.beginPath();
    ctx.moveTo(X, Y);
    ctx.lineTo(X + Math.cos(theta) * Math.max(1.6 * R, 14), Y - Math.sin(theta) * Math.max(1.6 * R, 14));
    ctx.stroke();
    ctx.restore();
  }

  // ---- pointer and keyboard ----
  hit(px, py) {
    if (this.scene.mode !== 'path') return -1;
    let best = -1;
    let bestD = HIT_PX * HIT_PX;
    this.scene.waypoints.forEach(([x, y], i) => {
      const dx = this.px(x) - px;
      const dy = this.py(y) - py;
      const d = dx * dx + dy * dy;
      if (d <= bestD) { bestD = d; best = i; }
    });
    return best;
  }

  local(event) {
    const rect = this.canvas.getBoundingClientRect();
    return [event.clientX - rect.left, event.clientY - rect.top];
  }

  changed(live) {
    this.wpVersion = (this.wpVersion || 0) + 1;
    this.dirty = true;
    this.onWaypointsChange(this.scene.waypoints.map((p) => [...p]), { live });
    this.requestRender();
  }

  remove(i) {
    this.scene.waypoints.splice(i, 1);
    this.selected = -1;
    this.changed(false);
  }

  zoom(factor, px, py) {
    const wx = this.wx(px);
    const wy = this.wy(py);
    this.autoFit = false;
    this.view.s = Math.min(5000, Math.max(2, this.view.s * factor));
    this.view.cx = wx - (px - this.width / 2) / this.view.s;
    this.view.cy = wy + (py - this.height / 2) / this.view.s;
    this.dirty = true;
    this.requestRender();
  }

  // The plot as a PNG data URL.
  toDataURL() { return this.canvas.toDataURL('image/png'); }
}

function square(x, y, reach) {
  return { x0: x - reach, y0: y - reach, x1: x + reach, y1: y + reach };
}

// Whether two scenes draw the same (the waypoints compared point by point).
function sameScene(a, b) {
  for (const key of ['mode', 'tolerance', 'editable']) if (a[key] !== b[key]) return false;
  if (String(a.point) !== String(b.point)) return false;
  const ra = a.robot || {};
  const rb = b.robot || {};
  if (ra.wheel_radius !== rb.wheel_radius || ra.half_track !== rb.half_track) return false;
  const pa = a.pose || {};
  const pb = b.pose || {};
  if (pa.x !== pb.x || pa.y !== pb.y || pa.theta !== pb.theta) return false;
  const wa = a.waypoints || [];
  const wb = b.waypoints || [];
  if (wa.length !== wb.length) return false;
  for (let i = 0; i < wa.length; i++) if (wa[i][0] !== wb[i][0] || wa[i][1] !== wb[i][1]) return false;
  return true;
}

function roundRect(ctx, x, y, w, h, r) {
  ctx.moveTo(x + r, y);
  ctx.arcTo(x + w, y, x + w, y + h, r);
  ctx.arcTo(x + w, y + h, x, y + h, r);
  ctx.arcTo(x, y + h, x, y, r);
  ctx.arcTo(x, y, x + w, y, r);
  ctx.closePath();
}
