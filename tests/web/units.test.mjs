// The dashboard's pure modules, in Node: the frame store, the plot decimation, the stream
// message decoding, the seeds as typed, the robots' link state between listings and events,
// which of several runs asked for shows, and the Tune panel's document and where a pointer
// into it is shown.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { FrameStore } from '../../web/js/store.js';
import { Decimator } from '../../web/js/decimate.js';
import { decodeSessionMessage } from '../../web/js/stream.js';
import { parseSeeds } from '../../web/js/scorecard.js';
import { RobotsView } from '../../web/js/robots.js';
import { RunController } from '../../web/js/run.js';
import { Overlay } from '../../web/js/overlay.js';
import { parameterRow, readParameter, tuneDocument, problemTarget, parseSeedList, DOCUMENTED_PARAMETERS } from '../../web/js/tune.js';

function frame(step, extra = {}) {
  return {
    step, t: step * 0.05, x: Math.sin(step / 10), y: 0, theta: 0, x_ref: 0, y_ref: 0, theta_ref: 0,
    error: Math.abs(Math.sin(step / 7)), v: 0.3, omega: Math.cos(step / 13), omega_left: 1, omega_right: 2,
    cmd_left: 0, cmd_right: 0, saturated: false, waypoint: -1, k: [[1, 2, 3], [4, 5, 6]], spectral_radius: 0.9, ...extra,
  };
}

// API calls answered by hand: each call waits in `pending` until reply() (or its reject).
function handAnswers() {
  const pending = [];
  const answer = (what) => new Promise((resolve, reject) => pending.push({ what, resolve, reject }));
  const reply = async (what, body) => {
    const i = pending.findIndex((p) => p.what === what);
    pending.splice(i, 1)[0].resolve(body);
    await new Promise((resolve) => setTimeout(resolve, 0));
  };
  return { pending, answer, reply };
}

// GET /api/v1/runs/{id} of a finished run.
function record(id) {
  return { id, session: `s${id}`, config: { duration: 1 }, metrics: {}, state: 'finished', robot: null };
}

test('the store keeps frames column by column and grows', () => {
  const store = new FrameStore();
  for (let i = 0; i < 3000; i++) store.push(frame(i, { saturated: i % 10 === 0 }));
  assert.equal(store.length, 3000);
  assert.equal(store.saturatedCount, 300);
  assert.equal(store.value('k23', 5), 6);
  assert.equal(store.value('k12', 5), 2);
  assert.equal(store.col('t').length, 3000);
  assert.equal(store.indexAt(10.02), 200);
  assert.equal(store.indexAt(-1), 0);
  assert.equal(store.frame(10).saturated, true);
  const v = store.version;
  store.reset();
  assert.equal(store.length, 0);
  assert.ok(store.version > v);
});

test('decimation hands over the raw columns within the budget', () => {
  const store = new FrameStore();
  for (let i = 0; i < 100; i++) store.push(frame(i));
  const data = new Decimator(['error'], 2000).data(store);
  assert.equal(data[0].length, 100);
  assert.equal(data[0].buffer, store.cols.t.buffer, 'views, not copies');
});

test('decimation keeps every extreme, is bounded, and grows incrementally like a rebuild', () => {
  const store = new FrameStore();
  const live = new Decimator(['error', 'omega'], 400);
  for (let i = 0; i < 50000; i++) {
    store.push(frame(i, i === 31337 ? { error: 99, omega: -99 } : {}));
    if (i % 997 === 0) live.data(store);
  }
  const incremental = live.data(store);
  const rebuilt = new Decimator(['error', 'omega'], 400).data(store);
  assert.ok(incremental[0].length <= 400 * 2, `bounded: ${incremental[0].length}`);
  assert.deepEqual(Array.from(incremental[0]), Array.from(rebuilt[0]));
  assert.deepEqual(Array.from(incremental[1]), Array.from(rebuilt[1]));
  assert.equal(Math.max(...incremental[1]), 99, 'the peak survives');
  assert.equal(Math.min(...incremental[2]), -99, 'the trough survives');
  for (let i = 1; i < incremental[0].length; i++) assert.ok(incremental[0][i] > incremental[0][i - 1], 'time ascends');
  assert.equal(incremental[0][0], 0);
  assert.equal(incremental[0].at(-1), store.value('t', store.length - 1), 'the last frame is shown');
});

test('stream messages decode from the server envelopes', () => {
  const hello = decodeSessionMessage({ type: 'hello', session: { id: 'a', state: 'running', step: 2 }, config: { mode: 'path' }, frames: [frame(0), frame(1)] });
  assert.equal(hello.history, true);
  assert.equal(hello.state, 'running');
  assert.equal(hello.step, 2);
  assert.equal(hello.frames.length, 2);
  assert.equal(hello.config.mode, 'path');
  const f = decodeSessionMessage({ type: 'frame', frame: frame(7) });
  assert.equal(f.frames[0].step, 7);
  assert.equal(f.history, false);
  const s = decodeSessionMessage({ type: 'state', id: 'a', state: 'finished', step: 400, metrics: { mean_error: 0.1 } });
  assert.equal(s.state, 'finished');
  assert.equal(s.step, 400);
  assert.equal(s.metrics.mean_error, 0.1);
  assert.equal(decodeSessionMessage({ type: 'deleted', id: 'a' }).state, 'deleted');
  assert.equal(decodeSessionMessage({ type: 'error', status: 409, detail: 'no' }).error.status, 409);
});

test('stride decimation keeps about a sample per bucket, the latest included, incrementally', () => {
  const store = new FrameStore();
  const live = new Decimator(['k11', 'spectral_radius'], 300, 'stride');
  for (let i = 0; i < 20000; i++) {
    store.push(frame(i));
    if (i % 1013 === 0) live.data(store);
  }
  const incremental = live.data(store);
  const rebuilt = new Decimator(['k11', 'spectral_radius'], 300, 'stride').data(store);
  assert.deepEqual(Array.from(incremental[0]), Array.from(rebuilt[0]));
  assert.ok(incremental[0].length <= 301, `bounded: ${incremental[0].length}`);
  assert.equal(incremental[0][0], 0);
  assert.equal(incremental[0].at(-1), store.value('t', store.length - 1));
  live.setBudget(600);
  assert.ok(live.data(store)[0].length > incremental[0].length, 'a wider plot gets more points');
});

// A stand-in for the browser's WebSocket: the test plays the server's messages.
class FakeSocket {
  static last = null;
  static OPEN = 1;
  constructor(url) {
    this.url = url;
    this.readyState = 0;
    FakeSocket.last = this;
    queueMicrotask(() => { this.readyState = 1; this.onopen?.(); });
  }
  serve(message) { this.onmessage?.({ data: JSON.stringify(message) }); }
  send() {}
  close(code = 1000) { this.readyState = 3; this.onclose?.({ code }); }
}

test('a session stream fills dropped steps from REST, before it passes the end of the run on', async () => {
  globalThis.WebSocket = FakeSocket;
  const { SessionStream } = await import('../../web/js/stream.js');
  const asked = [];
  const api = {
    wsUrl: (p) => `ws://test${p}`,
    frames: async (id, { from, to }) => {
      asked.push([from, to]);
      return Array.from({ length: to - from }, (_, k) => frame(from + k));
    },
  };
  const got = [];
  const states = [];
  let resets = 0;
  const stream = new SessionStream(api, 's1', {
    onReset: () => { resets += 1; got.length = 0; },
    onFrames: (frames) => { for (const f of frames) got.push(f.step); },
    onState: (state) => states.push([state, got.length]),
  });
  await new Promise((r) => setTimeout(r, 0));
  const ws = FakeSocket.last;
  ws.serve({ type: 'hello', session: { id: 's1', state: 'running', step: 3 }, config: {}, frames: [frame(0), frame(1), frame(2)] });
  ws.serve({ type: 'frame', frame: frame(3) });
  ws.serve({ type: 'frame', frame: frame(7) });  // 4..6 were dropped
  ws.serve({ type: 'frame', frame: frame(8) });
  ws.serve({ type: 'frame', frame: frame(8) });  // a duplicate
  // 9..11 dropped at the very end: only the state's step tells.
  ws.serve({ type: 'state', id: 's1', state: 'finished', step: 12 });
  await new Promise((r) => setTimeout(r, 10));
  assert.equal(resets, 1);
  assert.deepEqual(got, Array.from({ length: 12 }, (_, i) => i), 'every step once, in order');
  assert.deepEqual(asked, [[4, 7], [9, 12]]);
  assert.deepEqual(states.at(-1), ['finished', 12], 'the end is passed on once the frames are in');

  // A new connection replays the run: the stream starts over from its hello.
  ws.close(4000);
  await new Promise((r) => setTimeout(r, 300));
  const again = FakeSocket.last;
  assert.notEqual(again, ws, 'reconnected');
  again.serve({ type: 'hello', session: { id: 's1', state: 'finished', step: 2 }, config: {}, frames: [frame(0), frame(1)] });
  assert.equal(resets, 2);
  assert.deepEqual(got, [0, 1]);
  stream.close();
});

test('seeds as typed: whole numbers of 0 or more, separated by commas or spaces', () => {
  assert.deepEqual(parseSeeds('1, 2 3'), [1, 2, 3]);
  assert.deepEqual(parseSeeds(' 0 '), [0]);
  for (const bad of ['', '1.5', '-1', 'a', '1,,x']) assert.equal(parseSeeds(bad), null, bad);
});

test('a robot listing asked before a link event does not undo it; one more listing is asked after it', async () => {
  // GET /api/v1/robots answered by hand, in the order the test says.
  const asked = [];
  // Whether r1 has an identification (GET .../identification) is asked too, and never answered.
  const api = { robots: () => new Promise((resolve) => asked.push(resolve)), get: () => new Promise(() => {}) };
  const lists = [];
  const view = new RobotsView(api, { box: { addEventListener() {} }, onList: (list) => lists.push(list.map((r) => [r.id, r.connected])) });
  view.render = () => {};  // no DOM here: the state is what is under test
  const settle = () => new Promise((resolve) => setTimeout(resolve, 0));
  const robot = (connected) => ({ robots: [{ id: 'r1', connected, driver: null }] });

  view.refresh();                                           // listing 1 asked: the robot is there
  assert.equal(asked.length, 1);
  view.event({ event: 'robot_disconnected', robot: 'r1' }); // then the link drops
  assert.equal(asked.length, 1, 'one listing in flight at a time');
  asked[0](robot(true));                                    // listing 1 answers from before the drop
  await settle();
  assert.deepEqual(lists.at(-1), [['r1', false]], 'the event is newer than listing 1');
  assert.equal(view.robots.get('r1').connected, false);
  assert.equal(asked.length, 2, 'listing 2 asked after listing 1 came back');
  asked[1](robot(false));
  await settle();
  assert.deepEqual(lists.at(-1), [['r1', false]]);
  assert.equal(asked.length, 2, 'asked again once, not on every listing');

  // A listing asked after the event is the truth, whatever it says (a reconnect not yet heard).
  view.refresh();
  asked[2](robot(true));
  await settle();
  assert.deepEqual(lists.at(-1), [['r1', true]]);
  assert.equal(view.linkEvents.size, 0);
});

test('of runs opened one after the other, the last one asked for shows, whatever order the answers come in', async () => {
  // GET /api/v1/runs/{id}, .../frames and /api/v1/sessions/{id} answered by hand.
  const { pending, answer, reply } = handAnswers();
  const api = {
    run: (id) => answer(`run ${id}`), runFrames: (id) => answer(`frames ${id}`), session: (id) => answer(`session ${id}`),
    wsUrl: (path) => `ws://127.0.0.1${path}`,
  };
  const shown = [];
  const errors = [];
  const store = new FrameStore();
  const controller = new RunController({
    api,
    store,
    form: { load() {}, clearErrors() {} },
    check: { clearPreview() {} },
    ui: {
      onOpen() {}, onReset: () => store.reset(), onConfig() {}, onFrames() {}, onState() {}, onStatus() {},
      showError: (error) => errors.push(error.message),
    },
  });
  controller.ui.onState = () => shown.push(controller.run.record?.id ?? controller.run.id);

  controller.openRecord(1);  // asked first, answered last
  controller.openRecord(2);
  await reply('run 2', record(2));
  await reply('frames 2', [frame(0), frame(1)]);
  assert.equal(controller.run.record.id, 2);
  await reply('run 1', record(1));
  await reply('frames 1', [frame(0)]);
  assert.equal(controller.run.record.id, 2, 'the older answer is dropped');
  assert.equal(store.length, 2, 'with its frames');
  assert.deepEqual(shown, [2]);

  // A session asked for, then a recorded run: the session's late answer opens no stream.
  const saved = globalThis.WebSocket;
  globalThis.WebSocket = class { close() {} };  // below the layer under test: never connects
  controller.openSession('7');
  controller.openRecord(3);
  await reply('run 3', record(3));
  await reply('frames 3', [frame(0)]);
  await reply('session 7', { config: { duration: 1 }, state: 'running', robot: null });
  assert.equal(controller.run.record.id, 3);
  assert.equal(controller.run.stream, null);
  // Nor does an older request's failure speak over the newer one.
  controller.openRecord(4);
  controller.detach();  // then the user leaves the run (a preset loaded)
  pending.find((p) => p.what === 'run 4').reject(new Error('gone'));
  await new Promise((resolve) => setTimeout(resolve, 0));
  assert.deepEqual(errors, []);
  assert.equal(controller.run.record, null);
  globalThis.WebSocket = saved;
});

test('Plot path gives way to a run opened while its session is created, and deletes that session', async () => {
  // POST /api/v1/sessions, GET /api/v1/runs/{id} and .../frames answered by hand.
  const { pending, answer, reply } = handAnswers();
  const removed = [];
  const started = [];
  const errors = [];
  const api = {
    createSession: () => answer('create'),
    run: (id) => answer(`run ${id}`), runFrames: (id) => answer(`frames ${id}`),
    start: (id) => { started.push(id); return Promise.resolve(); },
    remove: (id) => { removed.push(id); return Promise.resolve(); },
    wsUrl: (path) => `ws://127.0.0.1${path}`,
  };
  const store = new FrameStore();
  const controller = new RunController({
    api,
    store,
    form: { load() {}, clearErrors() {}, read: () => ({ duration: 1 }) },
    check: { pending: false, shows: () => true, clearPreview() {} },
    ui: {
      onOpen() {}, onReset: () => store.reset(), onConfig() {}, onFrames() {}, onState() {}, onStatus() {},
      robot: () => null, rate: () => 1, robotsChanged() {},
      showError: (error) => errors.push(error.message), showFormErrors: (problems) => errors.push(problems),
    },
  });

  const plotting = controller.plotPath();
  controller.openRecord(5);  // clicked while the session is being created
  await reply('run 5', record(5));
  await reply('frames 5', [frame(0), frame(1)]);
  await reply('create', { id: 's9' });
  await plotting;
  assert.equal(controller.run.record.id, 5, 'the run opened after the click stays');
  assert.equal(controller.run.stream, null, 'no stream to the new session');
  assert.equal(store.length, 2);
  assert.deepEqual(started, [], 'nor is it started');
  assert.deepEqual(removed, ['s9'], 'it is deleted');

  // Nor does its failure speak over the run shown.
  const failing = controller.plotPath();
  controller.openRecord(6);
  pending.find((p) => p.what === 'create').reject(new Error('too many sessions'));
  await failing;
  assert.deepEqual(errors, []);
});

test('run B: a request that a newer one or Clear B came after does not hold', () => {
  const el = () => ({ addEventListener() {}, toggleAttribute() {}, textContent: '', disabled: false, hidden: false });
  const overlay = new Overlay({ label: el(), offset: el(), clear: el(), table: el(), metrics: el() }, { onChange() {} });
  const first = overlay.claim();
  assert.equal(first(), true);
  const second = overlay.claim();
  assert.equal(first(), false, 'a newer request for B');
  assert.equal(second(), true);
  overlay.load([frame(0), frame(1)], {}, null, 'B');
  assert.equal(second(), true, 'loading B is its answer, not a new request');
  overlay.clear();
  assert.equal(second(), false, 'Clear B came after it');
});

test('a tune parameter goes to its table row and back; tied pointers are comma-separated', () => {
  // Every documented default survives the round trip as the server reads it.
  for (const p of DOCUMENTED_PARAMETERS) assert.deepEqual(readParameter(parameterRow(p)), p);
  assert.deepEqual(parameterRow({ pointer: ['/lqr/q/0', '/lqr/q/1'], range: [0.1, 100], scale: 'log' }),
    { pointer: '/lqr/q/0, /lqr/q/1', lo: '0.1', hi: '100', scale: 'log' });
  // Spaces or commas tie; an empty bound goes as null, so the server names it by pointer.
  assert.deepEqual(readParameter({ pointer: ' /lqr/r/0  /lqr/r/1 ', lo: '', hi: '3', scale: 'linear' }),
    { pointer: ['/lqr/r/0', '/lqr/r/1'], range: [null, 3], scale: 'linear' });
});

test('a tune document leaves to the server what the panel leaves to it', () => {
  const scenarios = [{ name: 'a', config: {} }];
  const objective = { figures: { rms_error: 1 }, constraints: {} };
  const minimal = tuneDocument({ scenarios, seeds: [1], base: {}, parameters: null, objective, budget: { evaluations: 20, seconds: 60 }, seed: 1, validationSeeds: [], robust: null });
  assert.deepEqual(minimal, { suite: { scenarios, seeds: [1] }, base: {}, objective, budget: { evaluations: 20, seconds: 60 }, seed: 1 });
  const full = tuneDocument({ scenarios, seeds: [1, 2], base: { lqr: { integral: { q: [2, 2] } } }, parameters: [{ pointer: '/lqr/q/2', range: [1, 10], scale: 'log' }],
    objective, budget: { evaluations: 5, seconds: 1 }, seed: 7, validationSeeds: [3], robust: { motor_gain: 0.1, latency_steps: 1 } });
  assert.deepEqual(full.parameters, [{ pointer: '/lqr/q/2', range: [1, 10], scale: 'log' }]);
  assert.deepEqual(full.validation_seeds, [3]);
  assert.deepEqual(full.robust, { motor_gain: 0.1, latency_steps: 1 });
});

test('a pointer into the tune document names the panel\'s field', () => {
  assert.deepEqual(problemTarget('/parameters/0/range/0'), { field: 'parameter', index: 0, part: 'lo' });
  assert.deepEqual(problemTarget('/parameters/2/range/1'), { field: 'parameter', index: 2, part: 'hi' });
  assert.deepEqual(problemTarget('/parameters/1/range'), { field: 'parameter', index: 1, part: 'lo' });
  assert.deepEqual(problemTarget('/parameters/1/pointer/1'), { field: 'parameter', index: 1, part: 'pointer' });
  assert.deepEqual(problemTarget('/parameters/3/scale'), { field: 'parameter', index: 3, part: 'scale' });
  assert.deepEqual(problemTarget('/parameters'), { field: 'parameters' });
  assert.deepEqual(problemTarget('/objective/figures/no_such'), { field: 'weight', figure: 'no_such' });
  assert.deepEqual(problemTarget('/objective/constraints/smoothness/max_ratio'), { field: 'bound', figure: 'smoothness' });
  assert.deepEqual(problemTarget('/objective/figures'), { field: 'objective' });
  assert.deepEqual(problemTarget('/budget/evaluations'), { field: 'evaluations' });
  assert.deepEqual(problemTarget('/budget/seconds'), { field: 'seconds' });
  assert.deepEqual(problemTarget('/validation_seeds/0'), { field: 'validation' });
  assert.deepEqual(problemTarget('/robust/latency_steps'), { field: 'latency_steps' });
  assert.deepEqual(problemTarget('/suite/seeds/1'), { field: 'seeds' });
  assert.deepEqual(problemTarget('/base/lqr/q'), { field: 'base' });
  assert.equal(problemTarget(''), null);
  assert.equal(problemTarget('/search/global'), null);
});

test('validation seeds as typed: none is the server\'s default, a bad one refuses', () => {
  assert.deepEqual(parseSeedList(''), []);
  assert.deepEqual(parseSeedList('3, 4 5'), [3, 4, 5]);
  assert.equal(parseSeedList('3, -1'), null);
  assert.equal(parseSeedList('x'), null);
});

test('alerts: the twin diverges above the user\'s threshold, only while the run is live', async () => {
  const { alertsFor, DEFAULT_THRESHOLDS } = await import('../../web/js/alerts.js');
  const { summarize, summarizeColumns } = await import('../../web/js/fleet.js');
  assert.equal(DEFAULT_THRESHOLDS.twin, 0.03);
  const frame = { t: 3, x: 0, y: 0, theta: 0, error: 0.01, twin_error: 0.045 };
  const running = summarize({ id: 's1', state: 'running', robot: 'emu-1', frame, link: null });
  assert.equal(running.twinError, 0.045);
  const [alert] = alertsFor([running], new Map(), false, DEFAULT_THRESHOLDS);
  assert.equal(alert.kind, 'twin');
  assert.equal(alert.session, 's1');
  assert.equal(alert.robot, 'emu-1');
  assert.match(alert.text, /twin diverges on emu-1, twin_error 0\.045 m, above 0\.030 m/);
  // Below the threshold, without a twin, or once the run has ended: nothing.
  assert.equal(alertsFor([running], new Map(), false, { ...DEFAULT_THRESHOLDS, twin: 0.05 }).length, 0);
  const noTwin = summarize({ id: 's2', state: 'running', frame: { ...frame, twin_error: undefined } });
  assert.equal(noTwin.twinError, null);
  assert.equal(alertsFor([noTwin], new Map(), false, DEFAULT_THRESHOLDS).length, 0);
  assert.equal(alertsFor([{ ...running, state: 'finished' }], new Map(), false, DEFAULT_THRESHOLDS).length, 0);
  // The map view's column says the same.
  const columns = {
    id: ['s1'], mode: ['trajectory'], state: ['running'], plant: ['robot'], robot: ['emu-1'], step: [60],
    t: [3], error: [0.01], twin_error: [0.045], x: [0], y: [0], theta: [0],
    saturated_fraction: [0], saturated_recent: [0], link: [null], stop_reason: [null],
  };
  assert.equal(summarizeColumns(columns)[0].twinError, 0.045);
  assert.equal(alertsFor(summarizeColumns(columns), new Map(), false, DEFAULT_THRESHOLDS)[0].kind, 'twin');
});
