// The run configuration form: fields <-> the config JSON (api/openapi.yaml's RunConfig), the waypoint
// table, the mode tabs, and the server's validation messages placed next to the field each
// names by JSON pointer.

export const DEFAULT_CONFIG = {
  mode: 'trajectory', dt: 0.05, duration: 20,
  robot: { wheel_radius: 0.0325, half_track: 0.063 },
  initial_pose: { x: 0, y: 0, theta: 0 },
  lqr: { q: [1, 1, 1], r: [1, 1] },
  trajectory: { x: { curve: 'sin', amplitude: 1, frequency: 1 }, y: { curve: 'sin', amplitude: 0.5, frequency: 2 }, point_speed: 0.3 },
  path: { waypoints: [[0, 0], [1, 0.5]], speed: 0.3 },
  tolerance: 0.05,
  constraints: { enabled: false, motor: { slope: 13, deadband: 100 } },
};

const clone = (v) => JSON.parse(JSON.stringify(v));
const $ = (id) => document.getElementById(id);

// A diagonal, whether the config gives a diagonal list or a full matrix.
function diagonal(m, n) {
  if (!Array.isArray(m)) return Array(n).fill(1);
  if (Array.isArray(m[0])) return m.map((row, i) => row[i]);
  return m;
}

// A coordinate as the table shows it (the config keeps every digit until the cell is edited).
function shown(v) {
  return v === null || v === undefined ? '' : String(Math.round(v * 1e4) / 1e4);
}

function num(el) {
  const s = el.value.trim();
  return s === '' ? null : Number(s);
}

const isObject = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);
const put = (el, v) => { el.value = v === undefined || v === null ? '' : String(v); };

// Sets `key` of `obj` to the field's number, or leaves it out when the field is empty (the
// server's default).
function setNum(obj, key, el) {
  const v = num(el);
  if (v === null) delete obj[key]; else obj[key] = v;
}

// A pair of fields as [a, b], or left out when both are empty (one empty is sent as null, so
// the server names it).
function setPair(obj, key, a, b) {
  const x = num(a);
  const y = num(b);
  if (x === null && y === null) delete obj[key]; else obj[key] = [x, y];
}


export class ConfigForm {
  constructor(form, { onChange }) {
    this.form = form;
    this.onChange = onChange || (() => {});
    this.base = clone(DEFAULT_CONFIG);
    this.mode = 'trajectory';
    this.waypoints = clone(DEFAULT_CONFIG.path.waypoints);
    this.curves = [];
    this.current = -1;
    this.bindTabs();
    this.bindWaypoints();
    form.addEventListener('input', (event) => {
      if (event.target.closest('#wp-body') || event.target.id === 'f-wp-count') return;
      // The slider and the box are one field.
      if (event.target.id === 'f-duration') $('f-duration-num').value = event.target.value;
      if (event.target.id === 'f-duration-num' && event.target.value !== '') $('f-duration').value = event.target.value;
      this.clearError(event.target);
      this.syncOptions();
      this.sync();
      this.onChange(this.read(), { field: event.target });
    });
    form.addEventListener('submit', (event) => event.preventDefault());
  }

  // The curve library: [{name, description}].
  setCurves(curves) {
    this.curves = curves;
    for (const id of ['f-x-curve', 'f-y-curve']) {
      const select = $(id);
      const value = select.value;
      select.replaceChildren(...this.curves.map((c) => {
        const o = document.createElement('option');
        o.value = c.name;
        o.textContent = c.name;
        if (c.description) o.title = c.description;
        return o;
      }));
      if (value) select.value = value;
    }
  }

  ensureCurve(name) {
    if (!this.curves.some((c) => c.name === name)) this.setCurves([...this.curves, { name }]);
  }

  // Fills the form from a config document; fields the form does not show are kept as they are.
  load(config) {
    const c = { ...clone(DEFAULT_CONFIG), ...clone(config) };
    this.base = c;
    const t = c.trajectory || DEFAULT_CONFIG.trajectory;
    this.ensureCurve(t.x.curve);
    this.ensureCurve(t.y.curve);
    $('f-x-curve').value = t.x.curve;
    $('f-x-amp').value = t.x.amplitude;
    $('f-x-freq').value = t.x.frequency;
    $('f-y-curve').value = t.y.curve;
    $('f-y-amp').value = t.y.amplitude;
    $('f-y-freq').value = t.y.frequency;
    $('f-point-speed').value = t.point_speed ?? 0.3;
    const p = c.path || DEFAULT_CONFIG.path;
    this.waypoints = clone(p.waypoints || []);
    $('f-path-speed').value = p.speed;
    const pose = c.initial_pose || {};
    $('f-x0').value = pose.x ?? 0;
    $('f-y0').value = pose.y ?? 0;
    $('f-theta0').value = pose.theta ?? 0;
    const q = diagonal(c.lqr?.q, 3);
    const r = diagonal(c.lqr?.r, 2);
    [$('f-qx').value, $('f-qy').value, $('f-qt').value] = q;
    [$('f-rv').value, $('f-rw').value] = r;
    $('f-duration').value = c.duration;
    $('f-duration-num').value = c.duration;
    $('f-dt').value = c.dt;
    $('f-tol').value = c.tolerance;
    $('f-constraints').checked = !!c.constraints?.enabled;
    const motor = c.constraints?.motor || {};
    const simple = typeof motor.slope === 'number' && typeof motor.deadband === 'number';
    $('motor-fields').hidden = !simple;
    if (simple) {
      $('f-slope').value = motor.slope;
      $('f-deadband').value = motor.deadband;
    }
    this.loadOptions(c);
    this.clearErrors();
    this.setMode(c.mode || 'trajectory', { silent: true });
    this.renderWaypoints();
    this.sync();
  }

  // The config document the form describes.
  read() {
    const c = clone(this.base);
    c.mode = this.mode;
    c.duration = num($('f-duration-num'));
    c.dt = num($('f-dt'));
    c.tolerance = num($('f-tol'));
    c.initial_pose = { x: num($('f-x0')), y: num($('f-y0')), theta: num($('f-theta0')) };
    c.lqr = { q: [num($('f-qx')), num($('f-qy')), num($('f-qt'))], r: [num($('f-rv')), num($('f-rw'))] };
    c.trajectory = {
      ...c.trajectory,
      x: { curve: $('f-x-curve').value, amplitude: num($('f-x-amp')), frequency: num($('f-x-freq')) },
      y: { curve: $('f-y-curve').value, amplitude: num($('f-y-amp')), frequency: num($('f-y-freq')) },
      point_speed: num($('f-point-speed')),
    };
    c.path = { ...c.path, waypoints: clone(this.waypoints), speed: num($('f-path-speed')) };
    c.constraints = { ...c.constraints, enabled: $('f-constraints').checked };
    if (!$('motor-fields').hidden) {
      c.constraints.motor = { ...c.constraints.motor, slope: num($('f-slope')), deadband: num($('f-deadband')) };
    }
    this.readOptions(c);
    return c;
  }

  // ---- the controller options and the realistic plant: each absent from the config (the
  // report's behaviour) until set, a number left empty takes the server's default.
  loadOptions(c) {
    const scaling = c.trajectory?.time_scaling || {};
    $('f-ts-mode').value = scaling.mode || 'none';
    put($('f-ts-margin'), scaling.margin);
    put($('f-ts-accel'), scaling.max_accel);
    const align = isObject(c.trajectory?.align) ? c.trajectory.align : null;
    $('f-align').checked = !!align;
    put($('f-align-tol'), align?.tolerance);
    put($('f-align-omega'), align?.max_omega);
    put($('f-align-gain'), align?.gain);
    put($('f-align-timeout'), align?.timeout);
    $('f-allocation').value = c.constraints?.allocation || 'clip';
    const integral = isObject(c.lqr?.integral) ? c.lqr.integral : null;
    $('f-lqi').checked = !!integral;
    put($('f-lqi-along'), integral?.q?.[0]);
    put($('f-lqi-cross'), integral?.q?.[1]);
    put($('f-lqi-limit'), integral?.limit);
    $('f-lqi-aw').value = integral?.anti_windup || 'conditional';
    const control = isObject(c.control) ? c.control : {};
    $('f-law').value = control.law || 'lqr';
    put($('f-horizon'), control.horizon);
    put($('f-max-iter'), control.max_iterations);
    const model = isObject(control.model) ? control.model : null;
    $('f-model').checked = !!model;
    $('f-model-robot').checked = control.model === 'robot';
    put($('f-model-lag'), model?.motor_lag);
    put($('f-model-latency'), model?.latency);
    $('f-follower').value = c.path?.follower || 'heading';
    put($('f-path-margin'), c.path?.margin);
    put($('f-path-accel'), c.path?.max_accel);
    const plant = isObject(c.plant) ? c.plant : null;
    $('f-plant').checked = !!plant;
    // A per-wheel pair [left, right] shows its left lag and is kept unless the field is edited.
    const lag = plant?.motor_lag;
    $('f-motor-lag').dataset.pair = Array.isArray(lag) ? JSON.stringify(lag) : '';
    put($('f-motor-lag'), Array.isArray(lag) ? lag[0] : lag);
    put($('f-latency'), plant?.latency);
    put($('f-ticks'), plant?.encoder_ticks);
    put($('f-gain-l'), plant?.motor_gain?.[0]);
    put($('f-gain-r'), plant?.motor_gain?.[1]);
    put($('f-rscale-l'), plant?.wheel_radius_scale?.[0]);
    put($('f-rscale-r'), plant?.wheel_radius_scale?.[1]);
    put($('f-speed-noise'), plant?.wheel_speed_noise);
    $('f-pose-source').value = plant?.pose_source || 'odometry';
    put($('f-pose-noise-xy'), plant?.pose_noise?.[0]);
    put($('f-pose-noise-t'), plant?.pose_noise?.[1]);
    put($('f-seed'), plant?.seed);
    $('f-plant-robot').checked = typeof plant?.robot === 'string';
    const twin = isObject(c.twin) ? c.twin : null;
    $('f-twin').checked = !!twin;
    put($('f-twin-window'), twin?.window);
    // The options in use show, the others fold.
    const used = (scaling.mode && scaling.mode !== 'none') || (c.constraints?.allocation && c.constraints.allocation !== 'clip')
      || !!integral || !!align || (c.path?.follower && c.path.follower !== 'heading')
      || (control.law && control.law !== 'lqr') || !!model || control.model === 'robot';
    $('options-details').open = !!used;
    $('plant-details').open = !!plant;
    this.syncOptions();
  }

  readOptions(c) {
    // Time scaling: left out while it is none with no figure set.
    const had = isObject(c.trajectory.time_scaling) ? c.trajectory.time_scaling : {};
    const scaling = { ...had };
    const mode = $('f-ts-mode').value;
    if (mode !== 'none' || 'mode' in had) scaling.mode = mode;
    setNum(scaling, 'margin', $('f-ts-margin'));
    setNum(scaling, 'max_accel', $('f-ts-accel'));
    if (Object.keys(scaling).length) c.trajectory.time_scaling = scaling; else delete c.trajectory.time_scaling;

    if ($('f-align').checked) {
      const align = {};
      setNum(align, 'tolerance', $('f-align-tol'));
      setNum(align, 'max_omega', $('f-align-omega'));
      setNum(align, 'gain', $('f-align-gain'));
      setNum(align, 'timeout', $('f-align-timeout'));
      c.trajectory.align = align;
    } else {
      delete c.trajectory.align;
    }

    const allocation = $('f-allocation').value;
    if (allocation !== 'clip' || 'allocation' in c.constraints) c.constraints.allocation = allocation;

    if ($('f-lqi').checked) {
      const integral = {};
      setPair(integral, 'q', $('f-lqi-along'), $('f-lqi-cross'));
      setNum(integral, 'limit', $('f-lqi-limit'));
      integral.anti_windup = $('f-lqi-aw').value;
      c.lqr.integral = integral;
    }

    // control: left out while it is the report's LQR with nothing set.
    const control = isObject(c.control) ? { ...c.control } : {};
    const law = $('f-law').value;
    if (law !== 'lqr' || 'law' in control) control.law = law;
    setNum(control, 'horizon', $('f-horizon'));
    setNum(control, 'max_iterations', $('f-max-iter'));
    if ($('f-model').checked) {
      const model = {};
      setNum(model, 'motor_lag', $('f-model-lag'));
      setNum(model, 'latency', $('f-model-latency'));
      control.model = model;
    } else {
      delete control.model;
    }
    // "The robot's identified model": the server resolves the numbers (and echoes them).
    if ($('f-model-robot').checked) control.model = 'robot';
    if (Object.keys(control).length) c.control = control; else delete c.control;

    const follower = $('f-follower').value;
    if (follower !== 'heading' || 'follower' in c.path) c.path.follower = follower; else delete c.path.follower;
    setNum(c.path, 'margin', $('f-path-margin'));
    setNum(c.path, 'max_accel', $('f-path-accel'));

    if ($('f-plant').checked) {
      const plant = {};
      setNum(plant, 'motor_lag', $('f-motor-lag'));
      const pair = $('f-motor-lag').dataset.pair ? JSON.parse($('f-motor-lag').dataset.pair) : null;
      if (pair && plant.motor_lag === pair[0]) plant.motor_lag = pair;
      setNum(plant, 'latency', $('f-latency'));
      setNum(plant, 'encoder_ticks', $('f-ticks'));
      setPair(plant, 'motor_gain', $('f-gain-l'), $('f-gain-r'));
      setPair(plant, 'wheel_radius_scale', $('f-rscale-l'), $('f-rscale-r'));
      setNum(plant, 'wheel_speed_noise', $('f-speed-noise'));
      plant.pose_source = $('f-pose-source').value;
      setPair(plant, 'pose_noise', $('f-pose-noise-xy'), $('f-pose-noise-t'));
      setNum(plant, 'seed', $('f-seed'));
      c.plant = plant;
    } else {
      delete c.plant;
    }
    // "This robot's identified plant": {"robot": ID}, the server resolves the numbers.
    const robot = $('f-robot').value;
    if ($('f-plant-robot').checked && robot) c.plant = { robot };
    if ($('f-twin').checked) {
      c.twin = {};
      setNum(c.twin, 'window', $('f-twin-window'));
    } else {
      delete c.twin;
    }
  }

  // The turn's, the integral's and the plant's fields show while they are on.
  syncOptions() {
    $('align-fields').hidden = !$('f-align').checked;
    $('lqi-fields').hidden = !$('f-lqi').checked;
    $('mpc-fields').hidden = $('f-law').value !== 'mpc';
    $('model-fields').hidden = !$('f-model').checked || $('f-model-robot').checked;
    $('plant-fields').hidden = !$('f-plant').checked;
    $('twin-fields').hidden = !$('f-twin').checked;
  }

  // Sets the time scaling mode (the feasibility banner's one click) as if the user had.
  setTimeScaling(mode) {
    $('options-details').open = true;
    const select = $('f-ts-mode');
    select.value = mode;
    select.dispatchEvent(new Event('input', { bubbles: true }));
  }

  // The constant point of a trajectory whose curves are both "1", or null.
  point() {
    if (this.mode !== 'trajectory') return null;
    if ($('f-x-curve').value !== '1' || $('f-y-curve').value !== '1') return null;
    return [num($('f-x-amp')) || 0, num($('f-y-amp')) || 0];
  }

  sync() {
    $('point-note').hidden = this.point() === null;
    const describe = (id) => {
      const name = $(id).value;
      const curve = this.curves.find((c) => c.name === name);
      return curve?.description ? `${name}: ${curve.description}` : name;
    };
    $('curve-note').textContent = this.point() === null ? `X ${describe('f-x-curve')}; Y ${describe('f-y-curve')}` : '';
  }

  // ---- mode tabs ----
  bindTabs() {
    const tabs = [...this.form.querySelectorAll('[role=tab]')];
    tabs.forEach((tab, i) => {
      tab.addEventListener('click', () => this.setMode(tab.dataset.mode));
      tab.addEventListener('keydown', (event) => {
        const d = event.key === 'ArrowRight' ? 1 : event.key === 'ArrowLeft' ? -1 : 0;
        if (!d) return;
        const next = tabs[(i + d + tabs.length) % tabs.length];
        next.focus();
        this.setMode(next.dataset.mode);
      });
    });
  }

  setMode(mode, { silent = false } = {}) {
    this.mode = mode;
    for (const tab of this.form.querySelectorAll('[role=tab]')) {
      const on = tab.dataset.mode === mode;
      tab.setAttribute('aria-selected', String(on));
      tab.tabIndex = on ? 0 : -1;
    }
    $('panel-trajectory').hidden = mode !== 'trajectory';
    $('panel-path').hidden = mode !== 'path';
    this.form.classList.toggle('path-mode', mode === 'path');
    $('path-lqr-note').hidden = mode !== 'path';
    for (const el of this.form.querySelectorAll('[data-path-irrelevant] input')) {
      el.title = mode === 'path' ? 'No effect on path tracking' : '';
    }
    this.sync();
    if (!silent) this.onChange(this.read(), { mode: true });
  }

  // ---- waypoints ----
  bindWaypoints() {
    const body = $('wp-body');
    body.addEventListener('input', (event) => {
      const input = event.target;
      const i = Number(input.dataset.index);
      const axis = Number(input.dataset.axis);
      this.waypoints[i][axis] = num(input);
      this.clearError(input);
      this.onChange(this.read(), { waypoints: true });
    });
    body.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-remove]');
      if (!button) return;
      this.waypoints.splice(Number(button.dataset.remove), 1);
      this.renderWaypoints();
      this.onChange(this.read(), { waypoints: true });
    });
    $('f-wp-count').addEventListener('change', (event) => {
      const n = Math.max(1, Math.min(10000, Math.round(Number(event.target.value) || 1)));
      while (this.waypoints.length > n) this.waypoints.pop();
      while (this.waypoints.length < n) {
        const last = this.waypoints[this.waypoints.length - 1] || [0, 0];
        this.waypoints.push([Math.round((last[0] + 0.5) * 100) / 100, last[1]]);
      }
      this.renderWaypoints();
      this.onChange(this.read(), { waypoints: true });
    });
  }

  setWaypoints(waypoints, { live = false } = {}) {
    this.waypoints = waypoints;
    if (live) this.updateWaypointInputs(); else this.renderWaypoints();
  }

  renderWaypoints() {
    const body = $('wp-body');
    const rows = this.waypoints.map(([x, y], i) => {
      const tr = document.createElement('tr');
      if (i === this.current) tr.className = 'current';
      tr.innerHTML = `<td>${i + 1}</td>`
        + `<td><input type="number" step="any" data-index="${i}" data-axis="0" data-pointer="/path/waypoints/${i}/0" aria-label="Point ${i + 1} x [m]"></td>`
        + `<td><input type="number" step="any" data-index="${i}" data-axis="1" data-pointer="/path/waypoints/${i}/1" aria-label="Point ${i + 1} y [m]"></td>`
        + `<td><button type="button" data-remove="${i}" aria-label="Remove point ${i + 1}">×</button></td>`;
      tr.children[1].firstChild.value = shown(x);
      tr.children[2].firstChild.value = shown(y);
      return tr;
    });
    body.replaceChildren(...rows);
    $('f-wp-count').value = this.waypoints.length;
  }

  updateWaypointInputs() {
    const inputs = $('wp-body').querySelectorAll('input');
    if (inputs.length !== this.waypoints.length * 2) { this.renderWaypoints(); return; }
    inputs.forEach((input) => {
      const v = this.waypoints[Number(input.dataset.index)][Number(input.dataset.axis)];
      if (document.activeElement !== input) input.value = shown(v);
    });
  }

  setCurrentWaypoint(i) {
    if (i === this.current) return;
    const rows = $('wp-body').children;
    rows[this.current]?.classList.remove('current');
    rows[i]?.classList.add('current');
    this.current = i;
  }

  // ---- errors ----
  // Shows each {pointer, detail} next to its field; anything without a field goes to the
  // form's error line. Returns the first element marked.
  showErrors(problems, fallback = '', { focus = true } = {}) {
    this.clearErrors();
    let first = null;
    const loose = [];
    for (const { pointer, detail } of problems) {
      const el = this.fieldFor(pointer);
      if (el) this.markError(el, detail || 'invalid value', pointer);
      // A field of a folded card: the card opens to show it.
      const folded = el?.closest('details');
      if (folded) folded.open = true;
      // A field on the other mode's panel is marked too, and named in the error line.
      if (!el || el.closest('[hidden]')) loose.push(pointer ? `${pointer}: ${detail}` : detail);
      else first = first || el;
    }
    if (!problems.length && fallback) loose.push(fallback);
    const line = $('form-error');
    line.hidden = loose.length === 0;
    line.textContent = loose.join('; ');
    const target = first?.matches('input, select') ? first : first?.querySelector('input, select');
    if (focus) target?.focus();
    return first;
  }

  // The element for a pointer, or for its closest ancestor that has one.
  fieldFor(pointer) {
    if (typeof pointer !== 'string' || !pointer.startsWith('/')) return null;
    // A whole waypoint (e.g. not a pair): its x cell.
    const point = pointer.match(/^\/path\/waypoints\/(\d+)$/);
    if (point) {
      const cell = this.form.querySelector(`[data-pointer="/path/waypoints/${point[1]}/0"]`);
      if (cell) return cell;
    }
    let p = pointer;
    while (p) {
      const el = this.form.querySelector(`[data-pointer="${CSS.escape(p)}"]`);
      if (el) return el;
      p = p.slice(0, p.lastIndexOf('/'));
    }
    return null;
  }

  markError(el, message, pointer) {
    const id = `err-${pointer.replace(/[^a-z0-9]+/gi, '-')}`;
    const msg = document.createElement('p');
    msg.className = 'field-error';
    msg.id = id;
    msg.dataset.for = pointer;
    msg.textContent = message;
    if (el.matches('input, select')) {
      el.setAttribute('aria-invalid', 'true');
      el.setAttribute('aria-describedby', `${el.getAttribute('aria-describedby') || ''} ${id}`.trim());
      const host = el.closest('td, .field, .check');
      if (host) host.append(msg);
      else el.closest('.axis-grid, fieldset, .card')?.append(msg);
    } else {
      el.append(msg);
    }
  }

  clearError(el) {
    if (!el?.getAttribute || el.getAttribute('aria-invalid') !== 'true') return;
    el.removeAttribute('aria-invalid');
    const ids = (el.getAttribute('aria-describedby') || '').split(/\s+/).filter((s) => s && !s.startsWith('err-'));
    for (const id of (el.getAttribute('aria-describedby') || '').split(/\s+/)) if (id.startsWith('err-')) $(id)?.remove();
    if (ids.length) el.setAttribute('aria-describedby', ids.join(' ')); else el.removeAttribute('aria-describedby');
  }

  clearErrors() {
    for (const el of this.form.querySelectorAll('[aria-invalid=true]')) this.clearError(el);
    for (const msg of this.form.querySelectorAll('.field-error[data-for]')) msg.remove();
    $('form-error').hidden = true;
  }
}
