// The sessions overview, fed by the fleet stream: every session with its mode, plant, state,
// time, current error and saturated share; open one, stop one or all, delete one that ended.

export const TERMINAL = new Set(['finished', 'stopped', 'faulted']);

// The figures of a session summary (api/openapi.yaml, SessionSummary) the dashboard uses.
// Fields it does not know (a frame's x_true, say) are ignored.
export function summarize(s) {
  const frame = s.frame;
  return {
    id: String(s.id),
    mode: s.mode,
    state: s.state,
    plant: s.plant,
    robot: s.robot,
    step: s.step,
    t: frame ? frame.t : null,
    error: frame ? frame.error : null,
    x: frame ? frame.x : null,
    y: frame ? frame.y : null,
    theta: frame ? frame.theta : null,
    twinError: frame?.twin_error ?? null,  // with the robot's twin only
    saturated: s.saturated_fraction,
    recent: s.saturated_recent,
    link: s.link,
    stopReason: s.stop_reason,
  };
}

// The same figures from the fleet stream's map view (api/openapi.yaml, FleetMapMessage): one
// array per field, entry i of each is session i. Positions come rounded to 0.1 mm, the time
// to 1 ms, the shares to 1e-4.
export function summarizeColumns(c) {
  const n = c.id.length;
  const out = new Array(n);
  for (let i = 0; i < n; i++) {
    out[i] = {
      id: String(c.id[i]),
      mode: c.mode[i],
      state: c.state[i],
      plant: c.plant[i],
      robot: c.robot[i],
      step: c.step[i],
      t: c.t[i],
      error: c.error[i],
      x: c.x[i],
      y: c.y[i],
      theta: c.theta[i],
      twinError: c.twin_error ? c.twin_error[i] : null,
      saturated: c.saturated_fraction[i],
      recent: c.saturated_recent[i],
      link: c.link[i],
      stopReason: c.stop_reason[i],
    };
  }
  return out;
}

const fmt = (v, digits) => (v === null || v === undefined || !Number.isFinite(v) ? '–' : v.toFixed(digits));

// Writes a cell only when its text changes: 500 rows at 5 Hz are mostly unchanged.
function put(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

// Rows drawn above and below the ones in view, so a scroll shows rows at once.
const OVERSCAN = 8;
export const ROW_PX = 37;  // the height of a row (css: .sessions-table tbody tr)

export class SessionsView {
  // scroller: the element the table scrolls in. Only the rows in view (and a few around) are
  // in the document: 500 sessions at 5 Hz would otherwise cost a layout of 500 rows each time.
  constructor({ body, count, scroller, onOpen, onStop, onDelete }) {
    this.body = body;
    this.count = count;
    this.scroller = scroller;
    this.onOpen = onOpen;
    this.onStop = onStop;
    this.onDelete = onDelete;
    this.sessions = new Map();
    this.rows = new Map();     // id -> the row in the document and what it shows
    this.openId = null;
    this.visible = false;
    this.scrollTop = 0;      // kept by the scroll and resize events: a render reads no layout
    this.viewHeight = 600;
    this.top = document.createElement('tr');
    this.bottom = document.createElement('tr');
    for (const spacer of [this.top, this.bottom]) {
      spacer.className = 'spacer';
      spacer.setAttribute('aria-hidden', 'true');
      spacer.append(document.createElement('td'));
      spacer.firstChild.colSpan = 8;
    }
    scroller.addEventListener('scroll', () => { this.scrollTop = scroller.scrollTop; this.render(); }, { passive: true });
    new ResizeObserver(() => { this.viewHeight = scroller.clientHeight || 600; this.render(); }).observe(scroller);
    body.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-action]');
      if (!button) return;
      const id = button.dataset.id;
      if (button.dataset.action === 'open') this.onOpen(id);
      else if (button.dataset.action === 'stop') this.onStop(id);
      else if (button.dataset.action === 'delete') this.onDelete(id);
    });
  }

  // Replaces the list with summaries (summarize()) of every session.
  setAll(summaries) {
    const sessions = new Map();
    for (const s of summaries) sessions.set(s.id, s);
    this.sessions = sessions;
    this.render();
  }

  // A state event: {id, state, step, stop_reason}.
  state(event) {
    const s = this.sessions.get(String(event.id));
    if (!s) return;
    s.state = event.state;
    s.step = event.step;
    s.stopReason = event.stop_reason;
    if ('robot' in event) s.robot = event.robot;  // bound since its created message
    this.render();
  }

  created(summary) { this.sessions.set(String(summary.id), summarize(summary)); this.render(); }
  deleted(id) { this.sessions.delete(String(id)); this.render(); }

  active() { return [...this.sessions.values()].filter((s) => !TERMINAL.has(s.state)); }

  setOpen(id) { this.openId = id; this.render(); }

  setVisible(visible) { this.visible = visible; if (visible) this.render(); }

  row(s) {
    const tr = document.createElement('tr');
    tr.dataset.id = s.id;
    tr.innerHTML = '<td class="mono"></td><td></td><td></td><td><span class="state"></span></td><td class="num"></td><td class="num"></td><td class="num"></td>'
      + '<td><button type="button" data-action="open">Open</button> '
      + '<button type="button" data-action="stop" class="danger">Stop</button> '
      + '<button type="button" data-action="delete">Delete</button></td>';
    for (const button of tr.querySelectorAll('button')) {
      button.dataset.id = s.id;  // ids are set as data, never parsed as markup
      button.setAttribute('aria-label', `${button.textContent} session ${s.id}`);
    }
    tr.children[0].textContent = s.id;
    // What the row shows, kept beside it: a refresh compares with these and touches the
    // document only where a figure changed, by the data of a text node of its own in each
    // cell (setting textContent replaces the node and relayouts the table: 20-50x slower).
    const cells = tr.children;
    const texts = [cells[1], cells[2], cells[3].firstChild, cells[4], cells[5], cells[6]].map((el) => {
      const node = document.createTextNode('');
      el.append(node);
      return node;
    });
    this.rows.set(s.id, {
      tr,
      texts,
      state: cells[3].firstChild,
      stop: cells[7].children[1],
      remove: cells[7].children[2],
      text: ['', '', '', '', '', ''],
      index: -1,
      ended: null,
      open: false,
    });
    return tr;
  }

  fill(row, s, index) {
    if (row.index !== index) {
      row.index = index;
      row.tr.setAttribute('aria-rowindex', String(index + 2));  // the header is row 1
    }
    const text = [
      s.mode,
      s.robot ? `robot ${s.robot}` : s.plant,
      s.state,
      fmt(s.t, 1),
      fmt(s.error, 3),
      Number.isFinite(s.saturated) && s.step > 0 ? `${(100 * s.saturated).toFixed(1)} %` : '–',
    ];
    for (let i = 0; i < text.length; i++) {
      if (row.text[i] === text[i]) continue;
      row.text[i] = text[i];
      row.texts[i].data = text[i];
      if (i === 2) row.state.className = `state state-${s.state}`;
    }
    const ended = TERMINAL.has(s.state);
    if (row.ended !== ended) {
      row.ended = ended;
      row.stop.disabled = ended;
      row.remove.disabled = !ended;
    }
    const open = s.id === this.openId;
    if (row.open !== open) {
      row.open = open;
      row.tr.classList.toggle('open', open);
    }
  }

  render() {
    put(this.count, String(this.sessions.size));
    if (!this.visible) return;
    const rows = [...this.sessions.values()];
    const table = this.body.parentElement;
    const total = String(rows.length + 1);
    if (table.getAttribute('aria-rowcount') !== total) table.setAttribute('aria-rowcount', total);
    if (!rows.length) {
      if (!this.body.querySelector('tr.empty')) {
        this.body.innerHTML = '<tr class="empty"><td colspan="8" class="muted">no sessions</td></tr>';
        this.rows.clear();
      }
      return;
    }
    // The window of rows in view.
    const first = Math.max(0, Math.floor(this.scrollTop / ROW_PX) - OVERSCAN);
    const last = Math.min(rows.length, first + Math.ceil(this.viewHeight / ROW_PX) + 2 * OVERSCAN);
    // Rows are updated in place so focus stays on a button across the 5 Hz refresh.
    const existing = new Set(this.rows.keys());
    const ordered = [this.top];
    for (let i = first; i < last; i++) {
      const s = rows[i];
      if (!this.rows.has(s.id)) this.row(s);
      existing.delete(s.id);
      const row = this.rows.get(s.id);
      this.fill(row, s, i);
      ordered.push(row.tr);
    }
    ordered.push(this.bottom);
    for (const id of existing) {
      this.rows.get(id).tr.remove();
      this.rows.delete(id);
    }
    this.body.querySelector('tr.empty')?.remove();
    const topPx = `${first * ROW_PX}px`;
    const bottomPx = `${(rows.length - last) * ROW_PX}px`;
    if (this.top.style.height !== topPx) this.top.style.height = topPx;
    if (this.bottom.style.height !== bottomPx) this.bottom.style.height = bottomPx;
    ordered.forEach((tr, i) => { if (this.body.children[i] !== tr) this.body.insertBefore(tr, this.body.children[i] || null); });
  }
}
