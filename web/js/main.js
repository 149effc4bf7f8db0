// The dashboard: wires the form, the REST and WebSocket clients, the store and the plots.
// Incoming frames are only stored; everything is redrawn once per animation frame.

import { Api, ApiError, takeToken, storeToken } from './api.js';
import { FrameStore } from './store.js';
import { SessionStream, FleetStream } from './stream.js';
import { ConfigForm, DEFAULT_CONFIG } from './forms.js';
import { FieldView } from './field.js';
import { errorPlot, InputPlot, gainPlot } from './plots.js';
import { SessionsView } from './fleet.js';
import { download, storeCsv, plotsPng, curlCommand, copyText } from './export.js';
import { perf } from './perf.js';
import { FormCheck } from './check.js';
import { updateReadouts } from './readouts.js';
import { RobotsView } from './robots.js';
import { SoftwareStop } from './estop.js';

const $ = (id) => document.getElementById(id);
const TERMINAL = new Set(['finished', 'stopped', 'faulted', 'deleted']);

const api = new Api(takeToken());
const store = new FrameStore();

const run = {
  id: null,            // the session shown
  state: '',
  config: null,        // the config of the run shown
  robot: null,         // the robot driving it, null for the simulated plant
  stream: null,
  metrics: null,       // the server's metrics once the run is over
  cursor: null,        // timeline index, null follows the run
  replay: null,        // {start, from, rate} while replaying
};

// ---------------------------------------------------------------- views
const form = new ConfigForm($('config-form'), {
  onChange: () => { updateScene(); syncInputViews(); check.soon(); scheduleDraw(); },
});
const field = new FieldView($('field'), {
  onWaypointsChange: (waypoints, { live }) => {
    form.setWaypoints(waypoints, { live });
    updateScene();
    if (!live) check.soon();
  },
  onCoords: (x, y) => { $('field-coords').textContent = `x ${x.toFixed(2)} m, y ${y.toFixed(2)} m`; },
});
field.requestRender = () => scheduleDraw();
const check = new FormCheck(api, form, field);
field.setStore(store);

const plots = {
  error: errorPlot($('plot-error')),
  input: new InputPlot($('plot-input')),
  gain: gainPlot($('plot-gain')),
};
for (const p of Object.values(plots)) p.setStore(store);

const sessionsView = new SessionsView({
  body: $('sessions-body'),
  count: $('session-count'),
  onOpen: (id) => { showView('sim'); openSession(id); },
  onStop: (id) => api.stop(id).catch(showError),
  onDelete: (id) => {
    if (id === run.id) detach();
    api.remove(id).then(refreshSessions, showError);
  },
  fetchMetrics: (id) => api.session(id).then((s) => s.metrics),
  liveSaturated: (id) => (id === run.id && store.length ? store.saturatedCount / store.length : null),
});

const robotsView = new RobotsView(api, {
  box: $('robots-body'),
  options: { settle_time: $('cal-settle'), measure_time: $('cal-measure'), fit_points: $('cal-points') },
  onOpenSession: (id) => { showView('sim'); openSession(id); },
  onList: () => syncRobotSelect(),
});
const softwareStop = new SoftwareStop(api, {
  banner: $('estop-banner'), pill: $('estop'), engage: $('estop-engage'), release: $('estop-release'), message: $('estop-message'),
}, {
  onChange: (engaged) => robotsView.setEstop(engaged),
  onError: (error) => showError(error),
});

// The tracking form's robot choice: "Simulated" and the connected robots nothing drives (the
// one chosen stays listed while it drives the run shown).
function syncRobotSelect() {
  const select = $('f-robot');
  const chosen = select.value;
  const ids = robotsView.available().map((r) => String(r.id));
  if (chosen && !ids.includes(chosen) && robotsView.robots.has(chosen)) ids.push(chosen);
  const want = ['', ...ids.sort()];
  const have = [...select.options].map((o) => o.value);
  if (want.join('\n') !== have.join('\n')) {
    select.replaceChildren(...want.map((id) => {
      const option = document.createElement('option');
      option.value = id;
      option.textContent = id || 'Simulated';
      return option;
    }));
    select.value = want.includes(chosen) ? chosen : '';
    if (select.value !== chosen) select.dispatchEvent(new Event('change'));
  }
  for (const option of select.options) {
    const r = robotsView.robots.get(option.value);
    option.disabled = !!r && (!r.connected || (!!r.driver && r.session !== run.id));
  }
}

// ---------------------------------------------------------------- drawing
let rafPending = false;
// The time plots share a budget per animation frame: a further plot is drawn only while the
// frame has spent less than PLOT_BUDGET_MS, and a frame whose main plot alone took longer than
// HEAVY_FRAME_MS (a new view, a rebuilt history) leaves them to the next one. The plots left
// over go first in the next frame (each still redraws at 20 Hz or more), so one frame never
// carries all of them.
const PLOT_BUDGET_MS = 1;
const HEAVY_FRAME_MS = 3;
const timePlots = Object.values(plots);
let nextPlot = 0;
let plotsDeferred = false;  // never twice in a row
function scheduleDraw() {
  if (rafPending) return;
  rafPending = true;
  requestAnimationFrame(draw);
}

function draw() {
  rafPending = false;
  const t0 = performance.now();
  if (run.replay) stepReplay(t0);
  field.render();
  let drawn = 0;
  plotsDeferred = !plotsDeferred && performance.now() - t0 > HEAVY_FRAME_MS;
  for (let k = 0; k < timePlots.length && !plotsDeferred; k++) {
    const p = timePlots[nextPlot];
    if (p.stale()) {
      if (drawn > 0 && performance.now() - t0 > PLOT_BUDGET_MS) break;
      p.update();
      drawn += 1;
    }
    nextPlot = (nextPlot + 1) % timePlots.length;
  }
  updateReadouts(store, run, form, TERMINAL.has(run.state));
  queueMicrotask(() => perf.frame(performance.now() - t0));
  if (run.replay || timePlots.some((p) => p.stale())) scheduleDraw();
}

// ---------------------------------------------------------------- scene
function sceneFrom(config, editable) {
  const t = config.trajectory || {};
  const point = config.mode === 'trajectory' && t.x?.curve === '1' && t.y?.curve === '1'
    ? [Number(t.x.amplitude) || 0, Number(t.y.amplitude) || 0] : null;
  return {
    mode: config.mode,
    waypoints: config.mode === 'path' ? (config.path?.waypoints || []).map((p) => [...p]) : [],
    tolerance: Number(config.tolerance) || 0,
    point,
    robot: config.robot || { wheel_radius: 0.0325, half_track: 0.063 },
    pose: {
      x: Number(config.initial_pose?.x) || 0,
      y: Number(config.initial_pose?.y) || 0,
      theta: Number(config.initial_pose?.theta) || 0,
    },
    editable,
  };
}

function running() { return run.id !== null && !TERMINAL.has(run.state) && run.state !== ''; }

// The main plot shows the form while no run is live, and the run's config while it is.
function updateScene() {
  const config = running() && run.config ? run.config : form.read();
  field.setScene(sceneFrom(config, form.mode === 'path' && !running()));
}

// ---------------------------------------------------------------- runs
function resetRun(config) {
  stopReplay();
  store.reset();
  run.metrics = null;
  run.cursor = null;
  field.setCursor(null);
  for (const p of Object.values(plots)) { p.setMarker(null); p.setStore(store); }
  if (config) useRunConfig(config);
  field.fit();
  scheduleDraw();
}

function useRunConfig(config) {
  run.config = config;
  const duration = Number(config.duration) || 0;
  for (const p of Object.values(plots)) p.setDuration(duration);
  syncInputViews();
  updateScene();
}

// The integer commands exist under constraints: offered for a constrained run, or before a run
// when the form has the constraints on.
function syncInputViews() {
  const config = run.config || form.read();
  const constrained = !!config.constraints?.enabled;
  const commands = document.querySelector('input[name=input-view][value=commands]');
  commands.disabled = !constrained;
  if (!constrained && plots.input.view === 'commands') setInputView('unicycle');
}

function setInputView(view) {
  const radio = document.querySelector(`input[name=input-view][value=${view}]`);
  if (radio) radio.checked = true;
  plots.input.setView(view);
  scheduleDraw();
}

function setState(state) {
  run.state = state;
  $('end-btn').disabled = !running();
  $('pause-btn').disabled = !(state === 'running' || state === 'paused');
  $('pause-btn').textContent = state === 'paused' ? 'Resume' : 'Pause';
  $('csv-btn').disabled = run.id === null;
  $('session-label').textContent = run.id ? `session ${run.id}${run.robot ? ` on ${run.robot}` : ''}` : '';
  updateScene();
  if (TERMINAL.has(state) && run.id && !run.metrics && state !== 'deleted') fetchMetrics(run.id);
  // A run that ended early (point or last waypoint reached, stopped) fills its time axes.
  if (TERMINAL.has(state) && store.length) {
    for (const p of Object.values(plots)) p.setDuration(store.value('t', store.length - 1));
  }
  scheduleDraw();
}

async function fetchMetrics(id) {
  try {
    const s = await api.session(id);
    if (id === run.id && s.metrics) { run.metrics = s.metrics; scheduleDraw(); }
  } catch { /* the live figures stay */ }
}

// Shows session `id`; resolves once its stream has sent the history (or after 3 s).
function attach(id, config, state = 'created', robot = null) {
  run.stream?.close();
  run.robot = robot;
  let ready;
  const connected = new Promise((resolve) => { ready = resolve; setTimeout(resolve, 3000); });
  run.id = id;
  sessionsView.setOpen(id);
  resetRun(config);
  setState(state);
  const ticket = {};  // tells this stream's callbacks from those of one already left
  run.ticket = ticket;
  const mine = (fn) => (...args) => { if (run.ticket === ticket) fn(...args); };
  run.stream = new SessionStream(api, id, {
    onReset: mine((cfg) => {
      const c = cfg && typeof cfg === 'object' ? (cfg.config || cfg) : run.config;
      resetRun(c);
      ready();
    }),
    onConfig: mine((cfg) => useRunConfig(cfg.config || cfg)),
    onFrames: mine((frames) => {
      for (const f of frames) store.push(f);
      scheduleDraw();
    }),
    onState: mine((s, m) => {
      if (m.metrics) run.metrics = m.metrics;
      if (s !== run.state) setState(s);
    }),
    onError: mine((problem) => showError(new ApiError(problem.status || 400, problem))),
    onStatus: mine((status) => {
      const el = $('link-status');
      el.dataset.state = status;
      el.textContent = status;
    }),
  });
  return connected;
}

// Leaves the run that is shown (the session stays on the server).
function detach() {
  run.stream?.close();
  run.stream = null;
  run.ticket = null;
  run.id = null;
  run.robot = null;
  run.config = null;
  sessionsView.setOpen(null);
  resetRun(null);
  setState('');
  const el = $('link-status');
  el.dataset.state = 'idle';
  el.textContent = 'idle';
}

async function plotPath() {
  form.clearErrors();
  hideBanner();
  const button = $('plot-btn');
  button.disabled = true;
  // A check still waiting brings the reference path, which frames the plot for the run.
  if (check.pending) await check.now();
  form.clearErrors();
  const config = form.read();
  try {
    if (running()) await api.stop(run.id).catch(() => {});
    // The preview stays on for the run when it shows the run's own reference.
    if (!check.shows(config)) check.clearPreview();
    const { id } = await api.createSession(config);
    // A robot drives the session from its first step: bound while it is still created.
    const robot = $('f-robot').value;
    if (robot) {
      try {
        await api.post(`/api/v1/sessions/${encodeURIComponent(id)}/bind`, { robot });
      } catch (error) {
        api.remove(id).catch(() => {});
        throw error;
      }
      robotsView.refresh();
    }
    // Start once the stream is up, so every step streams in rather than arriving as history.
    await attach(id, config, 'created', robot || null);
    const rate = $('rate').value;
    try {
      await api.start(id, rate);
    } catch (error) {
      // A bound session that did not start would hold its robot: delete it.
      if (robot) api.remove(id).then(() => robotsView.refresh()).catch(() => {});
      throw error;
    }
    if (run.id === id && run.state === 'created') setState('running');
  } catch (error) {
    if (error instanceof ApiError && (error.status === 422 || error.status === 400 || (error.status === 409 && $('f-robot').value))) {
      form.showErrors(error.problems.length ? error.problems : [{ pointer: '/robot', detail: error.message }], error.message);
    } else {
      showError(error);
    }
  } finally {
    button.disabled = false;
  }
}

// Pause, or resume with the LQR weights and tolerance now in the form (retuning mid-run).
async function pauseOrResume() {
  if (!run.id) return;
  const id = run.id;
  try {
    if (run.state === 'running') {
      await api.pause(id);
      return;
    }
    const config = form.read();
    const changes = { lqr: config.lqr, tolerance: config.tolerance };
    form.clearErrors();
    try {
      await api.patch(id, changes);
      run.config = { ...run.config, ...changes };
    } catch (error) {
      if (error instanceof ApiError && error.status === 422) { form.showErrors(error.problems, error.message); return; }
      throw error;
    }
    await api.start(id, $('rate').value);
  } catch (error) { showError(error); }
}

async function endRun() {
  if (!run.id) return;
  try { await api.stop(run.id); } catch (error) { showError(error); }
}

async function openSession(id) {
  try {
    const s = await api.session(id);
    const config = s.config || null;
    check.clearPreview();
    if (config) form.load(config);
    attach(String(id), config || form.read(), s.state || 'created', s.robot ?? null);
  } catch (error) { showError(error); }
}

// ---------------------------------------------------------------- timeline and replay
function setCursor(index) {
  run.cursor = index;
  field.setCursor(index);
  const t = index === null ? null : store.value('t', index);
  for (const p of Object.values(plots)) p.setMarker(t);
  scheduleDraw();
}

function startReplay() {
  if (!store.length) return;
  const rate = $('rate').value === 'max' ? 20 : Number($('rate').value);
  run.replay = { start: performance.now(), rate, t0: store.value('t', 0) };
  $('replay-btn').textContent = 'Stop replay';
  scheduleDraw();
}

function stepReplay(now) {
  const r = run.replay;
  const t = r.t0 + ((now - r.start) / 1000) * r.rate;
  const last = store.length - 1;
  if (t >= store.value('t', last)) { stopReplay(); return; }
  setCursor(store.indexAt(t));
}

function stopReplay() {
  if (!run.replay) return;
  run.replay = null;
  $('replay-btn').textContent = 'Replay';
  setCursor(null);
}

// ---------------------------------------------------------------- exports
async function exportCsv() {
  if (!run.id) return;
  let text;
  try {
    text = await api.framesCsv(run.id);
  } catch {
    text = storeCsv(store);
  }
  download(`ddrive-session-${run.id}.csv`, text, 'text/csv');
}

async function exportPng() {
  const caption = run.id ? `ddrive session ${run.id} (${run.config?.mode}), t = ${$('m-t').textContent}` : 'ddrive';
  const inputs = { unicycle: 'Inputs: V [m/s], ω [rad/s]', wheels: 'Inputs: ω_L, ω_R [rad/s]', commands: 'Inputs: wheel commands [counts], ±255 limits' };
  const blob = await plotsPng($('field'), [
    { canvas: plots.error.canvas(), title: 'Error: distance to the desired position [m]' },
    { canvas: plots.input.canvas(), title: `${inputs[plots.input.view]} (${plots.input.seriesLabels().join(', ')})` },
    { canvas: plots.gain.canvas(), title: `Gain ${plots.gain.seriesLabels().join(', ')}` },
  ], caption);
  download(`ddrive-${run.id ? `session-${run.id}` : 'plots'}.png`, blob, 'image/png');
}

async function copy(button, text) {
  const label = button.textContent;
  if (await copyText(text)) {
    button.textContent = 'Copied';
    setTimeout(() => { button.textContent = label; }, 1500);
  } else {
    $('copy-text').value = text;
    $('copy-dialog').showModal();
    $('copy-text').select();
  }
}

// ---------------------------------------------------------------- errors, token
function showError(error) {
  const banner = $('banner');
  banner.textContent = error instanceof ApiError ? `${error.status}: ${error.message}` : String(error.message || error);
  banner.hidden = false;
}
function hideBanner() { $('banner').hidden = true; }

function askToken() {
  const dialog = $('token-dialog');
  if (dialog.open) return;
  $('token-input').value = api.token;
  dialog.showModal();
}
$('token-dialog').addEventListener('close', () => {
  if ($('token-dialog').returnValue !== 'ok') return;
  api.token = $('token-input').value.trim();
  storeToken(api.token);
  loadCatalog();
  startFleet();
  robotsView.refresh();
});
api.onUnauthorized = askToken;

// ---------------------------------------------------------------- catalog, fleet, views
async function loadCatalog() {
  try {
    const [curves, presets] = await Promise.all([api.curves(), api.presets()]);
    form.setCurves(curves);
    form.load(form.read());
    renderPresets(presets);
    check.soon();
    hideBanner();
  } catch (error) {
    const unauthorized = error instanceof ApiError && error.status === 401;
    $('presets').textContent = unauthorized ? 'waiting for the access token' : 'unavailable';
    if (!unauthorized) showError(error);
  }
  updateScene();
  scheduleDraw();
}

function renderPresets(presets) {
  const box = $('presets');
  box.replaceChildren(...presets.map((p, i) => {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = p.title || p.label || p.name || `preset ${i + 1}`;
    b.dataset.preset = p.name || p.id || String(i);
    if (p.description) b.title = p.description;
    b.addEventListener('click', () => {
      for (const other of box.children) other.classList.toggle('loaded', other === b);
      // A run that is over gives way to the preset; a live one stays on screen.
      if (run.id !== null && !running()) detach();
      form.load(p.config || p);
      check.soon();
      syncInputViews();
      const commands = document.querySelector('input[name=input-view][value=commands]');
      if (p.config?.constraints?.enabled && !commands.disabled) setInputView('commands');
      if (!running()) { field.fit(); }
      updateScene();
      scheduleDraw();
    });
    return b;
  }));
}

let fleet = null;
function startFleet() {
  fleet?.close();
  fleet = new FleetStream(api, {
    onSessions: (list) => sessionsView.setAll(list),
    onChange: (event) => sessionsView.change(event),
    onEstop: (engaged) => softwareStop.set(engaged),
    // Robots connecting or leaving, and calibration progress.
    onEvent: (event) => robotsView.event(event),
  });
}

async function refreshSessions() {
  try { sessionsView.setAll(await api.sessions()); } catch (error) { showError(error); }
}

async function stopAll() {
  const list = sessionsView.active();
  await Promise.all(list.map((s) => api.stop(s.id).catch(() => {})));
  refreshSessions();
}

function showView(name) {
  for (const tab of document.querySelectorAll('.view-tab')) {
    if (tab.dataset.view === name) tab.setAttribute('aria-current', 'page'); else tab.removeAttribute('aria-current');
  }
  for (const view of ['sim', 'sessions', 'robots']) $(`view-${view}`).hidden = view !== name;
  sessionsView.setVisible(name === 'sessions');
  robotsView.setVisible(name === 'robots');
  if (name === 'sessions') refreshSessions();
  if (name === 'sim') { field.resize(); scheduleDraw(); }
}

// ---------------------------------------------------------------- events
$('plot-btn').addEventListener('click', plotPath);
$('end-btn').addEventListener('click', endRun);
$('pause-btn').addEventListener('click', pauseOrResume);
$('replay-btn').addEventListener('click', () => (run.replay ? stopReplay() : startReplay()));
$('scrub').addEventListener('input', (event) => {
  run.replay = null;
  $('replay-btn').textContent = 'Replay';
  const i = Number(event.target.value);
  setCursor(i >= store.length - 1 ? null : i);
});
$('fit-btn').addEventListener('click', () => { field.fit(); scheduleDraw(); });
$('csv-btn').addEventListener('click', exportCsv);
$('png-btn').addEventListener('click', exportPng);
$('json-btn').addEventListener('click', (e) => copy(e.currentTarget, JSON.stringify(form.read(), null, 2)));
$('curl-btn').addEventListener('click', (e) => copy(e.currentTarget, curlCommand(form.read(), api.token)));
$('token-button').addEventListener('click', askToken);
$('refresh-sessions').addEventListener('click', refreshSessions);
$('stop-all').addEventListener('click', stopAll);
$('refresh-robots').addEventListener('click', () => robotsView.refresh());
// The robot list is fetched when the choice is about to be made, not polled.
$('f-robot').addEventListener('focus', () => robotsView.refresh());
$('f-robot').addEventListener('pointerdown', () => robotsView.refresh());
// The run button says where the run goes. A robot runs in real time (the server refuses
// other rates for it), so choosing one sets the rate to 1x and disables the others.
$('f-robot').addEventListener('change', () => {
  const robot = $('f-robot').value;
  $('plot-btn').textContent = robot ? `Plot path on ${robot}` : 'Plot path';
  const rate = $('rate');
  if (robot) rate.value = '1';
  for (const option of rate.options) option.disabled = !!robot && option.value !== '1';
  rate.title = robot ? 'A robot runs in real time: 1×' : '';
});
for (const tab of document.querySelectorAll('.view-tab')) tab.addEventListener('click', () => showView(tab.dataset.view));
for (const radio of document.querySelectorAll('input[name=input-view]')) {
  radio.addEventListener('change', () => { if (radio.checked) setInputView(radio.value); });
}
document.addEventListener('keydown', (event) => {
  if (event.key === 'Enter' && (event.ctrlKey || event.metaKey)) { event.preventDefault(); plotPath(); }
});

// For the browser tests and for scripting from the console.
window.ddrive = { api, store, run, form, field, plots, robots: robotsView, dropStream: () => run.stream?.drop() };

form.load(DEFAULT_CONFIG);
if (!api.token) askToken();
loadCatalog();
startFleet();
robotsView.refresh();
scheduleDraw();
