// The figures beside the plots: the run's metrics, the current gain, the timeline readout.

const $ = (id) => document.getElementById(id);
export const fmt = (v, digits = 3) => (Number.isFinite(v) ? v.toFixed(digits) : '–');

export function updateReadouts(store, run, form, over) {
  const n = store.length;
  const m = run.metrics;
  $('m-mean').textContent = m?.mean_error !== undefined ? `${fmt(m.mean_error)} m` : n ? `${fmt(store.errorSum / n)} m` : '–';
  $('m-max').textContent = m?.max_error !== undefined ? `${fmt(m.max_error)} m` : n ? `${fmt(store.errorMax)} m` : '–';
  const sat = m?.saturated_fraction ?? (n ? store.saturatedCount / n : NaN);
  $('m-sat').textContent = Number.isFinite(sat) ? `${(100 * sat).toFixed(1)} %` : '–';
  $('m-wp').textContent = waypointText(store, run, m, n);
  $('m-state').textContent = run.state || '–';
  const i = run.cursor ?? n - 1;
  $('m-t').textContent = i >= 0 ? `${store.value('t', i).toFixed(2)} s` : '–';
  if (i >= 0) {
    const c = store.cols;
    $('gain-now').textContent = `K = [${fmt(c.k11[i], 2)} ${fmt(c.k12[i], 2)} ${fmt(c.k13[i], 2)}; `
      + `${fmt(c.k21[i], 2)} ${fmt(c.k22[i], 2)} ${fmt(c.k23[i], 2)}]  ρ = ${fmt(c.spectral_radius[i], 4)}`;
    form.setCurrentWaypoint(store.value('waypoint', i));
  } else {
    $('gain-now').textContent = '';
  }
  const scrub = $('scrub');
  scrub.max = String(Math.max(0, n - 1));
  if (run.cursor === null) scrub.value = scrub.max;
  scrub.disabled = !over || n === 0;
  $('replay-btn').disabled = !over || n === 0;
  $('scrub-out').textContent = i >= 0 ? `t = ${store.value('t', i).toFixed(2)} s` : 't = –';
  scrub.setAttribute('aria-valuetext', i >= 0 ? `${store.value('t', i).toFixed(2)} seconds` : 'no run');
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

