// What the contract cases build their requests from: the servers, and resources in a wanted
// state (a session that is running, a robot without a calibration, a recorded run, ...). What a
// case makes is undone after it (cleanup()), so cases do not depend on each other's leftovers.

import assert from 'node:assert/strict';
import { RawRobot, eventually, request } from './server.mjs';

export const TERMINAL = ['finished', 'stopped', 'faulted'];

// The configs the cases run: short, so that a finished run takes a few ms at rate "max".
export const SHORT = { duration: 0.5 };
export const LONG = { duration: 600 };
// The fastest calibration the options allow: about 5 s on the emulated robot.
export const QUICK_CALIBRATION = { settle_time: 0.05, measure_time: 0.1, fit_points: 2 };

export class Context {
  constructor({ spec, main, serial, emu, maxSessions }) {
    this.spec = spec;
    this.main = main;  // --emulate 1, --serial, small limits
    this.serial = serial;  // the socat pair the main server has open
    this.emu = emu;  // the emulated robot's id
    this.maxSessions = maxSessions;  // its --max-sessions
    this.sessions = new Set();
    this.robots = [];
    this.robotCount = 0;
    this.undo = [];
  }

  api(method, target, options) { return request(this.main, method, target, options); }

  // A 2xx JSON answer, or an assertion failure naming what came back.
  async ok(method, target, body) {
    const response = await this.api(method, target, { body });
    assert.ok(response.status >= 200 && response.status < 300, `${method} ${target}: ${response.status} ${response.text}`);
    return response.json;
  }

  // A new session in `state` (created, running, paused, finished, stopped, faulted); its id.
  // `robot` binds it first (faulted binds a robot of its own that sends no encoder data).
  async session(state = 'created', { config = {}, robot } = {}) {
    const wanted = { ...(state === 'finished' ? SHORT : LONG), ...config };
    const created = await this.ok('POST', '/api/v1/sessions', wanted);
    const { id } = created;
    this.sessions.add(id);
    const at = `/api/v1/sessions/${id}`;
    const bound = state === 'faulted' ? (await this.rawRobot()).id : robot;
    if (bound) await this.ok('POST', `${at}/bind`, { robot: bound });
    if (state === 'created') return id;
    if (state === 'stopped') {
      await this.ok('POST', `${at}/stop`);
      return id;
    }
    await this.ok('POST', `${at}/start`, { rate: state === 'finished' ? 'max' : 1 });
    if (state === 'paused') await this.ok('POST', `${at}/pause`);
    if (state === 'finished' || state === 'faulted') await this.waitState(id, [state]);
    return id;
  }

  async waitState(id, states, timeout = 10000) {
    return eventually(async () => {
      const { json } = await this.api('GET', `/api/v1/sessions/${id}`);
      return json && states.includes(json.state) ? json : null;
    }, timeout, `session ${id} in ${states.join(' or ')}`);
  }

  // A robot connected by hand (see RawRobot), with a fresh id; closed after the case.
  async rawRobot() {
    const id = `raw-${process.pid}-${++this.robotCount}`;
    const robot = await RawRobot.connect(this.main, id);
    robot.id = id;
    this.robots.push(robot);
    await eventually(async () => (await this.api('GET', `/api/v1/robots/${id}`)).status === 200, 5000, `robot ${id}`);
    return robot;
  }

  // A robot the bridge knows that is no longer connected (and drives nothing).
  async goneRobot() {
    const robot = await this.rawRobot();
    await robot.close();
    await eventually(async () => (await this.api('GET', `/api/v1/robots/${robot.id}`)).json?.connected === false,
      5000, `robot ${robot.id} disconnected`);
    return robot.id;
  }

  // The record of a run that ended, once the server has stored its end (a run is listed from
  // its first batch on, `running` until the batch with its end).
  async recordedRun(sessionId) {
    return eventually(async () => {
      const { json } = await this.api('GET', '/api/v1/runs');
      return json?.runs.find((run) => run.session === sessionId && run.state !== 'running') || null;
    }, 10000, `the run record of session ${sessionId}`);
  }

  // Starts a calibration job on the emulated robot; aborted after the case if still running.
  async startCalibration(options = QUICK_CALIBRATION) {
    await this.ok('POST', `/api/v1/robots/${this.emu}/calibration`, options);
    this.later(async () => {
      await this.api('DELETE', `/api/v1/robots/${this.emu}/calibration/job`);
      await this.calibrationEnded();  // the robot is free again once the job has ended
    });
  }

  async calibrationEnded(robot = this.emu, timeout = 60000) {
    return eventually(async () => {
      const { json } = await this.api('GET', `/api/v1/robots/${robot}/calibration/job`);
      return json && (json.state === 'done' || json.state === 'failed') ? json : null;
    }, timeout, `the calibration job of ${robot} to end`);
  }

  // Runs `action` after the case.
  later(action) { this.undo.push(action); }

  async cleanup() {
    for (const action of this.undo.splice(0).reverse()) await action();
    for (const id of this.sessions) await this.api('DELETE', `/api/v1/sessions/${id}`);
    this.sessions.clear();
    for (const robot of this.robots.splice(0)) await robot.close();
  }
}
