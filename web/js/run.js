// The run shown in the Simulation view and what can be done with it: a live session (created
// from the form, opened from the sessions or robots view) with its stream, or a run the page
// only holds (a recorded run from the history). It owns the run's state and frames; what is
// drawn of them is the page's business (the `ui` callbacks).

import { ApiError } from './api.js';
import { LatestClaim } from './claims.js';
import { SessionStream } from './stream.js';

export const TERMINAL = new Set(['finished', 'stopped', 'faulted', 'deleted']);

export class RunController {
  // ui: {robot(), rate(), onReset(config), onConfig(config), onFrames(), onState(state),
  //      onStatus(status), onOpen(sessionId), showError(error), showFormErrors(problems,
  //      message), robotsChanged()}
  constructor({ api, store, form, check, ui }) {
    this.api = api;
    this.store = store;
    this.form = form;
    this.check = check;
    this.ui = ui;
    this.run = {
      id: null,         // the session shown, null for none (or a run only the page holds)
      record: null,     // the recorded run shown: {id, session}
      state: '',
      config: null,     // the config of the run shown
      robot: null,      // the robot driving it, null for the simulated plant
      stream: null,
      metrics: null,    // the server's metrics once the run is over
      cursor: null,     // timeline index, null follows the run
      replay: null,     // {start, t0, rate} while replaying
      ticket: null,
    };
    this.requests = new LatestClaim();  // requests for the run to show (see claim())
  }

  // A request for what the run shown is to be (an Open, Plot path, leaving the run): returns
  // whether it still holds, i.e. no request was made since. Answers come back in any order; one
  // to a request that no longer holds is dropped, so a slow answer to an older click never
  // replaces what was asked for after it.
  claim() {
    return this.requests.claim();
  }

  // A session that runs now (or waits to).
  running() {
    const r = this.run;
    return r.id !== null && !TERMINAL.has(r.state) && r.state !== '';
  }

  // Something is shown whose timeline can be scrubbed.
  over() { return TERMINAL.has(this.run.state); }

  setState(state) {
    const r = this.run;
    r.state = state;
    if (TERMINAL.has(state) && r.id && !r.metrics && state !== 'deleted') this.fetchMetrics(r.id);
    this.ui.onState(state);
  }

  async fetchMetrics(id) {
    try {
      const s = await this.api.session(id);
      if (id === this.run.id && s.metrics) { this.run.metrics = s.metrics; this.ui.onFrames(); }
    } catch { /* the live figures stay */ }
  }

  // Shows session `id`; resolves once its stream has sent the history (or after 3 s).
  attach(id, config, state = 'created', robot = null) {
    const r = this.run;
    r.stream?.close();
    r.robot = robot;
    r.record = null;
    let ready;
    const connected = new Promise((resolve) => { ready = resolve; setTimeout(resolve, 3000); });
    r.id = id;
    r.metrics = null;
    this.ui.onOpen(id);
    this.ui.onReset(config);
    this.setState(state);
    const ticket = {};  // tells this stream's callbacks from those of one already left
    r.ticket = ticket;
    const mine = (fn) => (...args) => { if (r.ticket === ticket) fn(...args); };
    r.stream = new SessionStream(this.api, id, {
      onReset: mine((cfg) => {
        r.metrics = null;
        this.ui.onReset(cfg || r.config);
        ready();
      }),
      onConfig: mine((cfg) => this.ui.onConfig(cfg)),
      onFrames: mine((frames) => {
        for (const f of frames) this.store.push(f);
        this.ui.onFrames();
      }),
      onState: mine((s, m) => {
        if (m.metrics) r.metrics = m.metrics;
        if (s !== r.state) this.setState(s);
      }),
      onError: mine((problem) => this.ui.showError(new ApiError(problem.status || 400, problem))),
      onStatus: mine((status) => this.ui.onStatus(status)),
    });
    return connected;
  }

  // Leaves the run that is shown (a session stays on the server).
  detach() {
    this.claim();
    const r = this.run;
    r.stream?.close();
    Object.assign(r, { stream: null, ticket: null, id: null, record: null, robot: null, config: null, metrics: null });
    this.ui.onOpen(null);
    this.ui.onReset(null);
    this.setState('');
    this.ui.onStatus('idle');
  }

  // Plot path: a new session from the form, bound to the robot chosen, started at the rate.
  async plotPath() {
    const { api, form, check, ui } = this;
    // An Open still waiting for its answer gives way to the new run, and a request made while
    // this one waits (an Open, leaving the run, another Plot path) wins over it in turn.
    const holds = this.claim();
    form.clearErrors();
    // A check still waiting brings the reference path, which frames the plot for the run.
    if (check.pending) await check.now();
    if (!holds()) return;
    form.clearErrors();
    const config = form.read();
    const robot = ui.robot();
    try {
      if (this.running()) await api.stop(this.run.id).catch(() => {});
      if (!holds()) return;
      // The preview stays on for the run when it shows the run's own reference.
      if (!check.shows(config)) check.clearPreview();
      const { id } = await api.createSession(config);
      // A session nobody waits for any more is deleted before it starts: none is left
      // behind created and unseen, holding its robot.
      const abandon = () => {
        api.remove(id).then(() => { if (robot) ui.robotsChanged(); }).catch(() => {});
      };
      if (!holds()) return abandon();
      // A robot drives the session from its first step: bound while it is still created.
      if (robot) {
        try {
          await api.bind(id, robot);
        } catch (error) {
          api.remove(id).catch(() => {});
          throw error;
        }
        if (!holds()) return abandon();
        ui.robotsChanged();
      }
      // Start once the stream is up, so every step streams in rather than arriving as history.
      await this.attach(id, config, 'created', robot || null);
      if (!holds()) return abandon();
      try {
        await api.start(id, ui.rate());
      } catch (error) {
        // A bound session that did not start would hold its robot: delete it.
        if (robot) api.remove(id).then(() => ui.robotsChanged()).catch(() => {});
        throw error;
      }
      if (this.run.id === id && this.run.state === 'created') this.setState('running');
    } catch (error) {
      if (!holds()) return;  // the answer to a request given up speaks over nothing
      if (error instanceof ApiError && (error.status === 422 || error.status === 400 || (error.status === 409 && robot))) {
        ui.showFormErrors(error.problems.length ? error.problems : [{ pointer: '/robot', detail: error.message }], error.message);
      } else {
        ui.showError(error);
      }
    }
  }

  // Pause, or resume with the LQR weights and tolerance now in the form (retuning mid-run).
  async pauseOrResume() {
    const { api, form, ui } = this;
    const id = this.run.id;
    if (!id) return;
    try {
      if (this.run.state === 'running') {
        await api.pause(id);
        return;
      }
      const config = form.read();
      const changes = { lqr: config.lqr, tolerance: config.tolerance };
      form.clearErrors();
      try {
        await api.patch(id, changes);
        this.run.config = { ...this.run.config, ...changes };
      } catch (error) {
        if (error instanceof ApiError && error.status === 422) { ui.showFormErrors(error.problems, error.message); return; }
        throw error;
      }
      await api.start(id, ui.rate());
    } catch (error) { ui.showError(error); }
  }

  async end() {
    if (!this.run.id) return;
    try { await this.api.stop(this.run.id); } catch (error) { this.ui.showError(error); }
  }

  // A session from the sessions or robots view: its config goes into the form.
  async openSession(id) {
    const holds = this.claim();
    try {
      const s = await this.api.session(id);
      if (!holds()) return;
      this.check.clearPreview();
      this.form.load(s.config);
      this.attach(String(id), s.config, s.state, s.robot);
    } catch (error) { if (holds()) this.ui.showError(error); }
  }

  // A recorded run from the history: its frames, config and metrics, over at once.
  async openRecord(runId) {
    const { api, ui } = this;
    const holds = this.claim();
    try {
      const [record, frames] = await Promise.all([api.run(runId), api.runFrames(runId)]);
      if (!holds()) return;
      this.show(record.config, frames, record.metrics, record.state, { id: record.id, session: record.session }, record.robot);
    } catch (error) { if (holds()) ui.showError(error); }
  }

  // Shows a run the page holds whole (no stream).
  show(config, frames, metrics, state, record, robot = null) {
    const r = this.run;
    r.stream?.close();
    Object.assign(r, { stream: null, ticket: null, id: null, record, robot });
    this.check.clearPreview();
    if (config) this.form.load(config);
    this.ui.onOpen(null);
    this.ui.onReset(config);
    r.metrics = metrics;
    for (const f of frames) this.store.push(f);
    this.ui.onFrames();
    this.setState(state);
    this.ui.onStatus('recorded');
  }
}
