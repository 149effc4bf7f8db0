// The figures beside the plots: the run's metrics, the current gain, the timeline readout.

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

export function updateReadouts(store, run, form, over) {
  const n = store.length;
  const m = run.metrics;
  show('m-mean', m?.mean_error !== undefined ? `${fmt(m.mean_error)} m` : n ? `${fmt(store.errorSum / n)} m` : '–');
  show('m-max', m?.max_error !== undefined ? `${fmt(m.max_error)} m` : n ? `${fmt(store.errorMax)} m` : '–');
  const sat = m?.saturated_fraction ?? (n ? store.saturatedCount / n : NaN);
  show('m-sat', Number.isFinite(sat) ? `${(100 * sat).toFixed(1)} %` : '–');
  show('m-wp', waypointText(store, run, m, n));
  show('m-state', run.state || '–');
  const i = run.cursor ?? n - 1;
  const t = i >= 0 ? store.value('t', i).toFixed(2) : null;
  show('m-t', t !== null ? `${t} s` : '–');
  if (i >= 0) {
    const c = store.cols;
    show('gain-now', `K = [${fmt(c.k11[i], 2)} ${fmt(c.k12[i], 2)} ${fmt(c.k13[i], 2)}; `
      + `${fmt(c.k21[i], 2)} ${fmt(c.k22[i], 2)} ${fmt(c.k23[i], 2)}]  ρ = ${fmt(c.spectral_radius[i], 4)}`);
    form.setCurrentWaypoint(store.value('waypoint', i));
  } else {
    show('gain-now', '');
  }
  const scrub = $('scrub');
  const max = String(Math.max(0, n - 1));
  if (scrub.max !== max) scrub.max = max;
  if (run.cursor === null && scrub.value !== max) scrub.value = max;
  const disabled = !over || n === 0;
  if (scrub.disabled !== disabled) scrub.disabled = disabled;
  const replay = $('replay-btn');
  if (replay.disabled !== disabled) replay.disabled = disabled;
  show('scrub-out', t !== null ? `t = ${t} s` : 't = –');
  attr(scrub, 'aria-valuetext', t !== null ? `${t} seconds` : 'no run');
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

