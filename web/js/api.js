// REST client for /api/v1: bearer token, JSON bodies, problem+json errors.

const TOKEN_KEY = 'ddrive.token';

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

// An HTTP error. `problems` lists {pointer, detail} for each field the server names.
export class ApiError extends Error {
  constructor(status, body) {
    const problem = typeof body === 'object' && body ? body : { detail: String(body || '') };
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.title = problem.title || '';
    this.detail = problem.detail || '';
    this.problems = collectProblems(problem);
  }
}

// Accepts the shapes RFC 9457 servers use: a top-level "pointer", an "errors" or
// "invalid-params" list of {pointer|name|field, detail|reason|message}.
function collectProblems(problem) {
  const out = [];
  const list = problem.errors || problem['invalid-params'] || problem.invalid_params;
  if (Array.isArray(list)) {
    for (const e of list) {
      const pointer = e.pointer ?? e.name ?? e.field ?? '';
      out.push({ pointer: String(pointer), detail: e.detail || e.reason || e.message || problem.detail || '' });
    }
  }
  const pointer = problem.pointer ?? problem.field;
  if (pointer !== undefined && !out.some((p) => p.pointer === pointer)) {
    out.unshift({ pointer: String(pointer), detail: problem.detail || problem.title || '' });
  }
  return out;
}

// The list inside a response, whether the server sends a bare array or wraps it.
export function listOf(body, ...keys) {
  if (Array.isArray(body)) return body;
  for (const key of [...keys, 'items', 'data']) {
    if (body && Array.isArray(body[key])) return body[key];
  }
  return [];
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
      init.body = typeof body === 'string' ? body : JSON.stringify(body);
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
    return { status: response.status, headers: response.headers, body: parsed };
  }

  async get(path, opts) { return (await this.request('GET', path, opts)).body; }
  async post(path, body, opts) { return (await this.request('POST', path, { ...opts, body })).body; }

  curves() { return this.get('/api/v1/curves').then((b) => listOf(b, 'curves')); }
  presets() { return this.get('/api/v1/presets').then((b) => listOf(b, 'presets')); }
  sessions() { return this.get('/api/v1/sessions').then((b) => listOf(b, 'sessions')); }
  session(id) { return this.get(`/api/v1/sessions/${encodeURIComponent(id)}`); }

  // Creates a session and returns its id (from the body, or the Location header).
  async createSession(config) {
    const { headers, body } = await this.request('POST', '/api/v1/sessions', { body: config });
    const id = body?.id ?? body?.session?.id ?? (headers.get('Location') || '').split('/').pop();
    if (id === undefined || id === '') throw new Error('the server returned no session id');
    return { id: String(id), body };
  }

  action(id, verb, body) {
    return this.post(`/api/v1/sessions/${encodeURIComponent(id)}/${verb}`, body);
  }
  start(id, rate) { return this.action(id, 'start', { rate: rate === 'max' ? 'max' : Number(rate) }); }
  stop(id) { return this.action(id, 'stop'); }
  pause(id) { return this.action(id, 'pause'); }
  patch(id, changes) {
    return this.request('PATCH', `/api/v1/sessions/${encodeURIComponent(id)}`, { body: changes }).then((r) => r.body);
  }
  remove(id) { return this.request('DELETE', `/api/v1/sessions/${encodeURIComponent(id)}`); }

  // Frames of a session, optionally a step range [from, to).
  async frames(id, range = {}) {
    const query = rangeQuery(range);
    const body = await this.get(`/api/v1/sessions/${encodeURIComponent(id)}/frames${query}`);
    return listOf(body, 'frames');
  }

  framesCsv(id) {
    return this.get(`/api/v1/sessions/${encodeURIComponent(id)}/frames`, { accept: 'text/csv' });
  }
}

function rangeQuery({ from, to } = {}) {
  const params = new URLSearchParams();
  if (from !== undefined) params.set('from', String(from));
  if (to !== undefined) params.set('to', String(to));
  const s = params.toString();
  return s ? `?${s}` : '';
}
