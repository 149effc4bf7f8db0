// The dashboard's wiring: the views and the controls. What a run is and does lives in run.js,
// the animation-frame loop in frame-loop.js, the main plot's scene in scene.js, the timeline in
// timeline.js, run B in overlay.js, the fleet stream's fan-out in fleet-feed.js, the fleet map
// and the alerts in fleetmap.js and alerts.js, the history in history.js, the scorecard in
// scorecard.js, the form's feasibility banner in feasibility.js, the robot choice in
// robot-select.js, the exports of the run shown in run-export.js.

import { Api, ApiError, takeToken, storeToken } from './api.js';
import { FrameStore } from './store.js';
import { ConfigForm, DEFAULT_CONFIG } from './forms.js';
import { FieldView } from './field.js';
import { errorPlot, InputPlot, gainPlot, TimeAxis, ConvergencePlot } from './plots.js';
import { SessionsView, summarize } from './fleet.js';
import { FleetMap } from './fleetmap.js';
import { Alerts } from './alerts.js';
import { HistoryView } from './history.js';
import { curlCommand } from './export.js';
import { FormCheck } from './check.js';
import { updateReadouts } from './readouts.js';
import { RobotsView } from './robots.js';
import { SoftwareStop } from './estop.js';
import { RunController } from './run.js';
import { Timeline } from './timeline.js';
import { Overlay } from './overlay.js';
import { ScorecardView } from './scorecard.js';
import { TuneView } from './tune.js';
import { FeasibilityBanner } from './feasibility.js';
import { FrameLoop } from './frame-loop.js';
import { shownScene } from './scene.js';
import { openFleetFeed } from './fleet-feed.js';
import { syncRobotSelect, wireRobotSelect } from './robot-select.js';
import { RunExport, copy } from './run-export.js';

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
    syncRobotSelect(robotsView, run.id);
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
  // The server merges (POST /api/v1/config/merge, the scorecard's merge with its motor-field
  // rule); the form's fields it does not touch come back as typed (a robot's name for its plant).
  onApply: async (variantPatch) => {
    const { config } = await api.mergeConfig(form.read(), variantPatch);
    form.load(config);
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

// ---------------------------------------------------------------- drawing, the scene
const frameLoop = new FrameLoop({
  run, field, plots: Object.values(plots), timeline, fleetMap,
  readouts: () => updateReadouts({ store, run, form, over: controller.over(), inputView: plots.input.view, overlay: overlay.active ? overlay : null }),
});
function scheduleDraw() { frameLoop.schedule(); }

function updateScene() { field.setScene(shownScene(controller, form)); }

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
const runExport = new RunExport({ api, run, store, plots }, {
  onError: (error) => showError(error),
  onDone: () => stateChanged(),
});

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
function startFleet() {
  fleet?.close();
  fleet = openFleetFeed(api, { sessionsView, fleetMap, alerts, softwareStop, robotsView });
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
  frameLoop.view = name;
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
$('csv-btn').addEventListener('click', () => runExport.csv());
$('mcap-btn').addEventListener('click', () => runExport.mcap());
$('png-btn').addEventListener('click', () => runExport.png());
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
wireRobotSelect(robotsView);
for (const tab of document.querySelectorAll('.view-tab')) tab.addEventListener('click', () => showView(tab.dataset.view));
for (const radio of document.querySelectorAll('input[name=input-view]')) {
  radio.addEventListener('change', () => { if (radio.checked) setInputView(radio.value); });
}
document.addEventListener('keydown', (event) => {
  if (event.key === 'Enter' && (event.ctrlKey || event.metaKey)) { event.preventDefault(); plotPath(); }
});

// For the browser tests and for scripting from the console.
window.ddrive = {
  api, store, run, form, field, plots, timeAxis, overlay, fleetMap, alerts, history: historyView,
  robots: robotsView, controller, timeline, scorecard: scorecardView, tune: tuneView, feasibility, check,
  drawn: () => frameLoop.drawn(),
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
