// The contract cases: one table, in the order they run. Each names the operation (its
// operationId in api/openapi.yaml, the route's name in the server's table), the status it
// expects and why, and builds its request from the context (context.mjs):
//
//   { op, status, why,
//     request: async (c) => ({ params, query, body, headers, token }),  // all optional
//     check: async (response, c) => {},  // more than the schema, when the case says more
//     talk: async (c, stream) => {},      // WebSocket operations: what to do once upgraded
//     upgrade: true }                     // a WebSocket upgrade the server must refuse
//
// The runner validates every response (status declared, media type declared, body against the
// schema, declared headers present) and every WebSocket message against the spec. Responses
// every route shares are generated, not listed: 401 without the token, 413 above the body
// limit, 429 above the rate limit, and 405 for each path. A route with no case here, or a
// status the spec declares that no case produces, fails the test.
//
// Adding a route: add its operation to api/openapi.yaml (operationId = the route's name) and
// its cases here, one per declared status.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import { LONG, QUICK_CALIBRATION, SHORT } from './context.mjs';
import { TOKEN, eventually } from './server.mjs';
import { specFile } from './spec.mjs';

const NONE = 'no-such-id';

// Starts an identification job on the emulated robot; aborted after the case if still running.
async function startIdentification(c, options = { duration: 20 }) {
  await c.ok('POST', `/api/v1/robots/${c.emu}/identification`, options);
  c.later(async () => {
    await c.api('DELETE', `/api/v1/robots/${c.emu}/identification/job`);
    await identificationEnded(c);
  });
}

async function identificationEnded(c, timeout = 60000) {
  return eventually(async () => {
    const { json } = await c.api('GET', `/api/v1/robots/${c.emu}/identification/job`);
    return json && (json.state === 'done' || json.state === 'failed') ? json : null;
  }, timeout, `the identification job of ${c.emu} to end`);
}
let previousKey;  // robot_key_create 200: the key the new one replaces
const MALFORMED = '{"duration": ';
const PER_WHEEL = { slope: 12.5, deadband: 90 };
const HAND_CALIBRATION = {
  left: { forward: PER_WHEEL, reverse: PER_WHEEL },
  right: { forward: { slope: 13, deadband: 95 }, reverse: { slope: 13, deadband: 95 } },
};

// The realistic plant: a lagging, late, noisy robot measured by odometry from coarse encoders.
const REALISTIC = { motor_lag: 0.05, latency: 0.02, encoder_ticks: 360, motor_gain: [1.02, 0.98],
  wheel_speed_noise: 0.05, seed: 7 };
// A small scorecard suite: a trajectory on the report's plant and the realistic one, two variants.
const SUITE = {
  scenarios: [{ name: 'figure-8', config: { duration: 1 } }, { name: 'realistic', config: { duration: 1, plant: { motor_lag: 0.05 } } }],
  variants: [{ name: 'report' }, { name: 'Q x10', patch: { lqr: { q: [10, 10, 1] } } }],
  seeds: [1, 2],
};
// A small tune: the suite's scenarios, one weight, three evaluations.
const TUNE = {
  suite: { scenarios: SUITE.scenarios, seeds: [1, 2] },
  parameters: [{ pointer: ['/lqr/q/0', '/lqr/q/1'], range: [0.1, 10], scale: 'log' }],
  objective: { figures: { mean_error_after_2s: 1 } },
  budget: { evaluations: 3 },
};
// Starts a tune once the one before has ended (one runs at a time); its id.
const startTune = async (c, body) => {
  let id;
  await eventually(async () => {
    const started = await c.api('POST', '/api/v1/tune/jobs', { body });
    id = started.json?.id;
    return started.status === 202;
  }, 30000, 'a tune to start');
  return id;
};
// The CSV columns of frame fields: the gain as its six entries.
const csvColumns = (fields) => fields.flatMap((f) => (f === 'k' ? ['k11', 'k12', 'k13', 'k21', 'k22', 'k23'] : [f]));

const hasProblemAt = (pointer) => (response) => assert.equal(response.json.pointer, pointer, response.text);

export const cases = [
  // ---- server --------------------------------------------------------------------------
  { op: 'healthz', status: 200, why: 'no token needed', request: async () => ({ token: false }) },
  { op: 'healthz', status: 421, why: 'a Host header naming another server',
    request: async () => ({ token: false, headers: { Host: 'elsewhere.example' } }) },
  { op: 'metrics', status: 200, why: 'Prometheus text with the route table',
    check: async (r) => assert.match(r.text, /^ddrive_http_route_info\{route="session_get",method="GET",path="\/api\/v1\/sessions\/\{id\}"\} 1$/m) },
  { op: 'openapi', status: 200, why: 'the document this test reads',
    check: async (r) => assert.equal(r.text, fs.readFileSync(specFile, 'utf8')) },

  // ---- sessions ------------------------------------------------------------------------
  { op: 'sessions_list', status: 200, why: 'a created and a running session',
    request: async (c) => { await c.session('created'); await c.session('running'); return {}; },
    check: async (r) => assert.ok(r.json.sessions.length >= 2) },
  { op: 'sessions_create', status: 201, why: 'a preset\'s full config',
    request: async (c) => ({ body: (await c.ok('GET', '/api/v1/presets')).presets[0].config }),
    check: async (r, c) => {
      c.sessions.add(r.json.id);
      assert.equal(r.headers.get('location'), `/api/v1/sessions/${r.json.id}`);
    } },
  { op: 'sessions_create', status: 201, why: 'an empty object takes every default',
    request: async () => ({ body: {} }),
    check: async (r, c) => {
      c.sessions.add(r.json.id);
      assert.equal(r.json.state, 'created');
      assert.equal(r.json.frame, null);
    } },
  { op: 'sessions_create', status: 201, why: 'the realistic plant, echoed with every field',
    request: async () => ({ body: { plant: { motor_lag: 0.1, pose_source: 'external', pose_noise: [0.01, 0.02] } } }),
    check: async (r, c) => {
      c.sessions.add(r.json.id);
      assert.equal(r.json.plant, 'realistic');
      assert.equal(r.json.config.plant.encoder_ticks, 0);  // the default, echoed
    } },
  { op: 'sessions_create', status: 422, why: 'a plant field out of range',
    request: async () => ({ body: { plant: { motor_gain: [1, 3] } } }), check: hasProblemAt('/plant/motor_gain/1') },
  { op: 'sessions_create', status: 400, why: 'no body', request: async () => ({ body: '' }) },
  { op: 'sessions_create', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'sessions_create', status: 422, why: 'an unknown field', request: async () => ({ body: { lqr: { z: 1 } } }),
    check: hasProblemAt('/lqr/z') },
  { op: 'sessions_create', status: 422, why: 'theta out of range',
    request: async () => ({ body: { initial_pose: { theta: 4 } } }), check: hasProblemAt('/initial_pose/theta') },
  { op: 'sessions_create', status: 422, why: 'more steps than --max-session-steps',
    request: async () => ({ body: { duration: 3600, dt: 0.001 } }), check: hasProblemAt('/duration') },
  { op: 'sessions_create', status: 429, why: 'at --max-sessions',
    request: async (c) => {
      for (let held = (await c.ok('GET', '/healthz')).sessions; held < c.maxSessions; ++held) await c.session('created');
      return { body: SHORT };
    },
    check: async (r) => assert.ok(Number(r.headers.get('retry-after')) >= 1) },

  { op: 'session_get', status: 200, why: 'a finished run with its metrics',
    request: async (c) => ({ params: { id: await c.session('finished') } }),
    check: async (r) => {
      assert.equal(r.json.stop_reason, 'duration');
      assert.equal(r.json.fault, null);
      assert.equal(r.json.metrics.steps, r.json.total_steps);
    } },
  { op: 'session_get', status: 200, why: 'a faulted run says why',
    request: async (c) => ({ params: { id: await c.session('faulted') } }),
    check: async (r) => {
      assert.equal(r.json.stop_reason, 'fault');
      assert.match(r.json.fault, /encoder/);
      assert.equal(r.json.metrics.stop_reason, 'fault');
      assert.equal(r.json.metrics.fault, r.json.fault);
    } },
  { op: 'session_get', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },

  { op: 'session_patch', status: 200, why: 'any field while created',
    request: async (c) => ({ params: { id: await c.session('created') }, body: { duration: 2, lqr: { q: [2, 2, 1] } } }),
    check: async (r) => assert.deepEqual(r.json.config.lqr.q, [2, 2, 1]) },
  { op: 'session_patch', status: 200, why: 'retuning while paused, as a merge patch',
    request: async (c) => ({ params: { id: await c.session('paused') }, body: { tolerance: 0.1 },
      headers: { 'Content-Type': 'application/merge-patch+json' } }) },
  { op: 'session_patch', status: 400, why: 'malformed JSON',
    request: async (c) => ({ params: { id: await c.session('created') }, body: MALFORMED }) },
  { op: 'session_patch', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE }, body: { duration: 2 } }) },
  { op: 'session_patch', status: 409, why: 'while running',
    request: async (c) => ({ params: { id: await c.session('running') }, body: { duration: 2 } }) },
  { op: 'session_patch', status: 409, why: 'the mode while paused',
    request: async (c) => ({ params: { id: await c.session('paused') }, body: { mode: 'path' } }), check: hasProblemAt('/mode') },
  { op: 'session_patch', status: 422, why: 'dt out of range',
    request: async (c) => ({ params: { id: await c.session('created') }, body: { dt: 5 } }), check: hasProblemAt('/dt') },

  { op: 'session_delete', status: 204, why: 'a running session',
    request: async (c) => ({ params: { id: await c.session('running') } }) },
  { op: 'session_delete', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },

  { op: 'session_start', status: 200, why: 'from created, no body', request: async (c) => ({ params: { id: await c.session('created') } }),
    check: async (r) => assert.equal(r.json.state, 'running') },
  { op: 'session_start', status: 200, why: 'resume from paused at 10x',
    request: async (c) => ({ params: { id: await c.session('paused') }, body: { rate: 10 } }),
    check: async (r) => assert.equal(r.json.rate, 10) },
  { op: 'session_start', status: 200, why: 'a robot session at 1x',
    request: async (c) => ({ params: { id: await c.session('created', { robot: c.emu }) }, body: { rate: 1 } }),
    check: async (r, c) => {
      assert.equal(r.json.plant, 'robot');
      assert.equal(r.json.robot, c.emu);
      const robot = (await c.ok('GET', `/api/v1/robots/${c.emu}`));
      assert.equal(robot.session, r.json.id);
    } },
  { op: 'session_start', status: 400, why: 'malformed JSON',
    request: async (c) => ({ params: { id: await c.session('created') }, body: MALFORMED }) },
  { op: 'session_start', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'session_start', status: 409, why: 'the run has ended', request: async (c) => ({ params: { id: await c.session('finished') } }) },
  { op: 'session_start', status: 409, why: 'under the software stop',
    request: async (c) => {
      const id = await c.session('created');
      await c.ok('POST', '/api/v1/estop', { engaged: true });
      c.later(() => c.ok('POST', '/api/v1/estop', { engaged: false }));
      return { params: { id } };
    } },
  { op: 'session_start', status: 422, why: 'a rate the server does not offer',
    request: async (c) => ({ params: { id: await c.session('created') }, body: { rate: 3 } }), check: hasProblemAt('/rate') },
  { op: 'session_start', status: 422, why: 'a robot at 10x',
    request: async (c) => ({ params: { id: await c.session('created', { robot: c.emu }) }, body: { rate: 10 } }),
    check: hasProblemAt('/rate') },

  { op: 'session_pause', status: 200, why: 'a running session', request: async (c) => ({ params: { id: await c.session('running') } }),
    check: async (r) => assert.equal(r.json.state, 'paused') },
  { op: 'session_pause', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'session_pause', status: 409, why: 'not running', request: async (c) => ({ params: { id: await c.session('created') } }) },

  { op: 'session_stop', status: 200, why: 'a paused session', request: async (c) => ({ params: { id: await c.session('paused') } }),
    check: async (r) => { assert.equal(r.json.state, 'stopped'); assert.equal(r.json.stop_reason, null); } },
  { op: 'session_stop', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'session_stop', status: 409, why: 'already ended', request: async (c) => ({ params: { id: await c.session('stopped') } }) },

  { op: 'session_reset', status: 200, why: 'a faulted run back to created',
    request: async (c) => ({ params: { id: await c.session('faulted') } }),
    check: async (r) => {
      assert.equal(r.json.state, 'created');
      assert.equal(r.json.stop_reason, null);
      assert.equal(r.json.fault, null);
      assert.equal(r.json.step, 0);
    } },
  { op: 'session_reset', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },

  { op: 'session_bind', status: 200, why: 'the emulated robot', request: async (c) => ({ params: { id: await c.session('created') }, body: { robot: c.emu } }),
    check: async (r, c) => {
      assert.equal(r.json.plant, 'robot');
      const session = await c.ok('GET', `/api/v1/sessions/${r.json.id}`);
      assert.equal(session.config.constraints.enabled, true);  // the robot's motor map
    } },
  { op: 'session_bind', status: 200, why: 'back to the simulator',
    request: async (c) => ({ params: { id: await c.session('created', { robot: c.emu }) }, body: { robot: null } }),
    check: async (r) => assert.equal(r.json.robot, null) },
  { op: 'session_bind', status: 400, why: 'malformed JSON', request: async (c) => ({ params: { id: await c.session('created') }, body: MALFORMED }) },
  { op: 'session_bind', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE }, body: { robot: null } }) },
  { op: 'session_bind', status: 409, why: 'not created', request: async (c) => ({ params: { id: await c.session('running') }, body: { robot: null } }) },
  { op: 'session_bind', status: 409, why: 'the robot is driven by another session',
    request: async (c) => {
      await c.session('created', { robot: c.emu });
      return { params: { id: await c.session('created') }, body: { robot: c.emu } };
    },
    check: hasProblemAt('/robot') },
  { op: 'session_bind', status: 422, why: 'an unknown robot',
    request: async (c) => ({ params: { id: await c.session('created') }, body: { robot: 'nobody' } }), check: hasProblemAt('/robot') },

  { op: 'session_frames', status: 200, why: 'a finished run as JSON, a range',
    request: async (c) => ({ params: { id: await c.session('finished') }, query: { from: 2, to: 5 } }),
    check: async (r) => assert.deepEqual(r.json.frames.map((f) => f.step), [2, 3, 4]) },
  { op: 'session_frames', status: 200, why: 'a robot run: measured wheel speeds from the encoders',
    request: async (c) => {
      const id = await c.session('running', { robot: c.emu });
      await eventually(async () => (await c.ok('GET', `/api/v1/sessions/${id}`)).step >= 5, 10000, 'five robot steps');
      return { params: { id } };
    },
    check: async (r) => assert.ok(r.json.frames.length >= 5) },
  { op: 'session_frames', status: 200, why: 'CSV: the header names the frame\'s fields, the gain as k11..k23',
    request: async (c) => ({ params: { id: await c.session('finished') }, headers: { Accept: 'text/csv' } }),
    check: async (r, c) => {
      const lines = r.text.trim().split('\n');
      assert.deepEqual(lines[0].split(','), csvColumns(c.spec.doc.components.schemas.Frame.required));
      assert.equal(lines.length, 1 + SHORT.duration / 0.05);
    } },
  { op: 'session_frames', status: 200, why: 'a run on the realistic plant: the true pose beside the measured one',
    request: async (c) => ({ params: { id: await c.session('finished', { config: { plant: REALISTIC } }) } }),
    check: async (r) => {
      assert.ok(r.json.frames.every((f) => Number.isFinite(f.x_true) && Number.isFinite(f.theta_true)));
      // Odometry from 360-tick encoders: the measured pose is not the true one.
      assert.ok(r.json.frames.some((f) => f.x !== f.x_true || f.y !== f.y_true));
    } },
  { op: 'session_frames', status: 200, why: 'CSV of a realistic run: every field of the Frame schema',
    request: async (c) => ({ params: { id: await c.session('finished', { config: { plant: REALISTIC } }) }, query: { format: 'csv' } }),
    check: async (r, c) => {
      const header = r.text.split('\n')[0].split(',');
      // The MPC's fields come only with the MPC law, the twin's only with a robot's twin.
      const twin = ['x_twin', 'y_twin', 'theta_twin', 'twin_error'];
      const fields = Object.keys(c.spec.doc.components.schemas.Frame.properties)
        .filter((f) => !f.startsWith('mpc_') && !twin.includes(f));
      assert.deepEqual(header, csvColumns(fields));
    } },
  { op: 'session_frames', status: 200, why: '?format=csv', request: async (c) => ({ params: { id: await c.session('finished') }, query: { format: 'csv' } }) },
  { op: 'session_frames', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'session_mcap', status: 200, why: 'a finished run as an MCAP file',
    request: async (c) => ({ params: { id: await c.session('finished') } }),
    check: async (r) => {
      assert.match(r.headers.get('content-disposition'), /^attachment; filename="session-[0-9a-f]+\.mcap"$/);
      assert.ok(r.text.slice(1).startsWith('MCAP0\r\n') && r.text.endsWith('MCAP0\r\n'), 'the MCAP magic first and last');
    } },
  { op: 'session_mcap', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'session_frames', status: 422, why: 'a negative from', request: async (c) => ({ params: { id: await c.session('created') }, query: { from: -1 } }) },
  { op: 'session_frames', status: 422, why: 'an unknown format', request: async (c) => ({ params: { id: await c.session('created') }, query: { format: 'xml' } }) },

  // One session stream through a whole life: hello, config, state, frames, a refused command,
  // pause, reset (a second hello), the run's end with its metrics, deletion.
  { op: 'session_stream', status: 101, why: 'every message of a session\'s life',
    request: async (c) => ({ params: { id: await c.session('created', { config: SHORT }) } }),
    talk: async (c, stream, { id }) => {
      const hello = await stream.next((m) => m.type === 'hello', 5000, 'hello');
      assert.equal(hello.session.id, id);
      await c.ok('PATCH', `/api/v1/sessions/${id}`, { duration: LONG.duration });
      await stream.next((m) => m.type === 'config' && m.config.duration === LONG.duration, 5000, 'config');
      stream.send({ type: 'start', rate: 10 });
      await stream.next((m) => m.type === 'state' && m.state === 'running', 5000, 'running');
      await stream.next((m) => m.type === 'frame', 5000, 'a frame');
      stream.send({ type: 'jump' }, { invalid: true });
      const error = await stream.next((m) => m.type === 'error', 5000, 'error');
      assert.equal(error.status, 422);
      assert.equal(error.pointer, '/type');
      stream.send({ type: 'pause' });
      await stream.next((m) => m.type === 'state' && m.state === 'paused', 5000, 'paused');
      stream.send({ type: 'reset' });
      const again = await stream.next((m) => m.type === 'hello', 5000, 'the hello after a reset');
      assert.deepEqual(again.frames, []);
      await c.ok('PATCH', `/api/v1/sessions/${id}`, SHORT);
      stream.send({ type: 'start', rate: 'max' });
      const ended = await stream.next((m) => m.type === 'state' && m.state === 'finished', 5000, 'finished');
      assert.equal(ended.metrics.steps, SHORT.duration / 0.05);
      stream.send({ type: 'stop' });  // refused: the run has ended
      assert.equal((await stream.next((m) => m.type === 'error', 5000, 'error')).status, 409);
      await c.ok('DELETE', `/api/v1/sessions/${id}`);
      await stream.next((m) => m.type === 'deleted' && m.id === id, 5000, 'deleted');
      assert.equal(await stream.closed, 1000);
    } },
  { op: 'session_stream', status: 101, why: 'a faulted robot run: the state says why',
    request: async (c) => {
      const robot = await c.rawRobot();
      const id = await c.session('created');
      await c.ok('POST', `/api/v1/sessions/${id}/bind`, { robot: robot.id });
      return { params: { id } };
    },
    talk: async (c, stream, { id }) => {
      await stream.next((m) => m.type === 'hello', 5000, 'hello');
      stream.send({ type: 'start' });
      const faulted = await stream.next((m) => m.type === 'state' && m.state === 'faulted', 5000, 'faulted');
      assert.equal(faulted.id, id);
      assert.equal(faulted.stop_reason, 'fault');
      assert.match(faulted.fault, /encoder/);
      assert.equal(faulted.metrics.stop_reason, 'fault');
    } },
  { op: 'session_stream', status: 101, why: 'the token as a query parameter, as browsers give it',
    request: async (c) => ({ params: { id: await c.session('created') }, query: { token: TOKEN }, token: false }),
    talk: async (c, stream) => { await stream.next((m) => m.type === 'hello', 5000, 'hello'); } },
  { op: 'session_stream', status: 401, why: 'an upgrade without the token', upgrade: true,
    request: async (c) => ({ params: { id: await c.session('created') }, token: false }) },
  { op: 'session_stream', status: 403, why: 'an upgrade from another origin', upgrade: true,
    request: async (c) => ({ params: { id: await c.session('created') }, origin: 'http://elsewhere.example' }) },
  { op: 'session_stream', status: 404, why: 'an upgrade for an unknown session', upgrade: true,
    request: async () => ({ params: { id: NONE } }) },
  { op: 'session_stream', status: 426, why: 'a plain GET', request: async (c) => ({ params: { id: await c.session('created') } }) },

  // The fleet stream sees every kind of fleet message, each provoked here.
  { op: 'fleet_stream', status: 101, why: 'every kind of fleet message',
    talk: async (c, stream) => {
      await stream.next((m) => m.type === 'fleet', 5000, 'the first fleet summary');
      const id = await c.session('created', { config: SHORT });
      await stream.next((m) => m.type === 'created' && m.session.id === id, 5000, 'created');
      await c.ok('POST', `/api/v1/sessions/${id}/start`, { rate: 'max' });
      await stream.next((m) => m.type === 'state' && m.id === id && m.state === 'finished', 5000, 'finished');
      await c.ok('DELETE', `/api/v1/sessions/${id}`);
      await stream.next((m) => m.type === 'deleted' && m.id === id, 5000, 'deleted');
      await c.ok('POST', '/api/v1/estop', { engaged: true });
      await stream.next((m) => m.type === 'estop' && m.engaged, 5000, 'estop engaged');
      await c.ok('POST', '/api/v1/estop', { engaged: false });
      await stream.next((m) => m.type === 'estop' && !m.engaged, 5000, 'estop released');
      const robot = await c.rawRobot();
      await stream.next((m) => m.event === 'robot_connected' && m.robot === robot.id, 5000, 'robot_connected');
      await robot.close();
      await stream.next((m) => m.event === 'robot_disconnected' && m.robot === robot.id, 5000, 'robot_disconnected');
      await c.startCalibration();
      await stream.next((m) => m.event === 'calibration' && m.robot === c.emu, 5000, 'calibration');
      await c.serial.stop();  // the device goes away: the server's next open fails
      await stream.next((m) => m.event === 'serial_unavailable' && m.device === c.serial.device, 10000, 'serial_unavailable');
      await stream.next((m) => m.type === 'fleet', 5000, 'a periodic fleet summary');
    } },
  { op: 'fleet_stream', status: 101, why: 'the map view: its summaries column by column, a session in each column',
    request: async () => ({ query: { view: 'map' } }),
    talk: async (c, stream) => {
      const id = await c.session('created', { config: SHORT });
      await c.ok('POST', `/api/v1/sessions/${id}/start`, { rate: 'max' });
      const map = await stream.next((m) => m.type === 'fleet_map' && m.sessions.id.includes(id)
        && m.sessions.step[m.sessions.id.indexOf(id)] > 0, 5000, 'a fleet_map summary with the run');
      const i = map.sessions.id.indexOf(id);
      const n = map.sessions.id.length;
      for (const [field, column] of Object.entries(map.sessions)) assert.equal(column.length, n, field);
      assert.ok(Number.isFinite(map.sessions.x[i]) && Number.isFinite(map.sessions.t[i]));
      assert.equal(map.sessions.link[i], null);
    } },
  { op: 'fleet_stream', status: 422, why: 'a view the server does not know', upgrade: true,
    request: async () => ({ query: { view: 'table' } }) },
  { op: 'fleet_stream', status: 401, why: 'an upgrade with a wrong token', upgrade: true,
    request: async () => ({ query: { token: 'wrong' }, token: false }) },
  { op: 'fleet_stream', status: 403, why: 'an upgrade from another origin', upgrade: true,
    request: async () => ({ origin: 'http://elsewhere.example' }) },
  { op: 'fleet_stream', status: 426, why: 'a plain GET' },

  // ---- simulation ----------------------------------------------------------------------
  { op: 'simulate', status: 200, why: 'frames and metrics', request: async () => ({ body: { duration: 2 } }),
    check: async (r) => assert.equal(r.json.frames.length, r.json.metrics.steps) },
  { op: 'simulate', status: 200, why: 'the metrics only, a path under constraints',
    request: async () => ({ query: { frames: false }, body: { mode: 'path', duration: 5, constraints: { enabled: true, motor: { left: { forward: PER_WHEEL } } } } }),
    check: async (r) => assert.deepEqual(r.json.frames, []) },
  { op: 'simulate', status: 200, why: 'time scaling, integral action and a desaturating allocation',
    request: async () => ({ body: { duration: 3, trajectory: { time_scaling: { mode: 'auto' } },
      lqr: { integral: { q: [0.5, 0.5], anti_windup: 'clamp' } }, constraints: { enabled: true, allocation: 'desaturate' } } }),
    check: async (r) => {
      const last = r.json.frames.at(-1);
      assert.ok(last.tau > 0 && last.tau <= last.t + 1e-9, `tau ${last.tau} at t ${last.t}`);  // never faster than the curve
    } },
  { op: 'simulate', status: 200, why: 'the start\'s turn in place: the reference waits at tau 0',
    request: async () => ({ body: { duration: 2, trajectory: { time_scaling: { mode: 'auto' }, align: { tolerance: 0.1 } },
      constraints: { enabled: true } } }),
    check: async (r) => {
      // The figure-8 leaves at pi/4 and the robot faces 0: it turns in place first.
      const first = r.json.frames[0];
      assert.equal(first.tau, 0);
      assert.equal(first.v, 0);
      assert.ok(first.omega > 0, String(first.omega));
      assert.ok(r.json.frames.at(-1).tau > 0);
    } },
  { op: 'simulate', status: 422, why: 'a turn gain above 1 / dt',
    request: async () => ({ body: { trajectory: { align: { gain: 50 } } } }), check: hasProblemAt('/trajectory/align/gain') },
  { op: 'simulate', status: 200, why: 'the cross-track path follower',
    request: async () => ({ body: { mode: 'path', duration: 5, path: { follower: 'crosstrack', margin: 0.5 } } }) },
  { op: 'feasibility', status: 200, why: 'the figure-8 on the lab motors asks for 3.65x the limit',
    request: async () => ({ body: { constraints: { enabled: true } } }),
    check: async (r) => {
      assert.equal(r.json.feasible, false);
      assert.ok(r.json.peak_ratio > 3.5 && r.json.peak_ratio < 3.8, String(r.json.peak_ratio));
    } },
  { op: 'feasibility', status: 200, why: 'a path at 0.3 m/s fits',
    request: async () => ({ body: { mode: 'path' } }), check: async (r) => assert.equal(r.json.feasible, true) },
  { op: 'feasibility', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'feasibility', status: 422, why: 'an unknown field', request: async () => ({ body: { wheels: 3 } }),
    check: hasProblemAt('/wheels') },
  { op: 'simulate', status: 422, why: 'an unknown time scaling',
    request: async () => ({ body: { trajectory: { time_scaling: { mode: 'fast' } } } }), check: hasProblemAt('/trajectory/time_scaling/mode') },
  { op: 'simulate', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'simulate', status: 422, why: 'a Q that is not positive semidefinite',
    request: async () => ({ body: { lqr: { q: [[1, 2, 0], [2, 1, 0], [0, 0, 1]] } } }), check: hasProblemAt('/lqr/q') },
  { op: 'simulate', status: 422, why: 'above --max-batch-steps', request: async () => ({ body: { duration: 3600 } }),
    check: hasProblemAt('/duration') },

  { op: 'gain', status: 200, why: 'one reference', request: async () => ({ body: { v: 0.3, theta: 0.5, q: [1, 1, 1], r: [1, 1] } }),
    check: async (r) => assert.ok(r.json.converged && r.json.spectral_radius < 1) },
  { op: 'gain', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'gain', status: 422, why: 'no v', request: async () => ({ body: { theta: 0 } }), check: hasProblemAt('/v') },
  { op: 'gain', status: 422, why: 'R not positive definite', request: async () => ({ body: { v: 0.3, r: [1, 0] } }), check: hasProblemAt('/r') },

  { op: 'compare', status: 200, why: 'two variants, a realistic scenario over two seeds',
    request: async () => ({ body: SUITE }),
    check: async (r) => {
      // The report's plant draws nothing at random: it runs once a variant, for both seeds
      // (weight 2); the realistic one per variant and seed.
      assert.equal(r.json.rows.length, 2 * 1 + 2 * 2);
      assert.deepEqual(r.json.rows.map((x) => x.weight), [2, 2, 1, 1, 1, 1]);
      assert.deepEqual(r.json.summary.map((x) => x.variant), ['report', 'Q x10']);
    } },
  { op: 'compare', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'compare', status: 413, why: 'more than 16 seeds',
    request: async () => ({ body: { ...SUITE, seeds: Array.from({ length: 17 }, (_, i) => i) } }), check: hasProblemAt('/seeds') },
  { op: 'compare', status: 422, why: 'a variant that breaks a scenario, named inside the suite',
    request: async () => ({ body: { ...SUITE, variants: [{ name: 'bad', patch: { dt: 5 } }] } }),
    check: hasProblemAt('/variants/0/patch/dt') },
  { op: 'compare_job_create', status: 202, why: 'a suite in the background',
    request: async () => ({ body: SUITE }),
    check: async (r, c) => {
      c.later(() => c.api('DELETE', `/api/v1/compare/jobs/${r.json.id}`));
      assert.equal(r.headers.get('location'), `/api/v1/compare/jobs/${r.json.id}`);
      assert.equal(r.json.total, 2 * 1 + 2 * 2);
    } },
  { op: 'compare_job_create', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'compare_job_create', status: 413, why: 'more than 10^6 control steps',
    request: async () => ({ body: { scenarios: [{ name: 'long', config: { duration: 3600, dt: 0.001 } }] } }) },
  { op: 'compare_job_create', status: 422, why: 'no scenarios', request: async () => ({ body: { scenarios: [] } }),
    check: hasProblemAt('/scenarios') },
  { op: 'compare_job_get', status: 200, why: 'a finished job with its scorecard',
    request: async (c) => {
      const { id } = await c.ok('POST', '/api/v1/compare/jobs', SUITE);
      c.later(() => c.api('DELETE', `/api/v1/compare/jobs/${id}`));
      await eventually(async () => (await c.ok('GET', `/api/v1/compare/jobs/${id}`)).state === 'done', 30000, 'the job to end');
      return { params: { id } };
    },
    check: async (r) => assert.equal(r.json.result.rows.length, r.json.total) },
  { op: 'compare_job_get', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'compare_job_delete', status: 204, why: 'a job', request: async (c) => ({ params: { id: (await c.ok('POST', '/api/v1/compare/jobs', SUITE)).id } }) },
  { op: 'compare_job_delete', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'compare_job_create', status: 429, why: 'two jobs running already',
    request: async (c) => {
      // Each about 0.9 million steps: both still run when the third comes.
      const long = { scenarios: [{ name: 'long', config: { duration: 3600 } }], variants: Array.from({ length: 13 }, (_, i) => ({ name: `v${i}` })) };
      for (let i = 0; i < 2; ++i) {
        const { id } = await c.ok('POST', '/api/v1/compare/jobs', long);
        c.later(() => c.api('DELETE', `/api/v1/compare/jobs/${id}`));
      }
      return { body: SUITE };
    } },
  { op: 'tune_job_create', status: 202, why: 'a small tune in the background',
    request: async () => ({ body: TUNE }),
    check: async (r, c) => {
      c.later(() => c.api('DELETE', `/api/v1/tune/jobs/${r.json.id}`));
      assert.equal(r.headers.get('location'), `/api/v1/tune/jobs/${r.json.id}`);
      assert.equal(r.json.total, 3);
    } },
  { op: 'tune_job_create', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'tune_job_create', status: 413, why: 'a budget above 5000 evaluations',
    request: async () => ({ body: { ...TUNE, budget: { evaluations: 5001 } } }), check: hasProblemAt('/budget/evaluations') },
  { op: 'tune_job_create', status: 422, why: 'an inverted range, named in the document',
    request: async () => ({ body: { ...TUNE, parameters: [{ pointer: '/lqr/q/0', range: [10, 1] }] } }),
    check: hasProblemAt('/parameters/0/range') },
  { op: 'tune_job_get', status: 200, why: 'a finished tune with its answer',
    request: async (c) => {
      const id = await startTune(c, TUNE);
      c.later(() => c.api('DELETE', `/api/v1/tune/jobs/${id}`));
      await eventually(async () => (await c.ok('GET', `/api/v1/tune/jobs/${id}`)).state === 'done', 30000, 'the tune to end');
      return { params: { id } };
    },
    check: async (r) => {
      assert.equal(r.json.result.trace.length, 3);
      // The report's plant runs once for both seeds, the realistic one per seed.
      assert.equal(r.json.result.best.rows.length, 1 + 2);
    } },
  { op: 'tune_job_get', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'tune_job_delete', status: 204, why: 'a tune',
    request: async (c) => ({ params: { id: await startTune(c, TUNE) } }) },
  { op: 'tune_job_delete', status: 404, why: 'an unknown id', request: async () => ({ params: { id: NONE } }) },
  { op: 'tune_job_create', status: 429, why: 'a tune running already',
    request: async (c) => {
      const id = await startTune(c, { ...TUNE, budget: { evaluations: 5000 } });
      c.later(() => c.api('DELETE', `/api/v1/tune/jobs/${id}`));
      return { body: TUNE };
    } },
  { op: 'suite_standard', status: 200, why: 'the standard suite, a valid request for /compare',
    check: async (r, c) => assert.equal(c.spec.check(c.spec.requestSchema('compare'), r.json), null) },
  { op: 'scorecard_run_config', status: 200, why: 'a row\'s config: the patch merged, the seed set on the realistic plant',
    request: async () => ({ body: { suite: SUITE, scenario: 'realistic', variant: 'Q x10', seed: 2 } }),
    check: async (r) => {
      assert.deepEqual(r.json.config.lqr.q, [10, 10, 1]);
      assert.equal(r.json.config.plant.seed, 2);
      assert.equal(r.json.config.plant.motor_lag, 0.05);
      assert.equal(r.json.config.duration, 1);
    } },
  { op: 'scorecard_run_config', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'scorecard_run_config', status: 413, why: 'a suite past its limits, named inside it',
    request: async () => ({ body: { suite: { ...SUITE, seeds: Array.from({ length: 17 }, (_, i) => i) }, scenario: 'realistic', variant: 'report' } }),
    check: hasProblemAt('/suite/seeds') },
  { op: 'scorecard_run_config', status: 422, why: 'a variant that breaks a scenario, named inside the suite',
    request: async () => ({ body: { suite: { ...SUITE, variants: [{ name: 'bad', patch: { dt: 5 } }] }, scenario: 'figure-8', variant: 'bad' } }),
    check: hasProblemAt('/suite/variants/0/patch/dt') },
  { op: 'scorecard_run_config', status: 422, why: 'no scenario of that name',
    request: async () => ({ body: { suite: SUITE, scenario: 'circle', variant: 'report' } }), check: hasProblemAt('/scenario') },
  { op: 'scorecard_run_config', status: 422, why: 'a seed the suite does not run',
    request: async () => ({ body: { suite: SUITE, scenario: 'realistic', variant: 'report', seed: 3 } }), check: hasProblemAt('/seed') },
  { op: 'config_merge', status: 200, why: 'a tuned variant over a form\'s config: the patch\'s slope over the per-wheel ones, null removes, the rest as written',
    request: async () => ({ body: {
      config: { duration: 5, constraints: { enabled: true, motor: HAND_CALIBRATION }, trajectory: { time_scaling: { mode: 'auto' } } },
      patch: { lqr: { q: [2, 2, 1] }, constraints: { motor: { slope: 11 } }, trajectory: { time_scaling: null } },
    } }),
    check: async (r) => assert.deepEqual(r.json.config, {
      duration: 5, lqr: { q: [2, 2, 1] }, trajectory: {},
      constraints: { enabled: true, motor: {
        slope: 11,
        left: { forward: { deadband: 90 }, reverse: { deadband: 90 } },
        right: { forward: { deadband: 95 }, reverse: { deadband: 95 } },
      } },
    }) },
  { op: 'config_merge', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'config_merge', status: 422, why: 'a patch that breaks the config, named inside the patch',
    request: async () => ({ body: { config: {}, patch: { lqr: { q: [1, -1, 1] } } } }), check: hasProblemAt('/patch/lqr/q') },
  { op: 'config_merge', status: 422, why: 'a bad field of the config the patch leaves alone, named inside the config',
    request: async () => ({ body: { config: { dt: 5 }, patch: { lqr: { q: [2, 2, 1] } } } }), check: hasProblemAt('/config/dt') },
  { op: 'scorecard_figures', status: 200, why: 'the figure table the scorecard\'s tables read',
    check: async (r) => assert.deepEqual(r.json.figures.filter((f) => f.higher_is_better).map((f) => f.name), ['waypoint_share']) },

  { op: 'curves', status: 200, why: 'the library the Curve schema names',
    check: async (r, c) => assert.deepEqual(r.json.curves.map((x) => x.name), c.spec.doc.components.schemas.CurveName.enum) },
  { op: 'presets', status: 200, why: 'the report\'s scenarios' },

  { op: 'estop_get', status: 200, why: 'released' },
  { op: 'estop_set', status: 200, why: 'engaging stops a running session',
    request: async (c) => {
      await c.session('running');
      c.later(() => c.ok('POST', '/api/v1/estop', { engaged: false }));
      return { body: { engaged: true } };
    },
    check: async (r) => assert.ok(r.json.engaged && r.json.stopped >= 1) },
  { op: 'estop_set', status: 200, why: 'releasing', request: async () => ({ body: { engaged: false } }),
    check: async (r) => assert.deepEqual(r.json, { engaged: false, stopped: 0 }) },
  { op: 'estop_set', status: 400, why: 'malformed JSON', request: async () => ({ body: MALFORMED }) },
  { op: 'estop_set', status: 422, why: 'not a boolean', request: async () => ({ body: { engaged: 1 } }), check: hasProblemAt('/engaged') },

  // ---- robots --------------------------------------------------------------------------
  { op: 'robots_list', status: 200, why: 'connected and disconnected robots',
    request: async (c) => { await c.goneRobot(); return {}; },
    check: async (r, c) => {
      assert.ok(r.json.robots.some((x) => x.id === c.emu && x.connected));
      assert.ok(r.json.robots.some((x) => !x.connected && x.peer === null));
    } },
  { op: 'robot_get', status: 200, why: 'the emulated robot, driven by a session',
    request: async (c) => { await c.session('running', { robot: c.emu }); return { params: { id: c.emu } }; },
    check: async (r) => assert.equal(r.json.driver, 'session') },
  { op: 'robot_get', status: 404, why: 'an unknown robot', request: async () => ({ params: { id: NONE } }) },
  { op: 'robot_delete', status: 204, why: 'a robot that has gone', request: async (c) => ({ params: { id: await c.goneRobot() } }),
    check: async (r, c, { params }) => assert.equal((await c.api('GET', `/api/v1/robots/${params.id}`)).status, 404) },
  { op: 'robot_delete', status: 404, why: 'an unknown robot', request: async () => ({ params: { id: NONE } }) },
  { op: 'robot_delete', status: 409, why: 'a connected robot', request: async (c) => ({ params: { id: c.emu } }) },

  // Enrollment keys, on ids of their own: a new key for the emulated robot would drop it.
  { op: 'robot_key_create', status: 201, why: 'a robot not known yet, shown with has_key but never its key',
    request: async (c) => {
      c.later(() => c.api('DELETE', '/api/v1/robots/enrolled-1'));
      return { params: { id: 'enrolled-1' } };
    },
    check: async (r, c) => {
      assert.equal(r.json.replaced, false);
      const robot = await c.ok('GET', '/api/v1/robots/enrolled-1');
      assert.equal(robot.has_key, true);
      assert.equal(robot.connected, false);
      assert.ok(!JSON.stringify(await c.ok('GET', '/api/v1/robots')).includes(r.json.key));
      // --emulate enrolled its robot, which proved its key; a robot without one did not.
      assert.equal((await c.ok('GET', `/api/v1/robots/${c.emu}`)).authenticated, true);
      const raw = await c.rawRobot();
      const keyless = await c.ok('GET', `/api/v1/robots/${raw.id}`);
      assert.equal(keyless.authenticated, false);
      assert.equal(keyless.has_key, false);
    } },
  { op: 'robot_key_create', status: 200, why: 'a new key replaces the old one',
    request: async (c) => {
      c.later(() => c.api('DELETE', '/api/v1/robots/enrolled-2'));
      previousKey = (await c.ok('POST', '/api/v1/robots/enrolled-2/key')).key;
      return { params: { id: 'enrolled-2' } };
    },
    check: async (r, c) => {
      assert.equal(r.json.replaced, true);
      assert.notEqual(r.json.key, previousKey);
    } },
  { op: 'robot_key_create', status: 422, why: 'an id no robot can have', request: async () => ({ params: { id: 'bad!id' } }) },
  { op: 'robot_key_delete', status: 204, why: 'an enrolled robot',
    request: async (c) => {
      c.later(() => c.api('DELETE', '/api/v1/robots/enrolled-3'));
      await c.ok('POST', '/api/v1/robots/enrolled-3/key');
      return { params: { id: 'enrolled-3' } };
    },
    check: async (r, c) => assert.equal((await c.ok('GET', '/api/v1/robots/enrolled-3')).has_key, false) },
  { op: 'robot_key_delete', status: 404, why: 'a robot without a key', request: async () => ({ params: { id: NONE } }) },
  { op: 'robot_key_delete', status: 422, why: 'an id no robot can have', request: async () => ({ params: { id: 'x'.repeat(33) } }) },

  { op: 'robot_calibrate', status: 202, why: 'a calibration that runs to the end',
    request: async (c) => ({ params: { id: c.emu }, body: QUICK_CALIBRATION }),
    check: async (r, c) => {
      assert.equal(r.headers.get('location'), `/api/v1/robots/${c.emu}/calibration/job`);
      const job = await c.calibrationEnded();
      assert.equal(job.state, 'done', job.reason);
      assert.ok(job.calibration_id > 0);
    } },
  { op: 'robot_calibrate', status: 400, why: 'malformed JSON', request: async (c) => ({ params: { id: c.emu }, body: MALFORMED }) },
  { op: 'robot_calibrate', status: 404, why: 'an unknown robot', request: async () => ({ params: { id: NONE } }) },
  { op: 'robot_calibrate', status: 409, why: 'a robot that is not connected', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_calibrate', status: 409, why: 'a robot driven by a session',
    request: async (c) => { await c.session('created', { robot: c.emu }); return { params: { id: c.emu } }; } },
  { op: 'robot_calibrate', status: 422, why: 'too few fit points', request: async (c) => ({ params: { id: c.emu }, body: { fit_points: 1 } }),
    check: hasProblemAt('/fit_points') },
  { op: 'robot_calibrate', status: 422, why: 'an unknown option', request: async (c) => ({ params: { id: c.emu }, body: { speed: 1 } }),
    check: hasProblemAt('/speed') },

  { op: 'robot_calibration_get', status: 200, why: 'the calibration the job stored', request: async (c) => ({ params: { id: c.emu } }),
    check: async (r, c) => assert.equal(r.json.robot, c.emu) },
  { op: 'robot_calibration_get', status: 404, why: 'a robot with no calibration', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_calibration_put', status: 200, why: 'by hand, then in use',
    request: async (c) => ({ params: { id: c.emu }, body: HAND_CALIBRATION }),
    check: async (r, c) => {
      const robot = await c.ok('GET', `/api/v1/robots/${c.emu}`);
      assert.equal(robot.calibration.id, r.json.id);
      assert.equal(robot.calibration.left.forward.slope, PER_WHEEL.slope);
    } },
  { op: 'robot_calibration_put', status: 200, why: 'what GET gives can be PUT back',
    request: async (c) => ({ params: { id: c.emu }, body: await c.ok('GET', `/api/v1/robots/${c.emu}/calibration`) }) },
  { op: 'robot_calibration_put', status: 400, why: 'malformed JSON', request: async (c) => ({ params: { id: c.emu }, body: MALFORMED }) },
  { op: 'robot_calibration_put', status: 404, why: 'an unknown robot', request: async () => ({ params: { id: NONE }, body: HAND_CALIBRATION }) },
  { op: 'robot_calibration_put', status: 409, why: 'while a job runs',
    request: async (c) => { await c.startCalibration(); return { params: { id: c.emu }, body: HAND_CALIBRATION }; } },
  { op: 'robot_calibration_put', status: 422, why: 'a wheel without its directions',
    request: async (c) => ({ params: { id: c.emu }, body: { left: {}, right: HAND_CALIBRATION.right } }), check: hasProblemAt('/left/forward') },
  { op: 'robot_calibration_put', status: 422, why: 'a deadband of 255',
    request: async (c) => ({ params: { id: c.emu }, body: { ...HAND_CALIBRATION, left: { forward: { slope: 13, deadband: 255 }, reverse: PER_WHEEL } } }),
    check: hasProblemAt('/left/forward/deadband') },

  { op: 'robot_calibration_job', status: 200, why: 'a job that runs', request: async (c) => { await c.startCalibration(); return { params: { id: c.emu } }; },
    check: async (r) => assert.equal(r.json.state, 'running') },
  { op: 'robot_calibration_job', status: 404, why: 'no job since the start', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_calibration_abort', status: 200, why: 'a running job',
    request: async (c) => { await c.startCalibration(); return { params: { id: c.emu } }; },
    check: async (r, c) => {
      const job = await c.calibrationEnded();
      assert.equal(job.state, 'failed');
      assert.equal(job.reason, 'aborted by request');
    } },
  { op: 'robot_calibration_abort', status: 404, why: 'no job since the start', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_calibrations', status: 200, why: 'the job\'s and the hand-set calibrations, newest first',
    request: async (c) => ({ params: { id: c.emu } }),
    check: async (r) => {
      assert.ok(r.json.calibrations.length >= 2);
      assert.deepEqual(r.json.calibrations[0].meta, { source: 'manual' });
    } },
  { op: 'robot_calibrations', status: 404, why: 'an unknown robot', request: async () => ({ params: { id: NONE } }) },

  { op: 'robot_identify', status: 202, why: 'an identification that runs to the end',
    request: async (c) => ({ params: { id: c.emu }, body: { duration: 8, seed: 3 } }),
    check: async (r, c) => {
      assert.equal(r.headers.get('location'), `/api/v1/robots/${c.emu}/identification/job`);
      const job = await identificationEnded(c);
      assert.equal(job.state, 'done', job.reason);
      assert.ok(job.identification_id > 0);
    } },
  { op: 'robot_identify', status: 400, why: 'malformed JSON', request: async (c) => ({ params: { id: c.emu }, body: MALFORMED }) },
  { op: 'robot_identify', status: 404, why: 'an unknown robot', request: async () => ({ params: { id: NONE } }) },
  { op: 'robot_identify', status: 409, why: 'a robot that is not connected', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_identify', status: 409, why: 'a robot driven by a session',
    request: async (c) => { await c.session('created', { robot: c.emu }); return { params: { id: c.emu } }; } },
  { op: 'robot_identify', status: 422, why: 'a duration above 120 s', request: async (c) => ({ params: { id: c.emu }, body: { duration: 121 } }),
    check: hasProblemAt('/duration') },
  { op: 'robot_identify', status: 422, why: 'an unknown signal', request: async (c) => ({ params: { id: c.emu }, body: { signal: 'noise' } }),
    check: hasProblemAt('/signal') },
  { op: 'robot_identification_get', status: 200, why: 'the identification the job stored', request: async (c) => ({ params: { id: c.emu } }),
    check: async (r, c) => { assert.equal(r.json.robot, c.emu); assert.ok(r.json.ok); } },
  { op: 'robot_identification_get', status: 404, why: 'a robot with no identification', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_identification_job', status: 200, why: 'a job that runs',
    request: async (c) => { await startIdentification(c); return { params: { id: c.emu } }; },
    check: async (r) => assert.equal(r.json.state, 'running') },
  { op: 'robot_identification_job', status: 404, why: 'no job since the start', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_identification_abort', status: 200, why: 'a running job',
    request: async (c) => { await startIdentification(c); return { params: { id: c.emu } }; },
    check: async (r, c) => {
      const job = await identificationEnded(c);
      assert.equal(job.state, 'failed');
      assert.equal(job.reason, 'aborted by request');
    } },
  { op: 'robot_identification_abort', status: 404, why: 'no job since the start', request: async (c) => ({ params: { id: await c.goneRobot() } }) },
  { op: 'robot_identifications', status: 200, why: 'the job\'s identification with its options',
    request: async (c) => ({ params: { id: c.emu } }),
    check: async (r) => {
      assert.ok(r.json.identifications.length >= 1);
      assert.equal(r.json.identifications[0].meta.options.seed, 3);
    } },
  { op: 'robot_identifications', status: 404, why: 'an unknown robot', request: async () => ({ params: { id: NONE } }) },

  // ---- storage -------------------------------------------------------------------------
  { op: 'config_put', status: 201, why: 'a new name',
    request: async (c) => { c.later(() => c.api('DELETE', '/api/v1/configs/contract-a')); return { params: { name: 'contract-a' }, body: { duration: 3 } }; },
    check: async (r) => assert.equal(r.json.config.duration, 3) },
  { op: 'config_put', status: 200, why: 'the same name again',
    request: async (c) => {
      await c.ok('PUT', '/api/v1/configs/contract-b', { duration: 3 });
      c.later(() => c.api('DELETE', '/api/v1/configs/contract-b'));
      return { params: { name: 'contract-b' }, body: { duration: 4 } };
    } },
  { op: 'config_put', status: 400, why: 'malformed JSON', request: async () => ({ params: { name: 'contract-c' }, body: MALFORMED }) },
  { op: 'config_put', status: 422, why: 'an invalid config', request: async () => ({ params: { name: 'contract-c' }, body: { mode: 'fly' } }),
    check: hasProblemAt('/mode') },
  { op: 'config_put', status: 422, why: 'a name of 129 characters', request: async () => ({ params: { name: 'n'.repeat(129) }, body: {} }) },
  { op: 'configs_list', status: 200, why: 'one saved config',
    request: async (c) => {
      await c.ok('PUT', '/api/v1/configs/contract-d', {});
      c.later(() => c.api('DELETE', '/api/v1/configs/contract-d'));
      return {};
    },
    check: async (r) => assert.ok(r.json.configs.some((x) => x.name === 'contract-d')) },
  { op: 'config_get', status: 200, why: 'a saved config',
    request: async (c) => {
      await c.ok('PUT', '/api/v1/configs/contract-e', { mode: 'path' });
      c.later(() => c.api('DELETE', '/api/v1/configs/contract-e'));
      return { params: { name: 'contract-e' } };
    },
    check: async (r) => assert.equal(r.json.config.mode, 'path') },
  { op: 'config_get', status: 404, why: 'an unknown name', request: async () => ({ params: { name: NONE } }) },
  { op: 'config_delete', status: 204, why: 'a saved config',
    request: async (c) => { await c.ok('PUT', '/api/v1/configs/contract-f', {}); return { params: { name: 'contract-f' } }; } },
  { op: 'config_delete', status: 404, why: 'an unknown name', request: async () => ({ params: { name: NONE } }) },

  { op: 'runs_list', status: 200, why: 'a finished and a faulted run',
    request: async (c) => {
      c.finishedRun ??= await c.recordedRun(await c.session('finished'));
      c.faultedRun ??= await c.recordedRun(await c.session('faulted'));
      return {};
    },
    check: async (r, c) => {
      const byId = new Map(r.json.runs.map((run) => [run.id, run]));
      assert.equal(byId.get(c.finishedRun.id).stop_reason, 'duration');
      assert.equal(byId.get(c.faultedRun.id).stop_reason, 'fault');
    } },
  { op: 'runs_list', status: 200, why: 'filtered by mode and plant, newest first, with summaries',
    request: async (c) => {
      c.finishedRun ??= await c.recordedRun(await c.session('finished'));
      return { query: { mode: 'trajectory', plant: 'ideal', limit: 5 } };
    },
    check: async (r) => {
      assert.ok(r.json.runs.length >= 1 && r.json.runs.length <= 5);
      for (const run of r.json.runs) {
        assert.equal(run.mode, 'trajectory');
        assert.equal(run.plant, 'ideal');
        assert.ok(run.summary && !('config' in run));
      }
    } },
  { op: 'runs_list', status: 422, why: 'an unknown mode', request: async () => ({ query: { mode: 'orbit' } }) },
  { op: 'runs_list', status: 422, why: 'a limit of 0', request: async () => ({ query: { limit: 0 } }) },
  { op: 'run_get', status: 200, why: 'a faulted robot run keeps why',
    request: async (c) => {
      c.faultedRun ??= await c.recordedRun(await c.session('faulted'));
      return { params: { id: c.faultedRun.id } };
    },
    check: async (r) => {
      assert.equal(r.json.state, 'faulted');
      assert.equal(r.json.stop_reason, 'fault');
      assert.match(r.json.fault, /encoder/);
      assert.equal(r.json.metrics.fault, r.json.fault);
      assert.match(r.json.robot, /^raw-/);
    } },
  { op: 'run_get', status: 404, why: 'an unknown id', request: async () => ({ params: { id: 999999999 } }) },
  { op: 'run_get', status: 404, why: 'not a number', request: async () => ({ params: { id: 'abc' } }) },
  { op: 'run_frames', status: 200, why: 'every frame of a finished run',
    request: async (c) => {
      c.finishedRun ??= await c.recordedRun(await c.session('finished'));
      return { params: { id: c.finishedRun.id } };
    },
    check: async (r) => assert.equal(r.json.frames.length, SHORT.duration / 0.05) },
  { op: 'run_frames', status: 404, why: 'an unknown id', request: async () => ({ params: { id: 999999999 } }) },
  { op: 'run_identify', status: 200, why: 'a finished run\'s frames fitted',
    request: async (c) => {
      c.finishedRun ??= await c.recordedRun(await c.session('finished'));
      return { params: { id: c.finishedRun.id } };
    },
    check: async (r, c) => { assert.equal(r.json.run, c.finishedRun.id); assert.equal(typeof r.json.ok, 'boolean'); } },
  { op: 'run_identify', status: 400, why: 'malformed JSON', request: async (c) => {
    c.finishedRun ??= await c.recordedRun(await c.session('finished'));
    return { params: { id: c.finishedRun.id }, body: MALFORMED };
  } },
  { op: 'run_identify', status: 404, why: 'an unknown id', request: async () => ({ params: { id: 999999999 } }) },
  { op: 'run_identify', status: 422, why: 'a field it does not know', request: async (c) => {
    c.finishedRun ??= await c.recordedRun(await c.session('finished'));
    return { params: { id: c.finishedRun.id }, body: { x: 1 } };
  }, check: hasProblemAt('/x') },
  { op: 'run_mcap', status: 200, why: 'a stored run as an MCAP file',
    request: async (c) => {
      c.finishedRun ??= await c.recordedRun(await c.session('finished'));
      return { params: { id: c.finishedRun.id } };
    },
    check: async (r) => {
      assert.match(r.headers.get('content-disposition'), /^attachment; filename="run-\d+\.mcap"$/);
      assert.ok(r.text.slice(1).startsWith('MCAP0\r\n') && r.text.endsWith('MCAP0\r\n'), 'the MCAP magic first and last');
    } },
  { op: 'run_mcap', status: 404, why: 'an unknown id', request: async () => ({ params: { id: 999999999 } }) },
];
