// The robots view: every robot the bridge knows, with its link figures, calibration and
// driver, refreshed once a second while the view is shown; calibration jobs with their
// progress (the fleet stream's `calibration` events, else polling the job), abort, and the
// result or the reason it failed; identification jobs the same way, with the fitted numbers,
// the sufficiency messages and the measured wheel speeds against the fitted model's.

import { ApiError } from './api.js';

const REFRESH_MS = 1000;
const POLL_MS = 500;          // a job's progress when the stream has said nothing for a while
const STREAM_GRACE_MS = 1200;
const ACTIVE = new Set(['starting', 'running', 'saving']);
const COLUMNS = 12;
const IDENT_ACTIVE = new Set(['starting', 'running', 'fitting', 'saving']);
const SVG = 'http://www.w3.org/2000/svg';

// The fitted numbers of an identification, one line each.
export function identificationLines(result) {
  if (!result) return [];
  const lines = [];
  for (const side of ['left', 'right']) {
    const w = result.wheels?.[side];
    if (!w) continue;
    const dir = (d) => `L ${fmt(d?.deadband, 1)} · slope ${fmt(d?.slope, 2)}`;
    lines.push(`${side}: time constant ${fmt(w.time_constant, 3)} s; forward ${dir(w.forward)}; reverse ${dir(w.reverse)}`);
  }
  lines.push(`dead time ${fmt(1000 * Number(result.latency), 1)} ms; fit R² ${fmt(result.fit?.r2, 4)}, RMSE ${fmt(result.fit?.rmse, 3)} rad/s`);
  return lines;
}

// The measured wheel speeds (solid) against the fitted model's (dashed), both wheels.
function seriesPlot(series, id) {
  const svg = document.createElementNS(SVG, 'svg');
  const width = 600;
  const height = 160;
  svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
  svg.setAttribute('class', 'ident-plot');
  svg.setAttribute('role', 'img');
  svg.setAttribute('aria-label', `Measured and fitted wheel speeds of ${id}`);
  const t = series?.t || [];
  const all = ['measured', 'simulated'].flatMap((k) => ['left', 'right'].flatMap((w) => series?.[k]?.[w] || []))
    .filter((v) => Number.isFinite(v));
  if (t.length < 2 || !all.length) return svg;
  const t0 = t[0];
  const t1 = t[t.length - 1];
  const peak = Math.max(1e-9, ...all.map(Math.abs));
  const x = (v) => (6 + (width - 12) * (v - t0) / Math.max(1e-9, t1 - t0)).toFixed(1);
  const y = (v) => (height / 2 - (height / 2 - 6) * v / peak).toFixed(1);
  const line = (values, colour, dashed, title) => {
    let d = '';
    values.forEach((v, i) => { if (Number.isFinite(v)) d += `${d && Number.isFinite(values[i - 1]) ? 'L' : 'M'}${x(t[i])},${y(v)}`; });
    const path = document.createElementNS(SVG, 'path');
    path.setAttribute('d', d);
    path.setAttribute('fill', 'none');
    path.setAttribute('stroke', colour);
    path.setAttribute('stroke-width', '1.2');
    if (dashed) path.setAttribute('stroke-dasharray', '4 3');
    const name = document.createElementNS(SVG, 'title');
    name.textContent = title;
    path.append(name);
    svg.append(path);
  };
  line(series.measured.left, '#1f77b4', false, 'left wheel, measured [rad/s]');
  line(series.simulated.left, '#0b3c61', true, 'left wheel, fitted model [rad/s]');
  line(series.measured.right, '#d62728', false, 'right wheel, measured [rad/s]');
  line(series.simulated.right, '#6b1010', true, 'right wheel, fitted model [rad/s]');
  return svg;
}

const fmt = (v, digits) => (v === null || v === undefined || !Number.isFinite(Number(v)) ? '–' : Number(v).toFixed(digits));

// "2 s ago", "3 min ago", "5.2 h ago", "4 d ago".
export function ago(ms) {
  if (!Number.isFinite(ms)) return '–';
  const s = Math.max(0, ms / 1000);
  if (s < 59.5) return `${Math.round(s)} s ago`;
  if (s < 3570) return `${Math.round(s / 60)} min ago`;
  if (s < 2 * 86400) return `${(s / 3600).toFixed(s < 36000 ? 1 : 0)} h ago`;
  return `${Math.round(s / 86400)} d ago`;
}

const WHEELS = [['left', 'left'], ['right', 'right']];
const DIRECTIONS = [['forward', 'forward'], ['reverse', 'reverse']];

function motorText(m) { return m ? `${fmt(m.deadband, 0)} · ${fmt(m.slope, 2)}` : '–'; }
function motorTitle(wheel, dir, m) {
  if (!m) return `${wheel} ${dir}: not measured`;
  return `${wheel} wheel ${dir}: L ${fmt(m.deadband, 0)} counts, slope ${fmt(m.slope, 3)} counts·s/rad, `
    + `ω_255 ${fmt(m.omega_255, 2)} rad/s, residual ${fmt(m.residual, 3)} rad/s, ${m.samples ?? '–'} samples`;
}

// One line per wheel: "left: forward L 62, slope 14.58, ω_255 11.17 rad/s; reverse ...".
export function calibrationLines(cal) {
  if (!cal) return [];
  return WHEELS.map(([key, name]) => `${name}: ${DIRECTIONS.map(([d, dn]) => {
    const m = cal[key]?.[d];
    return m ? `${dn} L ${fmt(m.deadband, 0)}, slope ${fmt(m.slope, 2)}, ω_255 ${fmt(m.omega_255, 2)} rad/s` : `${dn} –`;
  }).join('; ')}`);
}

// A calibration as a small table: wheels by direction, "L · slope" per cell.
function calibrationTable(cal, robotId) {
  const table = document.createElement('table');
  table.className = 'cal';
  const caption = document.createElement('caption');
  caption.className = 'sr-only';
  caption.textContent = `Calibration of ${robotId}: L [counts] · slope [counts·s/rad]`;
  const head = document.createElement('tr');
  for (const text of ['', 'fwd', 'rev']) {
    const th = document.createElement('th');
    th.scope = 'col';
    th.textContent = text;
    head.append(th);
  }
  table.append(caption, head);
  for (const [key, name] of WHEELS) {
    const tr = document.createElement('tr');
    const th = document.createElement('th');
    th.scope = 'row';
    th.textContent = name;
    tr.append(th);
    for (const [d, dn] of DIRECTIONS) {
      const td = document.createElement('td');
      const m = cal[key]?.[d];
      td.textContent = motorText(m);
      td.title = motorTitle(name, dn, m);
      tr.append(td);
    }
    table.append(tr);
  }
  return table;
}

// Whether job `a` (a stream event or a reply) is news over the job `b` already held.
function newer(a, b) {
  if (!b || b.state === 'starting') return true;
  if (a.started !== b.started) return (a.started ?? 0) > (b.started ?? 0);
  if (!ACTIVE.has(b.state) && ACTIVE.has(a.state)) return false;
  return (a.measurements ?? 0) >= (b.measurements ?? 0);
}

export class RobotsView {
  // box: where the table goes; options: {settle_time, measure_time, fit_points} inputs (empty
  // means the server's default); onOpenSession(id); onList(robots) after every listing;
  // onTune(id) opens the Tune panel for the robot's identified plant.
  constructor(api, { box, options = {}, onOpenSession, onList, onTune }) {
    this.api = api;
    this.box = box;
    this.options = options;
    this.onOpenSession = onOpenSession;
    this.onList = onList;
    this.onTune = onTune;
    this.robots = new Map();
    this.jobs = new Map();     // robot id -> {job, heard (ms, last stream event), error}
    this.idents = new Map();   // robot id -> {job, error}: identification jobs
    this.identTimer = 0;
    this.identified = new Map();  // robot id -> whether it has an identification in use
    this.estop = false;
    this.visible = false;
    this.offset = 0;           // the server's clock minus ours [ms], from a calibration's age
    this.status = 'loading';   // 'loading' | 'ok' | 'absent' | an error message
    this.timer = 0;
    this.pollTimer = 0;
    this.inflight = null;
    this.asked = 0;            // listings asked so far; a listing is known by its number
    this.askAgain = false;     // an event came while a listing was in flight
    this.linkEvents = new Map();  // robot id -> {connected, after}: a link event heard after listing `after` was asked
    this.polling = new Set();
    this.table = null;
    box.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-action]');
      if (!button || button.disabled) return;
      const { id, action } = button.dataset;
      if (action === 'calibrate') this.calibrate(id);
      else if (action === 'abort') this.abort(id);
      else if (action === 'dismiss') { this.jobs.delete(id); this.render(); }
      else if (action === 'identify') this.identify(id);
      else if (action === 'abort-ident') this.abortIdentification(id);
      else if (action === 'dismiss-ident') { this.idents.delete(id); this.render(); }
      else if (action === 'tune') this.onTune?.(id);
      else if (action === 'open') this.onOpenSession?.(button.dataset.session);
    });
    for (const input of Object.values(options)) {
      input.addEventListener('input', () => input.removeAttribute('aria-invalid'));
    }
  }

  // The robots that can drive a session now.
  available() {
    return [...this.robots.values()].filter((r) => r.connected && !r.driver);
  }

  setVisible(visible) {
    this.visible = visible;
    clearInterval(this.timer);
    this.timer = 0;
    if (!visible) return;
    this.render();
    this.refresh();
    this.timer = setInterval(() => { if (!document.hidden) this.refresh(); }, REFRESH_MS);
  }

  setEstop(engaged) {
    if (engaged === this.estop) return;
    this.estop = engaged;
    this.render();
    if (engaged) this.refresh();  // calibrations end with it
  }

  // GET /api/v1/robots; one request at a time. With `fresh`, a listing asked before now does
  // not do: one more is asked when the one in flight is back (once, however many ask).
  refresh({ fresh = false } = {}) {
    if (this.inflight) {
      if (fresh) this.askAgain = true;
      return this.inflight;
    }
    const number = ++this.asked;
    this.inflight = this.api.robots()
      .then((body) => this.setAll(body.robots, number), (error) => {
        this.status = error instanceof ApiError && error.status === 404
          ? 'absent' : `Robots unavailable: ${error.message}`;
        this.render();
      })
      .finally(() => {
        this.inflight = null;
        if (this.askAgain) { this.askAgain = false; this.refresh(); }
      });
    return this.inflight;
  }

  // number: which listing this is; a link event heard after it was asked wins over it.
  setAll(list, number = this.asked) {
    for (const r of list) {
      const heard = this.linkEvents.get(String(r.id));
      if (!heard) continue;
      if (heard.after >= number) r.connected = heard.connected;
      else this.linkEvents.delete(String(r.id));
    }
    this.status = 'ok';
    this.robots = new Map(list.map((r) => [String(r.id), r]));
    const now = Date.now();
    for (const r of list) {
      const c = r.calibration;
      if (c && Number.isFinite(c.created) && Number.isFinite(c.age_s)) this.offset = c.created + 1000 * c.age_s - now;
      // A job started elsewhere (another page, a script): follow it too.
      if (r.driver === 'calibration' && !ACTIVE.has(this.jobs.get(String(r.id))?.job?.state)) this.pollJob(String(r.id));
      if (r.driver === 'identification' && !IDENT_ACTIVE.has(this.idents.get(String(r.id))?.job?.state)) this.pollIdentification(String(r.id));
      if (!this.identified.has(String(r.id))) this.checkIdentification(String(r.id));
    }
    this.onList?.(list);
    this.render();
  }

  // A fleet stream event: robot_connected, robot_disconnected (with `robot`), calibration
  // (with `robot` and `job`).
  event(msg) {
    const id = String(msg.robot ?? '');
    if (msg.event === 'calibration' && msg.job && id) {
      this.setJob(id, msg.job, true);
    } else if (msg.event === 'identification' && msg.job && id) {
      // The stream's status has no result or series: the job's GET has them once it ends.
      const held = this.idents.get(id)?.job;
      if (!IDENT_ACTIVE.has(msg.job.state)) this.pollIdentification(id);
      else if (!held || (Number(msg.job.progress) || 0) >= (Number(held.progress) || 0)) this.setIdentification(id, msg.job);
    } else if (msg.event === 'robot_connected' || msg.event === 'robot_disconnected') {
      const connected = msg.event === 'robot_connected';
      this.linkEvents.set(id, { connected, after: this.asked });
      const r = this.robots.get(id);
      if (r) { r.connected = connected; this.render(); }
      this.refresh({ fresh: true });
    }
  }

  setJob(id, job, fromStream) {
    const held = this.jobs.get(id);
    if (fromStream && held) held.heard = Date.now();
    if (held?.job && !newer(job, held.job)) return;
    const wasActive = ACTIVE.has(held?.job?.state);
    this.jobs.set(id, { job, heard: fromStream ? Date.now() : held?.heard ?? 0, error: '' });
    // The result is stored before the job says done: the listing has the new figures.
    if (wasActive && !ACTIVE.has(job.state)) this.refresh();
    this.schedulePoll();
    this.render();
  }

  // Options from the form: only the fields given.
  readOptions() {
    const out = {};
    for (const [name, input] of Object.entries(this.options)) {
      input.removeAttribute('aria-invalid');
      if (input.value.trim() !== '') out[name] = Number(input.value);
    }
    return out;
  }

  async calibrate(id) {
    const options = this.readOptions();
    this.jobs.set(id, { job: { state: 'starting', progress: 0, phase: 'starting' }, heard: Date.now(), error: '' });
    this.render();
    try {
      const job = await this.api.calibrate(id, options);
      this.setJob(id, job, false);
      this.refresh();
    } catch (error) {
      // 409 (not connected, driven, the software stop) or 422 (an option out of range).
      const detail = error instanceof ApiError ? (error.detail || error.title || error.message) : error.message;
      this.jobs.set(id, { job: null, heard: 0, error: `Calibration refused${error.status ? ` (${error.status})` : ''}: ${detail}` });
      for (const p of error.problems || []) {
        const input = this.options[p.pointer.replace(/^\//, '')];
        if (input) input.setAttribute('aria-invalid', 'true');
      }
      this.render();
    }
  }

  async abort(id) {
    try {
      this.setJob(id, await this.api.abortCalibration(id), false);
    } catch (error) {
      const held = this.jobs.get(id);
      if (held) { held.error = `Abort failed: ${error.message}`; this.render(); }
    }
    this.refresh();
  }

  // ------------------------------------------------------------ identification
  async identify(id) {
    this.idents.set(id, { job: { state: 'starting', progress: 0 }, error: '' });
    this.render();
    try {
      this.setIdentification(id, await this.api.post(`/api/v1/robots/${encodeURIComponent(id)}/identification`, {}));
      this.refresh();
    } catch (error) {
      const detail = error instanceof ApiError ? (error.detail || error.title || error.message) : error.message;
      this.idents.set(id, { job: null, error: `Identification refused${error.status ? ` (${error.status})` : ''}: ${detail}` });
      this.render();
    }
  }

  async abortIdentification(id) {
    try {
      this.setIdentification(id, await this.api.request('DELETE', `/api/v1/robots/${encodeURIComponent(id)}/identification/job`));
    } catch (error) {
      const held = this.idents.get(id);
      if (held) { held.error = `Abort failed: ${error.message}`; this.render(); }
    }
    this.refresh();
  }

  setIdentification(id, job) {
    const wasActive = IDENT_ACTIVE.has(this.idents.get(id)?.job?.state);
    this.idents.set(id, { job, error: '' });
    if (job.state === 'done') this.identified.set(id, true);
    if (wasActive && !IDENT_ACTIVE.has(job.state)) this.refresh();
    if (IDENT_ACTIVE.has(job.state) && !this.identTimer) {
      this.identTimer = setInterval(() => {
        const active = [...this.idents].filter(([, j]) => IDENT_ACTIVE.has(j.job?.state) && j.job.state !== 'starting');
        for (const [robot] of active) this.pollIdentification(robot);
        if (!active.length) { clearInterval(this.identTimer); this.identTimer = 0; }
      }, POLL_MS);
    }
    this.render();
  }

  pollIdentification(id) {
    const key = `ident:${id}`;
    if (this.polling.has(key)) return;
    this.polling.add(key);
    this.api.get(`/api/v1/robots/${encodeURIComponent(id)}/identification/job`)
      .then((job) => this.setIdentification(id, job), () => {})
      .finally(() => this.polling.delete(key));
  }

  // Whether the robot has an identification in use (GET .../identification, 404 while none):
  // asked once per robot (undefined while asked); a job done here or elsewhere (the stream)
  // tells of a new one.
  checkIdentification(id) {
    this.identified.set(id, undefined);
    this.api.get(`/api/v1/robots/${encodeURIComponent(id)}/identification`)
      .then(() => this.identified.set(id, true), (error) => {
        if (error instanceof ApiError && error.status === 404) this.identified.set(id, this.identified.get(id) || false);
        else this.identified.delete(id);  // asked again with the next listing
      })
      .finally(() => this.render());
  }

  identRow(id) {
    return jobRowFor(id, { kind: 'ident', noun: 'identification', abort: 'abort-ident', dismiss: 'dismiss-ident', extra: [document.createElement('div')] });
  }

  fillIdent(tr, id, { job, error }) {
    const plot = tr.firstChild.children[6];
    const active = IDENT_ACTIVE.has(job?.state);
    const lines = [];
    if (error) lines.push(error);
    else if (job?.state === 'failed') lines.push(`Failed: ${job.reason || 'no reason given'}. The previous identification stays in use.`);
    else if (job?.state === 'done') lines.push(`Identification ${job.identification_id ?? ''} stored and in use ("plant": {"robot": "${id}"}):`);
    if (!active && job?.result) lines.push(...identificationLines(job.result));
    for (const message of job?.messages || []) lines.push(`• ${message}`);
    fillJobRow(tr, { job, error, active, lines, abortShown: active && job?.state === 'running',
      status: active ? `${progressShare(job)}, ${job.state}${job.commands ? `, ${job.commands} commands` : ''}`
        : `${job?.state ?? ''}${durationText(job)}` });
    const key = job?.series ? `${job.identification_id ?? ''}:${job.finished ?? ''}` : '';
    if (plot.dataset.key !== key) {
      plot.dataset.key = key;
      plot.replaceChildren(...(job?.series ? [seriesPlot(job.series, id)] : []));
    }
  }

  // Polls the jobs the stream has not spoken of for a while, about twice a second.
  schedulePoll() {
    const active = [...this.jobs.values()].some((j) => ACTIVE.has(j.job?.state));
    if (active && !this.pollTimer) {
      this.pollTimer = setInterval(() => {
        const now = Date.now();
        for (const [id, j] of this.jobs) {
          if (ACTIVE.has(j.job?.state) && j.job.state !== 'starting' && now - j.heard > STREAM_GRACE_MS) this.pollJob(id);
        }
        if (![...this.jobs.values()].some((j) => ACTIVE.has(j.job?.state))) {
          clearInterval(this.pollTimer);
          this.pollTimer = 0;
        }
      }, POLL_MS);
    }
  }

  pollJob(id) {
    if (this.polling.has(id)) return;
    this.polling.add(id);
    this.api.calibrationJob(id)
      .then((job) => this.setJob(id, job, false), () => {})
      .finally(() => this.polling.delete(id));
  }

  // ------------------------------------------------------------ rendering
  render() {
    if (!this.visible) return;
    if (this.status !== 'ok') {
      this.table = null;
      this.box.textContent = this.status === 'loading' ? 'Checking for a robot bridge…'
        : this.status === 'absent' ? 'This server has no robot bridge.' : this.status;
      return;
    }
    if (!this.robots.size) {
      this.table = null;
      this.box.textContent = 'No robot has connected to this server.';
      return;
    }
    if (!this.table || !this.box.contains(this.table)) this.box.replaceChildren(this.buildTable());
    const tbody = this.table.tBodies[0];
    // Rows are updated in place so that focus stays on a button across refreshes.
    const existing = new Map([...tbody.querySelectorAll('tr[data-id]')].map((tr) => [`${tr.dataset.kind}:${tr.dataset.id}`, tr]));
    const ordered = [];
    for (const r of [...this.robots.values()].sort((a, b) => String(a.id).localeCompare(String(b.id), undefined, { numeric: true }))) {
      const id = String(r.id);
      let row = existing.get(`robot:${id}`) || this.robotRow(id);
      existing.delete(`robot:${id}`);
      this.fillRobot(row, r);
      ordered.push(row);
      const job = this.jobs.get(id);
      if (job) {
        row = existing.get(`job:${id}`) || this.jobRow(id);
        existing.delete(`job:${id}`);
        this.fillJob(row, id, job);
        ordered.push(row);
      }
      const ident = this.idents.get(id);
      if (ident) {
        row = existing.get(`ident:${id}`) || this.identRow(id);
        existing.delete(`ident:${id}`);
        this.fillIdent(row, id, ident);
        ordered.push(row);
      }
    }
    for (const tr of existing.values()) tr.remove();
    ordered.forEach((tr, i) => { if (tbody.children[i] !== tr) tbody.insertBefore(tr, tbody.children[i] || null); });
  }

  buildTable() {
    const table = document.createElement('table');
    table.className = 'sessions-table robots-table';
    const caption = document.createElement('caption');
    caption.className = 'sr-only';
    caption.textContent = 'Every robot the bridge knows';
    const thead = document.createElement('thead');
    const tr = document.createElement('tr');
    const heads = [
      ['robot'], ['link'], ['transport, peer'], ['last seen'],
      ['lines/s', 'num', 'Lines received per second'], ['malformed', 'num', 'Malformed, overlong or binary lines dropped'],
      ['latency [ms]', 'num', 'Command latency, CMD sent to ENC applied: mean / max'],
      ['calibration', '', 'Per wheel and direction: L, the largest command that stalls [counts] · slope [counts·s/rad]'],
      ['calibrated'], ['session'], ['driver'], ['', '', '', 'Actions'],
    ];
    for (const [text, cls, title, sr] of heads) {
      const th = document.createElement('th');
      th.scope = 'col';
      if (cls) th.className = cls;
      if (title) th.title = title;
      if (sr) {
        const span = document.createElement('span');
        span.className = 'sr-only';
        span.textContent = sr;
        th.append(span);
      } else {
        th.textContent = text;
      }
      tr.append(th);
    }
    thead.append(tr);
    table.append(caption, thead, document.createElement('tbody'));
    this.table = table;
    return table;
  }

  robotRow(id) {
    const tr = document.createElement('tr');
    tr.dataset.id = id;
    tr.dataset.kind = 'robot';
    const classes = ['mono', '', 'mono', '', 'num', 'num', 'num', '', '', '', '', ''];
    for (const cls of classes) {
      const td = document.createElement('td');
      if (cls) td.className = cls;
      tr.append(td);
    }
    const state = document.createElement('span');
    state.className = 'state';
    tr.children[1].append(state);
    const calibrate = actionButton(id, 'calibrate', 'Calibrate', `Calibrate ${id}`);
    const identify = actionButton(id, 'identify', 'Identify', `Identify ${id}`);
    const tune = actionButton(id, 'tune', 'Tune for this robot', `Tune for this robot: ${id}`);
    tr.children[11].append(calibrate, ' ', identify, ' ', tune);
    return tr;
  }

  fillRobot(tr, r) {
    const id = String(r.id);
    const cells = tr.children;
    const now = Date.now() + this.offset;
    const link = r.link || {};
    cells[0].textContent = id;
    const state = cells[1].firstChild;
    state.textContent = r.connected ? 'connected' : 'disconnected';
    state.className = `state ${r.connected ? 'state-connected' : 'state-disconnected'}`;
    cells[2].textContent = [r.transport, r.peer].filter(Boolean).join(' ') || '–';
    cells[3].textContent = Number.isFinite(r.last_seen) ? ago(now - r.last_seen) : '–';
    cells[3].title = Number.isFinite(r.last_seen) ? new Date(r.last_seen - this.offset).toLocaleString() : '';
    cells[4].textContent = fmt(link.line_rate, 1);
    cells[5].textContent = fmt(link.malformed, 0);
    cells[6].textContent = `${fmt(link.command_latency_ms, 1)} / ${fmt(link.max_command_latency_ms, 1)}`;
    const cal = r.calibration;
    const calKey = cal ? `${cal.id ?? ''}:${cal.created ?? ''}` : 'none';
    if (cells[7].dataset.cal !== calKey) {
      cells[7].dataset.cal = calKey;
      if (cal) cells[7].replaceChildren(calibrationTable(cal, id));
      else cells[7].textContent = 'none';
    }
    cells[8].textContent = cal && Number.isFinite(cal.created) ? ago(now - cal.created) : '–';
    cells[8].title = cal && Number.isFinite(cal.created) ? `calibration ${cal.id ?? ''} of ${new Date(cal.created - this.offset).toLocaleString()}` : '';
    const session = r.session ? String(r.session) : '';
    if (cells[9].dataset.session !== session) {
      cells[9].dataset.session = session;
      if (session) {
        const open = document.createElement('button');
        open.type = 'button';
        open.className = 'link-button mono';
        open.dataset.action = 'open';
        open.dataset.session = session;
        open.textContent = session;
        open.title = 'Open the session in the Simulation view';
        open.setAttribute('aria-label', `Open session ${session}, driving ${id}`);
        cells[9].replaceChildren(open);
      } else {
        cells[9].textContent = '–';
      }
    }
    cells[10].textContent = r.driver ?? '–';
    const button = cells[11].firstChild;
    const job = this.jobs.get(id)?.job;
    const why = !r.connected ? 'the robot is not connected'
      : this.estop ? 'the software stop is engaged'
        : ACTIVE.has(job?.state) || r.driver === 'calibration' ? 'a calibration is running'
          : r.driver ? `the robot is driven by ${r.driver}${r.session ? ` ${r.session}` : ''}` : '';
    button.disabled = why !== '';
    button.title = why ? `Cannot calibrate: ${why}` : 'Measure L and the slope of each wheel and direction (about half a minute with the default options)';
    const identify = cells[11].querySelector('button[data-action="identify"]');
    const ident = this.idents.get(id)?.job;
    const identWhy = !r.connected ? 'the robot is not connected'
      : this.estop ? 'the software stop is engaged'
        : IDENT_ACTIVE.has(ident?.state) || r.driver === 'identification' ? 'an identification is running'
          : r.driver ? `the robot is driven by ${r.driver}${r.session ? ` ${r.session}` : ''}` : '';
    identify.disabled = identWhy !== '';
    identify.title = identWhy ? `Cannot identify: ${identWhy}`
      : 'Fit each wheel\'s motor map and time constant and the dead time (20 s of excitation; the robot stays near its start)';
    const tune = cells[11].querySelector('button[data-action="tune"]');
    tune.disabled = !this.identified.get(id);
    tune.title = tune.disabled ? 'Cannot tune for it: the robot has no identification (Identify makes one)'
      : `Open the scorecard's Tune panel with every scenario on ${id}'s identified plant ("plant": {"robot": "${id}"})`;
  }

  jobRow(id) {
    return jobRowFor(id, { kind: 'job', noun: 'calibration', abort: 'abort', dismiss: 'dismiss' });
  }

  fillJob(tr, id, { job, error }) {
    const active = ACTIVE.has(job?.state);
    const lines = [];
    if (error) lines.push(error);
    else if (job?.state === 'failed') lines.push(`Failed: ${job.reason || 'no reason given'}. The previous calibration stays in use.`);
    else if (job?.state === 'done') {
      const cal = this.robots.get(id)?.calibration;
      const fresh = cal && (job.calibration_id === null || job.calibration_id === undefined || cal.id === job.calibration_id);
      const which = job.calibration_id === null || job.calibration_id === undefined ? '' : ` ${job.calibration_id}`;
      lines.push(`Calibration${which} stored and in use${fresh ? ':' : '.'}`);
      if (fresh) lines.push(...calibrationLines(cal));
    }
    fillJobRow(tr, { job, error, active, lines, abortShown: active && job?.state !== 'starting',
      status: active ? `${progressShare(job)}, ${job.phase || job.state}${job.measurements ? `, ${job.measurements} measurements` : ''}`
        : job?.state === 'done' ? `done${durationText(job)}` : `failed${durationText(job)}` });
  }
}

// A job's row under its robot (a calibration, an identification): its label, progress bar,
// status, Abort and Dismiss (data-action `abort` and `dismiss`), the result's text, then
// `extra` (the identification's plot).
function jobRowFor(id, { kind, noun, abort: abortAction, dismiss: dismissAction, extra = [] }) {
  const Noun = noun[0].toUpperCase() + noun.slice(1);
  const tr = document.createElement('tr');
  tr.dataset.id = id;
  tr.dataset.kind = kind;
  tr.className = 'job-row';
  const td = document.createElement('td');
  td.colSpan = COLUMNS;
  const label = document.createElement('span');
  label.className = 'job-label';
  label.textContent = `${id} ${noun}`;
  const progress = document.createElement('progress');
  progress.max = 1;
  progress.value = 0;
  progress.setAttribute('aria-label', `${Noun} of ${id}`);
  const status = document.createElement('span');
  status.className = 'job-status';
  status.setAttribute('role', 'status');
  const abort = actionButton(id, abortAction, 'Abort', `Abort the ${noun} of ${id}`);
  abort.className = 'danger';
  const dismiss = actionButton(id, dismissAction, 'Dismiss', `Dismiss the ${noun} result of ${id}`);
  const result = document.createElement('div');
  result.className = 'job-result';
  td.append(label, progress, status, abort, dismiss, result, ...extra);
  tr.append(td);
  return tr;
}

// A button of `action` for robot `id`, the click handler's data-action and data-id.
function actionButton(id, action, text, label) {
  const button = document.createElement('button');
  button.type = 'button';
  button.dataset.action = action;
  button.dataset.id = id;
  button.textContent = text;
  button.setAttribute('aria-label', label);
  return button;
}

// What a job's row shows alike for both jobs: the state, the bar, the `status` line (none with
// an error), Abort while `abortShown`, Dismiss once not `active`, and the result's `lines`
// (marked as an error on a refusal or a failure).
function fillJobRow(tr, { job, error, active, status: statusText, abortShown, lines }) {
  const [, progress, status, abort, dismiss, result] = tr.firstChild.children;
  tr.dataset.state = error ? 'refused' : job?.state ?? '';
  progress.hidden = !job;
  if (job) progress.value = Math.max(0, Math.min(1, Number(job.progress) || 0));
  status.textContent = error ? '' : statusText;
  abort.hidden = !abortShown;
  if (document.activeElement === abort && abort.hidden) dismiss.focus();
  dismiss.hidden = active;
  const text = lines.join('\n');
  if (result.textContent !== text) result.textContent = text;
  result.className = `job-result${error || job?.state === 'failed' ? ' field-error' : ''}`;
}

// A running job's progress as a share, e.g. "40 %".
function progressShare(job) {
  return `${Math.round(100 * (Number(job.progress) || 0))} %`;
}

function durationText(job) {
  if (!job || !Number.isFinite(job.started) || !Number.isFinite(job.finished)) return '';
  return ` in ${((job.finished - job.started) / 1000).toFixed(1)} s`;
}
