// REST client for /api/v1: bearer token, JSON bodies, problem+json errors. Every call the
// dashboard makes goes through here, and each method returns what the server sends
// (api/openapi.yaml), unwrapped from its envelope where it has one.

const TOKEN_KEY = 'ddrive.token';
const enc = encodeURIComponent;

// The token comes from the startup URL (?token=… or #token=…) and is kept for this tab in
// sessionStorage; it is removed from the address bar so it is not bookmarked or shared.
export function takeToken() {
  const url = new URL(window.location.href);
  const hash = new URLSearchParams(url.hash.replace(/^#/, ''));
  const fromUrl = url.searchParams.get('token') || hash.get('token');
  if (fromUrl) {
    sessionStorage.setItem(TOKEN_KEY, fromUrl);
    url.searchParams.delete('token');
    hash.delete('token');
    url.hash = hash.toString();
    window.history.replaceState(null, '', url.toString());
  }
  return sessionStorage.getItem(TOKEN_KEY) || '';
}

export function storeToken(token) {
  sessionStorage.setItem(TOKEN_KEY, token);
}

// An HTTP error from the server's problem document (RFC 9457: type, title, status, detail,
// and for a bad field its `pointer` with `errors: [{pointer, detail}]`). `problems` lists the
// fields named; a body that is not a problem (a proxy's page) becomes the detail.
export class ApiError extends Error {
  constructor(status, body) {
    const problem = body && typeof body === 'object' ? body : { detail: String(body || '') };
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.title = problem.title || '';
    this.detail = problem.detail || '';
    this.problems = Array.isArray(problem.errors)
      ? problem.errors.map((e) => ({ pointer: String(e.pointer ?? ''), detail: e.detail || problem.detail || '' }))
      : (typeof problem.pointer === 'string' ? [{ pointer: problem.pointer, detail: problem.detail || '' }] : []);
  }
}

// Hands each of the error's problems to `place(pointer, text)` (the text leads with its
// pointer); what it does not place (it returns false), or without problems the status and
// message, comes back as one line.
export function placeProblems(error, place) {
  const loose = [];
  for (const { pointer, detail } of error.problems) {
    const text = detail.startsWith(pointer) ? detail : `${pointer}: ${detail}`;
    if (!place(pointer, text)) loose.push(text);
  }
  if (!error.problems.length) loose.push(`${error.status}: ${error.message}`);
  return loose.join('; ');
}

function query(params) {
  const q = new URLSearchParams();
  for (const [key, value] of Object.entries(params)) {
    if (value !== undefined && value !== null && value !== '') q.set(key, String(value));
  }
  const s = q.toString();
  return s ? `?${s}` : '';
}

export class Api {
  constructor(token = '', base = '') {
    this.token = token;
    this.base = base;
    this.onUnauthorized = null;
  }

  url(path) {
    return new URL(this.base + path, window.location.href).toString();
  }

  // A WebSocket URL on the same origin; browsers cannot send headers on upgrade, so the
  // token goes in the query.
  wsUrl(path) {
    const url = new URL(this.base + path, window.location.href);
    url.protocol = url.protocol === 'https:' ? 'wss:' : 'ws:';
    if (this.token) url.searchParams.set('token', this.token);
    return url.toString();
  }

  async request(method, path, { body, accept = 'application/json', signal } = {}) {
    const headers = { Accept: `${accept}, application/problem+json` };
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const init = { method, headers, signal };
    if (body !== undefined) {
      headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);
    }
    const response = await fetch(this.url(path), init);
    const type = response.headers.get('Content-Type') || '';
    const text = await response.text();
    let parsed = text;
    if (type.includes('json') && text) {
      try { parsed = JSON.parse(text); } catch { /* keep the text */ }
    }
    if (!response.ok) {
      if (response.status === 401 && this.onUnauthorized) this.onUnauthorized();
      throw new ApiError(response.status, parsed);
    }
    return parsed;
  }

  get(path, opts) { return this.request('GET', path, opts); }

  // A binary answer as a Blob (an MCAP file); errors as request()'s.
  async blob(path) {
    const headers = { Accept: 'application/octet-stream, application/problem+json' };
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const response = await fetch(this.url(path), { headers });
    if (!response.ok) {
      if (response.status === 401 && this.onUnauthorized) this.onUnauthorized();
      const text = await response.text();
      let parsed = text;
      try { parsed = JSON.parse(text); } catch { /* keep the text */ }
      throw new ApiError(response.status, parsed);
    }
    return response.blob();
  }
  post(path, body, opts) { return this.request('POST', path, { ...opts, body }); }

  // ---- catalog
  async curves() { return (await this.get('/api/v1/curves')).curves; }
  async presets() { return (await this.get('/api/v1/presets')).presets; }

  // ---- sessions
  async sessions() { return (await this.get('/api/v1/sessions')).sessions; }
  session(id) { return this.get(`/api/v1/sessions/${enc(id)}`); }
  // The new session (201, with its id).
  createSession(config) { return this.post('/api/v1/sessions', config); }
  start(id, rate) { return this.post(`/api/v1/sessions/${enc(id)}/start`, { rate: rate === 'max' ? 'max' : Number(rate) }); }
  pause(id) { return this.post(`/api/v1/sessions/${enc(id)}/pause`); }
  stop(id) { return this.post(`/api/v1/sessions/${enc(id)}/stop`); }
  patch(id, changes) { return this.request('PATCH', `/api/v1/sessions/${enc(id)}`, { body: changes }); }
  remove(id) { return this.request('DELETE', `/api/v1/sessions/${enc(id)}`); }
  // Binds a created session to a robot (null: back to the simulator).
  bind(id, robot) { return this.post(`/api/v1/sessions/${enc(id)}/bind`, { robot }); }
  // Frames of a session, optionally a step range [from, to).
  async frames(id, { from, to } = {}) {
    return (await this.get(`/api/v1/sessions/${enc(id)}/frames${query({ from, to })}`)).frames;
  }
  framesCsv(id) { return this.get(`/api/v1/sessions/${enc(id)}/frames`, { accept: 'text/csv' }); }
  // The run so far as an MCAP file (Foxglove opens it), a session's or a stored run's.
  sessionMcap(id) { return this.blob(`/api/v1/sessions/${enc(id)}/mcap`); }
  runMcap(id) { return this.blob(`/api/v1/runs/${enc(id)}/mcap`); }

  // ---- batch runs: {frames, metrics}; without frames only the check and the metrics.
  simulate(config, { frames = true } = {}) {
    return this.post(`/api/v1/simulate${frames ? '' : '?frames=false'}`, config);
  }
  // Whether the robot can follow a config's reference: {feasible, peak_ratio, worst_t,
  // worst_wheel, worst_demand, worst_limit, infeasible_fraction, uniform_time_scale,
  // scaled_peak_ratio}.
  feasibility(config, { signal } = {}) { return this.post('/api/v1/feasibility', config, { signal }); }

  // ---- scorecards: the standard suite {scenarios, variants, seeds}; a job {id, state, done,
  // total, result?} (the Scorecard {rows, summary, best} once done), started (202), polled,
  // cancelled (204).
  standardSuite() { return this.get('/api/v1/suites/standard'); }
  scorecardFigures() { return this.get('/api/v1/scorecard/figures'); }
  // The config one run of a suite is made with {config}: {suite, scenario, variant, seed}.
  scorecardRunConfig(request) { return this.post('/api/v1/scorecard/run-config', request); }
  // A config with a merge patch merged in as the scorecard merges a variant {config}; the
  // config's other fields as written.
  mergeConfig(config, patch) { return this.post('/api/v1/config/merge', { config, patch }); }
  startCompare(suite) { return this.post('/api/v1/compare/jobs', suite); }
  compareJob(id) { return this.get(`/api/v1/compare/jobs/${enc(id)}`); }
  cancelCompare(id) { return this.request('DELETE', `/api/v1/compare/jobs/${enc(id)}`); }
  startTune(document) { return this.post('/api/v1/tune/jobs', document); }
  // The job with the trace entries after the first `since` only (a live plot asks for the new ones).
  tuneJob(id, since = 0) { return this.get(`/api/v1/tune/jobs/${enc(id)}${since ? `?since=${since}` : ''}`); }
  cancelTune(id) { return this.request('DELETE', `/api/v1/tune/jobs/${enc(id)}`); }

  // ---- the software stop: {engaged, stopped}
  setEstop(engaged) { return this.post('/api/v1/estop', { engaged }); }

  // ---- robots: {robots, estop, refused}
  robots() { return this.get('/api/v1/robots'); }
  calibrate(id, options) { return this.post(`/api/v1/robots/${enc(id)}/calibration`, options); }
  calibrationJob(id) { return this.get(`/api/v1/robots/${enc(id)}/calibration/job`); }
  abortCalibration(id) { return this.request('DELETE', `/api/v1/robots/${enc(id)}/calibration/job`); }

  // ---- recorded runs: the list (newest first, each with its config's summary) filtered by
  // {mode, plant, robot, limit}; one run with its config; its frames.
  async runs(filter = {}) { return (await this.get(`/api/v1/runs${query(filter)}`)).runs; }
  run(id) { return this.get(`/api/v1/runs/${enc(id)}`); }
  async runFrames(id) { return (await this.get(`/api/v1/runs/${enc(id)}/frames`)).frames; }
}
