// The sessions overview, fed by the fleet stream: every session with its mode, state, current
// error and saturated share; open one, stop one or all, delete one that has ended.

const TERMINAL = new Set(['finished', 'stopped', 'faulted']);

// Reads a session summary whatever its nesting ({id, state, frame: {...}, metrics: {...}}).
export function summarize(s) {
  const frame = s.frame || s.latest_frame || s.last_frame || {};
  const metrics = s.metrics || {};
  const config = s.config || {};
  return {
    id: String(s.id ?? s.session ?? ''),
    mode: s.mode ?? config.mode ?? '',
    state: s.state ?? '',
    t: s.t ?? frame.t ?? null,
    error: s.error ?? frame.error ?? metrics.final_error ?? null,
    saturated: s.saturated_fraction ?? s.saturated_share ?? metrics.saturated_fraction ?? null,
    rate: s.rate ?? null,
    source: s.plant ?? s.source ?? '',
    robot: s.robot ?? null,
  };
}

const fmt = (v, digits) => (v === null || v === undefined || Number.isNaN(v) ? '–' : Number(v).toFixed(digits));

export class SessionsView {
  // fetchMetrics(id) resolves a finished session's metrics (the summary has no saturated
  // share, the metrics do).
  // liveSaturated(id) gives the share for the session the page streams, or null.
  constructor({ body, count, onOpen, onStop, onDelete, fetchMetrics, liveSaturated }) {
    this.body = body;
    this.onDelete = onDelete;
    this.fetchMetrics = fetchMetrics;
    this.liveSaturated = liveSaturated || (() => null);
    this.metrics = new Map();
    this.count = count;
    this.onOpen = onOpen;
    this.onStop = onStop;
    this.sessions = new Map();
    this.openId = null;
    this.visible = false;
    body.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-action]');
      if (!button) return;
      const id = button.dataset.id;
      if (button.dataset.action === 'open') this.onOpen(id);
      else if (button.dataset.action === 'stop') this.onStop(id);
      else if (button.dataset.action === 'delete') this.onDelete?.(id);
    });
  }

  // Replaces the list (a fleet summary or a REST listing).
  setAll(list) {
    const next = new Map();
    for (const s of list) {
      const v = summarize(s);
      if (v.id) next.set(v.id, v);
    }
    for (const id of this.metrics.keys()) if (!next.has(id)) this.metrics.delete(id);
    this.sessions = next;
    this.render();
  }

  // Applies one change (a state event).
  change(event) {
    const v = summarize(event);
    if (!v.id) return;
    if (event.deleted || event.state === 'deleted' || event.type === 'deleted') this.sessions.delete(v.id);
    else this.sessions.set(v.id, { ...this.sessions.get(v.id), ...Object.fromEntries(Object.entries(v).filter(([, x]) => x !== null && x !== '')) });
    this.render();
  }

  active() { return [...this.sessions.values()].filter((s) => !TERMINAL.has(s.state)); }

  setOpen(id) { this.openId = id; this.render(); }

  setVisible(visible) { this.visible = visible; if (visible) this.render(); }

  // The saturated share: from the summary when it has one, else from the metrics of a
  // session that has ended (fetched once).
  saturated(s) {
    if (s.saturated !== null && s.saturated !== undefined) return s.saturated;
    const live = this.liveSaturated(s.id);
    if (live !== null) return live;
    if (!TERMINAL.has(s.state) || !this.fetchMetrics) return null;
    const known = this.metrics.get(s.id);
    if (known !== undefined) return known?.saturated_fraction ?? null;
    this.metrics.set(s.id, null);
    this.fetchMetrics(s.id).then((m) => { this.metrics.set(s.id, m || null); this.render(); }, () => {});
    return null;
  }

  render() {
    this.count.textContent = String(this.sessions.size);
    if (!this.visible) return;
    const rows = [...this.sessions.values()];
    if (!rows.length) {
      this.body.innerHTML = '<tr><td colspan="8" class="muted">no sessions</td></tr>';
      return;
    }
    // Rows are updated in place so focus stays on a button across the 5 Hz refresh.
    const existing = new Map([...this.body.querySelectorAll('tr[data-id]')].map((tr) => [tr.dataset.id, tr]));
    const ordered = rows.map((s) => {
      let tr = existing.get(s.id);
      if (!tr) {
        tr = document.createElement('tr');
        tr.dataset.id = s.id;
        tr.innerHTML = '<td class="mono"></td><td></td><td></td><td><span class="state"></span></td><td class="num"></td><td class="num"></td><td class="num"></td>'
          + '<td><button type="button" data-action="open">Open</button> '
          + '<button type="button" data-action="stop" class="danger">Stop</button> '
          + '<button type="button" data-action="delete">Delete</button></td>';
        for (const button of tr.querySelectorAll('button')) {
          button.dataset.id = s.id;  // ids are set as data, never parsed as markup
          button.setAttribute('aria-label', `${button.textContent} session ${s.id}`);
        }
      }
      existing.delete(s.id);
      const cells = tr.children;
      cells[0].textContent = s.id;
      cells[1].textContent = s.mode;
      cells[2].textContent = s.robot ? `robot ${s.robot}` : s.source;
      const state = cells[3].firstChild;
      state.textContent = s.state;
      state.className = `state state-${s.state}`;
      cells[4].textContent = fmt(s.t, 1);
      cells[5].textContent = fmt(s.error, 3);
      const saturated = this.saturated(s);
      cells[6].textContent = saturated === null ? '–' : `${(100 * saturated).toFixed(1)} %`;
      tr.querySelector('[data-action=stop]').disabled = TERMINAL.has(s.state);
      tr.querySelector('[data-action=delete]').disabled = !TERMINAL.has(s.state);
      tr.classList.toggle('open', s.id === this.openId);
      return tr;
    });
    for (const tr of existing.values()) tr.remove();
    const placeholder = this.body.querySelector('tr:not([data-id])');
    placeholder?.remove();
    ordered.forEach((tr, i) => { if (this.body.children[i] !== tr) this.body.insertBefore(tr, this.body.children[i] || null); });
  }
}
