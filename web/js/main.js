// The dashboard's wiring: the views, the controls and the one animation frame loop. What a
// run is and does lives in run.js, the timeline in timeline.js, run B in overlay.js, the
// fleet map and the alerts in fleetmap.js and alerts.js, the history in history.js, the
// scorecard in scorecard.js, the form's feasibility banner in feasibility.js.
// Incoming frames and summaries are only stored; everything is redrawn once per animation
// frame.

import { Api, ApiError, takeToken, storeToken } from './api.js';
import { FrameStore } from './store.js';
import { FleetStream } from './stream.js';
import { ConfigForm, DEFAULT_CONFIG } from './forms.js';
import { FieldView } from './field.js';
import { errorPlot, InputPlot, gainPlot, TimeAxis, ConvergencePlot } from './plots.js';
import { SessionsView, summarize } from './fleet.js';
import { FleetMap } from './fleetmap.js';
import { Alerts } from './alerts.js';
import { HistoryView } from './history.js';
import { download, storeCsv, plotsPng, curlCommand, copyText } from './export.js';
import { perf } from './perf.js';
import { FormCheck } from './check.js';
import { updateReadouts } from './readouts.js';
import { RobotsView } from './robots.js';
import { SoftwareStop } from './estop.js';
import { RunController } from './run.js';
import { Timeline } from './timeline.js';
import { Overlay } from './overlay.js';
import { ScorecardView } from './scorecard.js';
import { TuneView } from './tune.js';
import { mergePatch } from './patch.js';
import { FeasibilityBanner } from './feasibility.js';

const $ = (id) => document.getElementById(id);
// The views, in the order of their tabs; a view is shown by its tab and `view-NAME`.
const VIEWS = ['sim', 'sessions', 'robots', 'history', 'scorecard'];

const api = new Api(takeToken());
const store = new FrameStore();

// ---------------------------------------------------------------- the Simulation view
const form = new ConfigForm($('config-form'), {
  onChange: () => { updateScene(); syncInputViews(); formChecks(); scheduleDraw(); },
});
const field = new FieldView($('field'), {
  onWaypointsChange: (waypoints, { live }) => {
    form.setWaypoints(waypoints, { live });
    updateScene();
    if (!live) formChecks();
  },
  onCoords: (x, y) => { $('field-coords').textContent = `x ${x.toFixed(2)} m, y ${y.toFixed(2)} m`; },
});
field.requestRender = () => scheduleDraw();
const check = new FormCheck(api, form, field);
const feasibility = new FeasibilityBanner(api, form, {
  box: $('feasibility'), text: $('feasibility-text'), fix: $('feasibility-fix'),
}, { fix: () => form.setTimeScaling('auto') });
// The server's checks of the form as it is edited: its fields, and whether the robot can
// follow its trajectory.
function formChecks() {
  check.soon();
  feasibility.soon();
}
field.setStore(store);

// The time plots share one time axis; a cursor on one shows the instant on the others and on
// the main plot, a click there moves the timeline's cursor.
const timeAxis = new TimeAxis();
const plotHooks = {
  onHover: (t) => { field.setHoverTime(t); scheduleDraw(); },
  onPick: (t) => { if (controller.over()) timeline.seek(t); },
};
const plots = {
  error: errorPlot($('plot-error'), timeAxis, plotHooks),
  input: new InputPlot($('plot-input'), timeAxis, plotHooks),
  gain: gainPlot($('plot-gain'), timeAxis, plotHooks),
};
for (const p of Object.values(plots)) p.setStore(store);
timeAxis.onChange = (zoom) => {
  $('zoom-all').disabled = zoom === null;
  $('zoom-state').textContent = zoom ? `${zoom.min.toFixed(2)}–${zoom.max.toFixed(2)} s` : 'whole run';
};

const controller = new RunController({
  api, store, form, check,
  ui: {
    robot: () => $('f-robot').value,
    rate: () => $('rate').value,
    onReset: (config) => resetRun(config),
    onConfig: (config) => useRunConfig(config),
    onFrames: () => scheduleDraw(),
    onState: () => stateChanged(),
    onStatus: (status) => {
      const el = $('link-status');
      el.dataset.state = status;
      el.textContent = status;
    },
    onOpen: (id) => sessionsView.setOpen(id),
    showError: (error) => showError(error),
    showFormErrors: (problems, message) => form.showErrors(problems, message),
    robotsChanged: () => robotsView.refresh(),
  },
});
const { run } = controller;

const timeline = new Timeline(store, run, { scrub: $('scrub'), play: $('replay-btn'), rate: $('replay-rate') }, {
  onCursor: (index) => {
    field.setCursor(index);
    const t = index === null ? null : store.value('t', index);
    for (const p of Object.values(plots)) p.setMarker(t);
    scheduleDraw();
  },
});

const overlay = new Overlay({
  label: $('ab-label'), offset: $('ab-offset'), clear: $('ab-clear'), table: $('ab-table'), metrics: $('metrics'),
}, {
  onChange: (b) => {
    field.setOverlay(b);
    for (const p of Object.values(plots)) p.setOverlay(b);
    scheduleDraw();
  },
});

// ---------------------------------------------------------------- fleet, robots, history
const sessionsView = new SessionsView({
  body: $('sessions-body'),
  count: $('session-count'),
  scroller: $('sessions-scroll'),
  onOpen: (id) => openSession(id),
  onStop: (id) => api.stop(id).catch(showError),
  onDelete: (id) => {
    if (id === run.id) controller.detach();
    api.remove(id).then(refreshSessions, showError);
  },
});

const fleetMap = new FleetMap($('fleet-map'), $('fleet-tip'), {
  onOpen: (id) => openSession(id),
  requestDraw: () => scheduleDraw(),
});

const alerts = new Alerts({
  list: $('alerts'), none: $('alerts-none'), count: $('alert-count'), pill: $('alert-pill'),
  error: $('th-error'), saturation: $('th-saturation'), latency: $('th-latency'),
  twin: $('th-twin'),
}, {
  onOpenSession: (id) => openSession(id),
  onShowRobot: (id) => showRobot(id),
  onShowEstop: () => { showView('robots'); $('estop-release').focus(); },
  onChange: (ids) => fleetMap.setAlerted(ids),
});

const robotsView = new RobotsView(api, {
  box: $('robots-body'),
  options: { settle_time: $('cal-settle'), measure_time: $('cal-measure'), fit_points: $('cal-points') },
  onOpenSession: (id) => openSession(id),
  onTune: (id) => tuneForRobot(id),
  onList: (list) => {
    syncRobotSelect();
    alerts.setRobots(list, fleet?.seq ?? 0);
    historyView.addRobots(list.map((r) => String(r.id)));
  },
});
const softwareStop = new SoftwareStop(api, {
  banner: $('estop-banner'), pill: $('estop'), engage: $('estop-engage'), release: $('estop-release'), message: $('estop-message'),
}, {
  onChange: (engaged) => robotsView.setEstop(engaged),
  onError: (error) => showError(error),
});

const historyView = new HistoryView(api, {
  body: $('history-body'), status: $('history-status'), mode: $('h-mode'), plant: $('h-plant'), robot: $('h-robot'), refresh: $('refresh-history'),
}, {
  onOpen: (r) => { showView('sim'); timeline.stop(); controller.openRecord(r.id); },
  onOverlay: (r) => overlayRecord(r),
});

// The scorecard: a row opens as the run shown, two picked rows as A and B.
const scorecardView = new ScorecardView(api, {
  source: $('sc-source'), scenarios: $('sc-scenarios'), variants: $('sc-variants'),
  patchName: $('sc-patch-name'), patch: $('sc-patch'), patchError: $('sc-patch-error'),
  seeds: $('sc-seeds'), seedsError: $('sc-seeds-error'), run: $('sc-run'), cancel: $('sc-cancel'),
  progress: $('sc-progress'), progressText: $('sc-progress-text'), status: $('sc-status'), error: $('sc-error'),
  summary: $('sc-summary'), summaryBody: $('sc-summary-body'), rows: $('sc-rows'), rowsBody: $('sc-rows-body'),
  overlay: $('sc-overlay'), results: $('sc-results'),
}, {
  formConfig: () => form.read(),
  onOpen: (config, body, label) => showSimulated(config, body, label),
  onOverlay: (a, b) => {
    showSimulated(a.config, a.body, a.label);
    overlay.load(b.body.frames, b.body.metrics, b.config, b.label);
  },
  onError: (error) => showError(error),
  onLoaded: () => tuneView.loaded(),  // after a fetch: tuneView is built by then
  // A row's run comes back after its click: shown unless the run shown (or B) was asked for
  // anywhere since.
  claim: (what) => {
    const run = controller.claim();
    if (what !== 'overlay') return run;
    const b = overlay.claim();
    return () => run() && b();
  },
});

// The scorecard's Tune panel: its scenarios and seeds are the scorecard's; Apply to form merges
// the tuned variant (the base with the best patch) into the form's config.
const tuneView = new TuneView(api, {
  base: $('tune-base'), baseError: $('tune-base-error'), defaults: $('tune-defaults'),
  paramsBody: $('tune-params-body'), addParam: $('tune-add-param'), paramsError: $('tune-params-error'), paramsHint: $('tune-params-hint'),
  objectiveBody: $('tune-objective-body'), objectiveError: $('tune-objective-error'),
  evaluations: $('tune-evaluations'), evaluationsError: $('tune-evaluations-error'),
  seconds: $('tune-seconds'), secondsError: $('tune-seconds-error'),
  seed: $('tune-seed'), seedError: $('tune-seed-error'),
  validation: $('tune-validation'), validationError: $('tune-validation-error'),
  robust: $('tune-robust'), motorGain: $('tune-motor-gain'), motorGainError: $('tune-motor-gain-error'),
  latencySteps: $('tune-latency-steps'), latencyStepsError: $('tune-latency-steps-error'),
  run: $('tune-run'), cancel: $('tune-cancel'), progress: $('tune-progress'), progressText: $('tune-progress-text'),
  status: $('tune-status'), error: $('tune-error'), plotText: $('tune-plot-text'),
  results: $('tune-results'), summary: $('tune-summary'), summaryBody: $('tune-summary-body'),
  rowsHead: $('tune-rows-head'), rowsBody: $('tune-rows-body'), patch: $('tune-patch'), apply: $('tune-apply'),
  robot: $('tune-robot'), robotText: $('tune-robot-text'), robotClear: $('tune-robot-clear'),
}, {
  scorecard: scorecardView,
  plot: new ConvergencePlot($('tune-plot')),
  onApply: (variantPatch) => {
    form.load(mergePatch(form.read(), variantPatch));
    showView('sim');
    formChecks();
  },
  onError: (error) => showError(error),
});

// A batch run (POST /api/v1/simulate) shown as a run that is over, with a label for it.
function showSimulated(config, { frames, metrics }, label) {
  showView('sim');
  timeline.stop();
  controller.show(config, frames, metrics, 'finished', { id: null, session: null, label });
  formChecks();
}

// The Robots view's "Tune for this robot": the Scorecard view's Tune panel on its identified plant.
function tuneForRobot(id) {
  tuneView.setRobot(id);
  showView('scorecard');
  $('tune-title').scrollIntoView({ block: 'start' });
  $('tune-robot').focus({ preventScroll: true });
}

function openSession(id) {
  showView('sim');
  controller.openSession(id);
}

function showRobot(id) {
  showView('robots');
  robotsView.refresh().then(() => {
    const row = document.querySelector(`#robots-body tr[data-kind=robot][data-id="${CSS.escape(id)}"]`);
    row?.querySelector('button')?.focus();
    row?.classList.add('flash');
    setTimeout(() => row?.classList.remove('flash'), 1500);
  });
}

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
let currentView = 'sim';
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
  if (currentView !== 'sim') {
    fleetMap.draw();
    queueMicrotask(() => perf.frame(performance.now() - t0));
    return;
  }
  if (run.replay) timeline.step(t0);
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
  updateReadouts({ store, run, form, over: controller.over(), inputView: plots.input.view, overlay: overlay.active ? overlay : null });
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

// The main plot shows the form while no run is shown, and the run's config while one is.
function updateScene() {
  const shown = (controller.running() || run.record) && run.config;
  const config = shown ? run.config : form.read();
  field.setScene(sceneFrom(config, form.mode === 'path' && !shown));
}

// ---------------------------------------------------------------- the run shown
function resetRun(config) {
  timeline.stop();
  store.reset();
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
  plots.input.setOverlay(overlay.active ? overlay : null);
  scheduleDraw();
}

function stateChanged() {
  const state = run.state;
  $('end-btn').disabled = !controller.running();
  $('pause-btn').disabled = !(state === 'running' || state === 'paused');
  $('pause-btn').textContent = state === 'paused' ? 'Resume' : 'Pause';
  $('csv-btn').disabled = run.id === null && run.record === null;
  // MCAP comes from the server: a session's, or a stored run's (a batch run B is neither).
  $('mcap-btn').disabled = run.id === null && !(run.record && !run.record.label);
  $('session-label').textContent = run.record?.label ? run.record.label : run.record
    ? `run ${run.record.id} (session ${run.record.session}${run.robot ? ` on ${run.robot}` : ''})`
    : run.id ? `session ${run.id}${run.robot ? ` on ${run.robot}` : ''}` : '';
  updateScene();
  // A run that ended early (point or last waypoint reached, stopped) fills its time axes.
  if (controller.over() && store.length) {
    for (const p of Object.values(plots)) p.setDuration(store.value('t', store.length - 1));
  }
  scheduleDraw();
}

async function plotPath() {
  hideBanner();
  const button = $('plot-btn');
  button.disabled = true;
  try {
    await controller.plotPath();
  } finally {
    button.disabled = false;
  }
}

// ---------------------------------------------------------------- run B
// "This config again with a change": the form's config as a batch run.
async function simulateAsB() {
  const button = $('ab-simulate');
  button.disabled = true;
  form.clearErrors();
  const config = form.read();
  const holds = overlay.claim();
  try {
    const { frames, metrics } = await api.simulate(config);
    if (holds()) overlay.load(frames, metrics, config, 'the form, simulated');
  } catch (error) {
    if (!holds()) return;
    if (error instanceof ApiError && (error.status === 422 || error.status === 400)) form.showErrors(error.problems, error.message);
    else showError(error);
  } finally {
    button.disabled = false;
  }
}

async function overlayRecord(r) {
  const holds = overlay.claim();
  try {
    const frames = await api.runFrames(r.id);
    if (!holds()) return;
    overlay.load(frames, r.metrics, null, `run ${r.id} (session ${r.session})`);
    showView('sim');
  } catch (error) { if (holds()) showError(error); }
}

// ---------------------------------------------------------------- exports
async function exportCsv() {
  let text;
  if (run.id !== null) {
    try { text = await api.framesCsv(run.id); } catch { /* the page's frames below */ }
  }
  download(`ddrive-${run.record?.label ? 'simulated' : run.record ? `run-${run.record.id}` : `session-${run.id}`}.csv`, text ?? storeCsv(store), 'text/csv');
}

async function exportMcap() {
  const button = $('mcap-btn');
  button.disabled = true;
  try {
    const stored = run.id === null && run.record && !run.record.label;
    const blob = stored ? await api.runMcap(run.record.id) : await api.sessionMcap(run.id);
    download(`ddrive-${stored ? `run-${run.record.id}` : `session-${run.id}`}.mcap`, blob);
  } catch (error) {
    showError(error);
  } finally {
    stateChanged();
  }
}

async function exportPng() {
  const name = run.record?.label ? 'simulated' : run.record ? `run ${run.record.id}` : run.id ? `session ${run.id}` : '';
  const caption = name ? `ddrive ${name} (${run.config?.mode}), t = ${$('m-t').textContent}` : 'ddrive';
  const inputs = { unicycle: 'Inputs: V [m/s], ω [rad/s]', wheels: 'Inputs: ω_L, ω_R [rad/s]', commands: 'Inputs: wheel commands [counts], ±255 limits' };
  const blob = await plotsPng($('field'), [
    { canvas: plots.error.canvas(), title: 'Error: distance to the desired position [m]' },
    { canvas: plots.input.canvas(), title: `${inputs[plots.input.view]} (${plots.input.seriesLabels().join(', ')})` },
    { canvas: plots.gain.canvas(), title: `Gain ${plots.gain.seriesLabels().join(', ')}` },
  ], caption);
  download(`ddrive-${name ? name.replace(' ', '-') : 'plots'}.png`, blob, 'image/png');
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
    formChecks();
    hideBanner();
  } catch (error) {
    const unauthorized = error instanceof ApiError && error.status === 401;
    $('presets').textContent = unauthorized ? 'waiting for the access token' : 'unavailable';
    if (!unauthorized) showError(error);
  }
  updateScene();
  scheduleDraw();
}

// The presets: {name, title, description, config}.
function renderPresets(presets) {
  const box = $('presets');
  box.replaceChildren(...presets.map((p) => {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = p.title;
    b.dataset.preset = p.name;
    b.title = p.description;
    b.addEventListener('click', () => {
      for (const other of box.children) other.classList.toggle('loaded', other === b);
      // A run that is over gives way to the preset; a live one stays on screen.
      if ((run.id !== null || run.record) && !controller.running()) controller.detach();
      form.load(p.config);
      formChecks();
      syncInputViews();
      const commands = document.querySelector('input[name=input-view][value=commands]');
      if (p.config.constraints?.enabled && !commands.disabled) setInputView('commands');
      if (!controller.running()) { field.fit(); }
      updateScene();
      scheduleDraw();
    });
    return b;
  }));
}

let fleet = null;
// The fleet stream's lean map view; ?fleet_view=full in the page's URL takes the full
// summaries instead (the benchmark's peer, tests/web/fleet-perf.test.mjs).
const FLEET_VIEW = new URLSearchParams(window.location.search).get('fleet_view') === 'full' ? 'full' : 'map';
function startFleet() {
  fleet?.close();
  fleet = new FleetStream(api, {
    view: FLEET_VIEW,
    onFleet: (summaries, estop, seq) => {
      sessionsView.setAll(summaries);
      fleetMap.update(summaries);
      alerts.setSessions(summaries, seq);
      softwareStop.set(estop);
      alerts.setEstop(estop, seq);
    },
    onState: (event, seq) => {
      sessionsView.state(event);
      fleetMap.state(event);
      alerts.setSessions([...sessionsView.sessions.values()], seq);
    },
    onCreated: (summary, seq) => {
      sessionsView.created(summary);
      alerts.setSessions([...sessionsView.sessions.values()], seq);
    },
    onDeleted: (id, seq) => {
      sessionsView.deleted(id);
      fleetMap.deleted(id);
      alerts.setSessions([...sessionsView.sessions.values()], seq);
    },
    onEstop: (engaged, seq) => { softwareStop.set(engaged); alerts.setEstop(engaged, seq); },
    // Robots connecting or leaving, and calibration progress.
    onEvent: (event, seq) => {
      robotsView.event(event);
      if (event.event === 'robot_connected' || event.event === 'robot_disconnected') {
        alerts.robotEvent(String(event.robot), event.event === 'robot_connected', seq);
      }
    },
  });
}

async function refreshSessions() {
  try {
    const summaries = (await api.sessions()).map(summarize);
    sessionsView.setAll(summaries);
    alerts.setSessions(summaries, fleet?.seq ?? 0);
  } catch (error) { showError(error); }
}

async function stopAll() {
  const list = sessionsView.active();
  await Promise.all(list.map((s) => api.stop(s.id).catch(() => {})));
  refreshSessions();
}

function showView(name) {
  currentView = name;
  for (const tab of document.querySelectorAll('.view-tab')) {
    if (tab.dataset.view === name) tab.setAttribute('aria-current', 'page'); else tab.removeAttribute('aria-current');
  }
  for (const view of VIEWS) $(`view-${view}`).hidden = view !== name;
  // The fleet map and the alerts go with the Sessions and the Robots view.
  const slot = $(`fleet-slot-${name}`);
  if (slot && !slot.contains($('fleet-panel'))) slot.append($('fleet-panel'));
  fleetMap.setVisible(!!slot);
  sessionsView.setVisible(name === 'sessions');
  robotsView.setVisible(name === 'robots');
  historyView.setVisible(name === 'history');
  scorecardView.setVisible(name === 'scorecard');
  if (name === 'sessions') refreshSessions();
  if (name === 'sim') { field.resize(); scheduleDraw(); }
}

// ---------------------------------------------------------------- events
$('plot-btn').addEventListener('click', plotPath);
$('end-btn').addEventListener('click', () => controller.end());
$('pause-btn').addEventListener('click', () => controller.pauseOrResume());
$('fit-btn').addEventListener('click', () => { field.fit(); scheduleDraw(); });
$('csv-btn').addEventListener('click', exportCsv);
$('mcap-btn').addEventListener('click', exportMcap);
$('png-btn').addEventListener('click', exportPng);
$('json-btn').addEventListener('click', (e) => copy(e.currentTarget, JSON.stringify(form.read(), null, 2)));
$('curl-btn').addEventListener('click', (e) => copy(e.currentTarget, curlCommand(form.read(), api.token)));
$('ab-simulate').addEventListener('click', simulateAsB);
$('zoom-in').addEventListener('click', () => timeAxis.zoomBy(0.5, run.cursor === null ? null : store.value('t', run.cursor)));
$('zoom-out').addEventListener('click', () => timeAxis.zoomBy(2, run.cursor === null ? null : store.value('t', run.cursor)));
$('zoom-all').addEventListener('click', () => timeAxis.reset());
$('token-button').addEventListener('click', askToken);
$('alert-pill').addEventListener('click', () => { showView('sessions'); $('alerts-title').focus(); });
$('refresh-sessions').addEventListener('click', refreshSessions);
$('stop-all').addEventListener('click', stopAll);
$('refresh-robots').addEventListener('click', () => robotsView.refresh());
$('map-ended').addEventListener('change', (e) => fleetMap.setShowEnded(e.target.checked));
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

// Whether the view shown has drawn everything the page holds: no animation frame asked for
// and, in the Simulation view, no time plot behind its frames (the budget leaves some to later
// frames). Canvases and readouts read after this are those of the state now.
function drawn() {
  return !rafPending && (currentView !== 'sim' || !timePlots.some((p) => p.stale()));
}

// For the browser tests and for scripting from the console.
window.ddrive = {
  api, store, run, form, field, plots, timeAxis, overlay, fleetMap, alerts, history: historyView,
  robots: robotsView, controller, timeline, scorecard: scorecardView, tune: tuneView, feasibility, check, drawn,
  dropStream: () => run.stream?.drop(),
  fleetView: () => fleet?.view,
};

form.load(DEFAULT_CONFIG);
if (!api.token) askToken();
loadCatalog();
startFleet();
robotsView.refresh();
stateChanged();
timeAxis.onChange(null);
scheduleDraw();
