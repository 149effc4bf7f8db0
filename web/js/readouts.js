// The figures beside the plots: the run's metrics, the values of every plot at the timeline's
// cursor (the plots' text alternatives), the A/B table, and the timeline readout.

const $ = (id) => document.getElementById(id);
// Elements are looked up once and written only when their text changes: the readouts are
// refreshed every animation frame, and most of them stay the same.
const cache = new Map();
function show(id, text) {
  let entry = cache.get(id);
  if (!entry || !entry.el.isConnected) {
    entry = { el: $(id), text: null };
    cache.set(id, entry);
  }
  if (entry.text !== text) {
    entry.el.textContent = text;
    entry.text = text;
  }
}
function attr(el, name, value) {
  if (el.getAttribute(name) !== value) el.setAttribute(name, value);
}
export const fmt = (v, digits = 3) => (Number.isFinite(v) ? v.toFixed(digits) : '–');

// What each input view plots, for its readout: [column, label, unit, digits].
const INPUTS = {
  unicycle: [['v', 'V', 'm/s', 3], ['omega', 'ω', 'rad/s', 3]],
  wheels: [['omega_left', 'ω_L', 'rad/s', 2], ['omega_right', 'ω_R', 'rad/s', 2]],
  commands: [['cmd_left', 'cmd_L', 'counts', 0], ['cmd_right', 'cmd_R', 'counts', 0]],
};

// The metrics the A/B table compares: [key, label, unit, digits, scale].
export const AB_ROWS = [
  ['mean_error', 'mean error', 'm', 4, 1],
  ['mean_error_after_2s', 'after 2 s', 'm', 4, 1],
  ['max_error', 'max error', 'm', 4, 1],
  ['final_error', 'final error', 'm', 4, 1],
  ['saturated_fraction', 'saturated', '%', 1, 100],
  ['time_to_finish', 'finished at', 's', 2, 1],
];

// The metrics of the run shown: the server's once it has them, else worked out from the
// frames the page holds.
export function liveMetrics(store, m) {
  const n = store.length;
  return {
    mean_error: m?.mean_error ?? (n ? store.errorSum / n : NaN),
    max_error: m?.max_error ?? (n ? store.errorMax : NaN),
    mean_error_after_2s: m?.mean_error_after_2s ?? NaN,
    final_error: m?.final_error ?? (n ? store.value('error', n - 1) : NaN),
    saturated_fraction: m?.saturated_fraction ?? (n ? store.saturatedCount / n : NaN),
    time_to_finish: m?.time_to_finish ?? NaN,
  };
}

// ctx: {store, run, form, over, inputView, overlay: {store, offset, metrics} | null}
export function updateReadouts({ store, run, form, over, inputView, overlay }) {
  const n = store.length;
  const m = run.metrics;
  show('m-mean', m?.mean_error !== undefined ? `${fmt(m.mean_error)} m` : n ? `${fmt(store.errorSum / n)} m` : '–');
  show('m-max', m?.max_error !== undefined ? `${fmt(m.max_error)} m` : n ? `${fmt(store.errorMax)} m` : '–');
  const sat = m?.saturated_fraction ?? (n ? store.saturatedCount / n : NaN);
  show('m-sat', Number.isFinite(sat) ? `${(100 * sat).toFixed(1)} %` : '–');
  show('m-wp', waypointText(store, run, m, n));
  show('m-state', run.state || '–');
  const i = run.cursor ?? n - 1;
  const tNow = i >= 0 ? store.value('t', i) : NaN;
  const t = i >= 0 ? tNow.toFixed(2) : null;
  show('m-t', t !== null ? `${t} s` : '–');
  // Run B at the same instant, shifted by its offset.
  const b = overlay && overlay.store.length ? overlay.store : null;
  const j = b && i >= 0 ? bIndex(b, tNow - overlay.offset) : -1;
  if (i >= 0) {
    const c = store.cols;
    show('gain-now', `K = [${fmt(c.k11[i], 2)} ${fmt(c.k12[i], 2)} ${fmt(c.k13[i], 2)}; `
      + `${fmt(c.k21[i], 2)} ${fmt(c.k22[i], 2)} ${fmt(c.k23[i], 2)}]  ρ = ${fmt(c.spectral_radius[i], 4)}`);
    form.setCurrentWaypoint(store.value('waypoint', i));
    const stepText = `step ${c.step[i]}, t = ${t} s`;
    const withB = (col, digits, unit) => `${fmt(c[col][i], digits)}${unit}${j >= 0 ? ` (B ${fmt(b.cols[col][j], digits)}${unit})` : ''}`;
    show('ro-error', `${stepText}: error ${withB('error', 4, ' m')}`);
    show('ro-input', `${stepText}: ${INPUTS[inputView].map(([col, label, unit, d]) => `${label} ${withB(col, d, ` ${unit}`)}`).join(', ')}`);
    show('ro-gain', `${stepText}: k11 ${fmt(c.k11[i], 3)}, k12 ${fmt(c.k12[i], 3)}, k13 ${fmt(c.k13[i], 3)}, `
      + `k21 ${fmt(c.k21[i], 3)}, k22 ${fmt(c.k22[i], 3)}, k23 ${fmt(c.k23[i], 3)}, ρ ${fmt(c.spectral_radius[i], 4)}${j >= 0 ? ` (B ρ ${fmt(b.cols.spectral_radius[j], 4)})` : ''}`);
    const pose = (cols, k, dx = 'x', dy = 'y', dth = 'theta') => `(${fmt(cols[dx][k], 3)} m, ${fmt(cols[dy][k], 3)} m, ${fmt(cols[dth][k], 3)} rad)`;
    show('field-readout', `${stepText}: robot ${pose(c, i)}, desired ${pose(c, i, 'x_ref', 'y_ref', 'theta_ref')}`
      + `${j >= 0 ? `; B robot ${pose(b.cols, j)} at t = ${fmt(b.cols.t[j], 2)} s` : ''}`);
  } else {
    show('gain-now', '');
    for (const id of ['ro-error', 'ro-input', 'ro-gain']) show(id, 'no run');
    show('field-readout', b ? `no run A; B has ${b.length} steps` : 'no run: the plot shows the form\'s start pose and reference');
  }
  if (overlay) updateAbTable(liveMetrics(store, m), overlay.metrics);
  const scrub = $('scrub');
  const max = String(Math.max(0, n - 1));
  if (scrub.max !== max) scrub.max = max;
  // The slider shows the cursor (a replay, a click on a plot), or the end.
  const at = run.cursor === null ? max : String(run.cursor);
  if (scrub.value !== at) scrub.value = at;
  const disabled = !over || n === 0;
  if (scrub.disabled !== disabled) scrub.disabled = disabled;
  const replay = $('replay-btn');
  if (replay.disabled !== disabled) replay.disabled = disabled;
  show('scrub-out', t !== null ? `t = ${t} s` : 't = –');
  attr(scrub, 'aria-valuetext', t !== null ? `step ${store.value('step', i)}, ${t} seconds` : 'no run');
}

// The index of the last frame of B at or before time t, or -1 outside B.
function bIndex(b, t) {
  if (t < b.value('t', 0) - 1e-9 || t > b.value('t', b.length - 1) + 1e-9) return -1;
  return b.indexAt(t + 1e-9);
}

// The A/B table: each metric for A, for B and B - A.
function updateAbTable(a, b) {
  for (const [key, , unit, digits, scale] of AB_ROWS) {
    const va = Number(a[key]) * scale;
    const vb = b && b[key] !== null && b[key] !== undefined ? Number(b[key]) * scale : NaN;
    const u = unit === '%' ? ' %' : ` ${unit}`;
    show(`ab-a-${key}`, Number.isFinite(va) ? `${va.toFixed(digits)}${u}` : '–');
    show(`ab-b-${key}`, Number.isFinite(vb) ? `${vb.toFixed(digits)}${u}` : '–');
    const d = vb - va;
    show(`ab-d-${key}`, Number.isFinite(d) ? `${d > 0 ? '+' : ''}${d.toFixed(digits)}${u}` : '–');
  }
}

function waypointText(store, run, m, n) {
  const mode = run.config?.mode;
  if (m && m.waypoint_count) return `${m.waypoints_reached} / ${m.waypoint_count}`;
  if (mode === 'path' && n) {
    const total = run.config.path?.waypoints?.length ?? 0;
    const done = run.state === 'finished' ? total : Math.max(0, store.value('waypoint', n - 1));
    return `${done} / ${total}`;
  }
  return '–';
}
