// The run history: the runs the server recorded (GET /api/v1/runs, newest first), each with
// its config summary and metrics, filtered by mode, plant and robot on the server; a run
// opens into the Simulation view, or is drawn there over the run shown as B.

const fmt = (v, digits) => (v === null || v === undefined || !Number.isFinite(Number(v)) ? '–' : Number(v).toFixed(digits));

// A weight as the form writes it: the diagonal, or the rows of a full matrix.
function weight(w) {
  if (!Array.isArray(w)) return '–';
  return Array.isArray(w[0]) ? `[${w.map((row) => row.join(' ')).join('; ')}]` : `diag(${w.join(', ')})`;
}

// One line for a config summary: the reference, the weights, the plant's limits.
export function configText(summary) {
  if (!summary || typeof summary !== 'object') return '–';
  const parts = [];
  if (summary.mode === 'path') {
    const p = summary.path || {};
    parts.push(`${p.waypoint_count ?? '?'} waypoints at ${fmt(p.speed, 2)} m/s`);
  } else {
    const t = summary.trajectory || {};
    const axis = (a) => (a ? `${fmt(a.amplitude, 2)}·${a.curve}(${fmt(a.frequency, 2)}t)` : '?');
    parts.push(`x ${axis(t.x)}, y ${axis(t.y)}`);
  }
  parts.push(`Q ${weight(summary.lqr?.q)}, R ${weight(summary.lqr?.r)}`);
  parts.push(`Ts ${fmt(summary.dt, 3)} s, ${fmt(summary.duration, 1)} s`);
  if (summary.constraints?.enabled) parts.push('motor limits');
  return parts.join('; ');
}

export class HistoryView {
  // els: {body, status, mode, plant, robot, refresh}; onOpen(run), onOverlay(run) with a
  // listed run ({id, ...}).
  constructor(api, els, { onOpen, onOverlay, onError }) {
    this.api = api;
    this.els = els;
    this.onOpen = onOpen;
    this.onOverlay = onOverlay;
    this.onError = onError;
    this.runs = [];
    this.robots = new Set();
    this.plants = new Set(['ideal', 'constrained', 'realistic', 'robot']);
    this.visible = false;
    this.seq = 0;
    for (const select of [els.mode, els.plant, els.robot]) select.addEventListener('change', () => this.refresh());
    els.refresh.addEventListener('click', () => this.refresh());
    els.body.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-action]');
      if (!button) return;
      const run = this.runs.find((r) => String(r.id) === button.dataset.id);
      if (!run) return;
      if (button.dataset.action === 'open') this.onOpen(run);
      else if (button.dataset.action === 'overlay') this.onOverlay(run);
    });
  }

  setVisible(visible) {
    this.visible = visible;
    if (visible) this.refresh();
  }

  // Robots the filter can name (the robot list knows them even before they ran).
  addRobots(ids) {
    let grew = false;
    for (const id of ids) if (!this.robots.has(id)) { this.robots.add(id); grew = true; }
    if (grew) this.fillOptions();
  }

  filter() {
    const { mode, plant, robot } = this.els;
    return { mode: mode.value, plant: plant.value, robot: robot.value };
  }

  async refresh() {
    const seq = ++this.seq;
    this.els.status.textContent = 'Loading…';
    try {
      const runs = await this.api.runs(this.filter());
      if (seq !== this.seq) return;
      this.runs = runs;
      for (const r of runs) {
        if (r.robot) this.robots.add(r.robot);
        if (r.plant) this.plants.add(r.plant);
      }
      this.fillOptions();
      this.render();
      const f = this.filter();
      const filtered = f.mode || f.plant || f.robot;
      this.els.status.textContent = runs.length
        ? `${runs.length} run${runs.length === 1 ? '' : 's'}${filtered ? ' match the filter' : ''}, newest first.`
        : (filtered ? 'No recorded run matches the filter.' : 'No run has been recorded yet: every session that ends is.');
    } catch (error) {
      if (seq !== this.seq) return;
      this.els.status.textContent = `Runs unavailable: ${error.message}`;
    }
  }

  // The filter's choices, keeping what is chosen.
  fillOptions() {
    const fill = (select, values, any) => {
      const want = ['', ...[...values].sort((a, b) => a.localeCompare(b, undefined, { numeric: true }))];
      const have = [...select.options].map((o) => o.value);
      if (want.join('\n') === have.join('\n')) return;
      const chosen = select.value;
      select.replaceChildren(...want.map((v) => {
        const o = document.createElement('option');
        o.value = v;
        o.textContent = v || any;
        return o;
      }));
      select.value = want.includes(chosen) ? chosen : '';
    };
    fill(this.els.plant, this.plants, 'any plant');
    fill(this.els.robot, this.robots, 'any robot');
  }

  render() {
    const body = this.els.body;
    if (!this.runs.length) {
      body.innerHTML = '<tr><td colspan="13" class="muted">no runs</td></tr>';
      return;
    }
    body.replaceChildren(...this.runs.map((r) => {
      const tr = document.createElement('tr');
      tr.dataset.id = String(r.id);
      const m = r.metrics || {};
      const cells = [
        [String(r.id), 'mono'],
        [r.ended ? new Date(r.ended).toLocaleString() : '–', ''],
        [r.session, 'mono'],
        [r.mode ?? '–', ''],
        [r.plant ?? '–', ''],
        [r.robot ?? '–', 'mono'],
        [r.state, ''],
        [configText(r.summary), 'config-text'],
        [fmt(m.mean_error, 4), 'num'],
        [fmt(m.max_error, 4), 'num'],
        [Number.isFinite(m.saturated_fraction) ? `${(100 * m.saturated_fraction).toFixed(1)} %` : '–', 'num'],
        [fmt(m.time_to_finish, 2), 'num'],
      ];
      for (const [text, cls] of cells) {
        const td = document.createElement('td');
        if (cls) td.className = cls;
        td.textContent = text;
        tr.append(td);
      }
      const actions = document.createElement('td');
      for (const [action, label, aria] of [['open', 'Open', `Open run ${r.id}`], ['overlay', 'Overlay as B', `Overlay as B: run ${r.id} over the run shown`]]) {
        const b = document.createElement('button');
        b.type = 'button';
        b.dataset.action = action;
        b.dataset.id = String(r.id);
        b.textContent = label;
        b.setAttribute('aria-label', aria);
        actions.append(b, ' ');
      }
      tr.append(actions);
      return tr;
    }));
  }
}
