// The frames of one run, column by column in growing typed arrays, so plots can take
// views of them without copying.

// Column names; the gain "k": [[k11, k12, k13], [k21, k22, k23]] is flattened.
export const COLUMNS = [
  'step', 't', 'x', 'y', 'theta', 'x_ref', 'y_ref', 'theta_ref', 'error',
  'v', 'omega', 'omega_left', 'omega_right', 'cmd_left', 'cmd_right', 'saturated', 'waypoint',
  'k11', 'k12', 'k13', 'k21', 'k22', 'k23', 'spectral_radius',
];
const GAIN = ['k11', 'k12', 'k13', 'k21', 'k22', 'k23'];
// The robot's twin (a robot-bound session with config.twin): kept beside the columns, 0 in
// frames without it; hasTwin says whether any frame had it.
export const TWIN_COLUMNS = ['x_twin', 'y_twin', 'theta_twin', 'twin_error'];
const SCALARS = COLUMNS.filter((name) => !GAIN.includes(name));

export class FrameStore {
  constructor() {
    this.version = 0;  // bumps on every reset, so views know to redraw from scratch
    this.reset();
  }

  reset() {
    this.length = 0;
    this.capacity = 0;
    this.cols = {};
    this.firstStep = 0;
    this.saturatedCount = 0;
    this.errorSum = 0;
    this.errorMax = 0;
    this.maxWaypoint = -1;
    this.paths = [];  // MPC's plan per frame, [[x, y], ...] (frame.mpc_path), where it has one
    this.hasTwin = false;
    this.version += 1;
    this.grow(1024);
  }

  grow(capacity) {
    for (const name of [...COLUMNS, ...TWIN_COLUMNS]) {
      const next = new Float64Array(capacity);
      if (this.cols[name]) next.set(this.cols[name].subarray(0, this.length));
      this.cols[name] = next;
    }
    this.capacity = capacity;
  }

  // The step the next frame must carry to keep the columns contiguous.
  get nextStep() { return this.length === 0 ? null : this.firstStep + this.length; }

  push(frame) {
    if (this.length === 0) this.firstStep = frame.step;
    if (this.length === this.capacity) this.grow(this.capacity * 2);
    const i = this.length;
    const c = this.cols;
    for (const name of SCALARS) {
      const value = frame[name];
      c[name][i] = typeof value === 'boolean' ? (value ? 1 : 0) : Number(value ?? 0);
    }
    const k = frame.k;
    if (Array.isArray(k) && k.length === 2) {
      c.k11[i] = k[0][0]; c.k12[i] = k[0][1]; c.k13[i] = k[0][2];
      c.k21[i] = k[1][0]; c.k22[i] = k[1][1]; c.k23[i] = k[1][2];
    } else {
      for (const name of GAIN) c[name][i] = Number(frame[name] ?? 0);
    }
    if (Array.isArray(frame.mpc_path) && frame.mpc_path.length) this.paths[i] = frame.mpc_path;
    const twin = frame.twin_error !== undefined;
    if (twin) this.hasTwin = true;
    for (const name of TWIN_COLUMNS) c[name][i] = twin ? Number(frame[name] ?? 0) : 0;
    this.length = i + 1;
    if (frame.saturated) this.saturatedCount += 1;
    const e = c.error[i];
    this.errorSum += e;
    if (e > this.errorMax) this.errorMax = e;
    if (c.waypoint[i] > this.maxWaypoint) this.maxWaypoint = c.waypoint[i];
  }

  // MPC's predicted path at frame i, [[x, y], ...] [m], or null (no MPC, a fallback step).
  mpcPath(i) { return this.paths[i] || null; }

  // A view of one column over the first n frames (all by default).
  col(name, n = this.length) { return this.cols[name].subarray(0, n); }

  value(name, i) { return this.cols[name][i]; }

  // The frame at index i as the server sent it (for the CSV export).
  frame(i) {
    const out = {};
    for (const name of COLUMNS) out[name] = this.cols[name][i];
    out.saturated = out.saturated !== 0;
    return out;
  }

  // Index of the last frame with t <= time.
  indexAt(time) {
    const t = this.cols.t;
    let lo = 0;
    let hi = this.length - 1;
    if (hi < 0) return -1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (t[mid] <= time) lo = mid; else hi = mid - 1;
    }
    return lo;
  }
}
