// The API's contract, held against the real ddrive-server: every case of cases.mjs, the
// responses every route shares (401, 405, 413, 429), and every WebSocket message, validated by
// ajv against api/openapi.yaml. A route of the server's table (GET /metrics lists it) without
// an operation in the spec, or without a case for each status the spec declares for it, fails.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { cases } from './cases.mjs';
import { Context } from './context.mjs';
import { Stream, eventually, request, startSerialPair, startServer } from './server.mjs';
import { Spec, mediaType } from './spec.mjs';

const spec = new Spec();
const BODY_LIMIT = 65536;  // [bytes], --body-limit: a 413 costs a 64 KiB body
const MAX_SESSIONS = 48;  // --max-sessions: above what any case holds at once
const PLACEHOLDER = 'none';  // path parameters where the route answers before looking them up

let main;  // --emulate 1, a serial device, small limits
let limited;  // every request after the first is above its rate limit
let serial;
let context;
let monitor;  // a fleet stream open for the whole run: every message it gets is checked
const covered = new Map();  // operationId -> statuses a case produced
const kinds = new Map();  // union schema -> branches seen
const messageErrors = [];

function cover(operationId, status) {
  if (!covered.has(operationId)) covered.set(operationId, new Set());
  covered.get(operationId).add(String(status));
}

function target(route, params = {}, query) {
  let out = route.replace(/\{(\w+)\}/g, (_, name) => encodeURIComponent(String(params[name] ?? PLACEHOLDER)));
  if (query) out += `?${new URLSearchParams(Object.entries(query).map(([k, v]) => [k, String(v)]))}`;
  return out;
}

// Checks each message of an operation's stream against its union of message schemas and
// notes which branch it is; failures are kept for the summary test and fail the case too.
function messageChecker(operationId, failures) {
  const union = spec.streamUnion(operationId);
  const branches = spec.branches(union);
  if (!kinds.has(union)) kinds.set(union, new Set());
  return (message) => {
    const problem = spec.check(spec.component(union), message);
    const matched = branches.filter((b) => spec.check(b.schema, message) === null).map((b) => b.name);
    if (problem || matched.length !== 1) {
      const text = `${operationId}: ${JSON.stringify(message).slice(0, 300)}\n  ${problem || `matches ${matched.join(', ') || 'no message schema'}`}`;
      messageErrors.push(text);
      failures?.push(text);
      return;
    }
    kinds.get(union).add(matched[0]);
  };
}

// The response against what the spec declares for the operation and status.
function conforms(operationId, response) {
  const declared = spec.response(operationId, response.status);
  assert.ok(declared, `${operationId} does not declare ${response.status} (${response.text.slice(0, 300)})`);
  for (const [name, header] of Object.entries(declared.headers || {})) {
    if (header.required) assert.ok(response.headers.get(name), `${operationId} ${response.status}: no ${name} header`);
  }
  if (!declared.content) {
    assert.equal(response.text, '', `${operationId} ${response.status}: a body where none is declared`);
    cover(operationId, response.status);
    return;
  }
  const type = response.headers.get('content-type');
  const schema = spec.responseSchema(declared, type);
  assert.ok(schema !== undefined, `${operationId} ${response.status}: ${type} is not a declared media type`);
  const json = mediaType(type).endsWith('json');
  if (json) assert.ok(response.json !== undefined, `${operationId} ${response.status}: not JSON: ${response.text.slice(0, 200)}`);
  const problem = spec.check(schema, json ? response.json : response.text);
  assert.equal(problem, null, `${operationId} ${response.status}: ${problem}\n  ${response.text.slice(0, 400)}`);
  cover(operationId, response.status);
}

// What the route answers for a path, not an operation (405, 421, ...): a problem document.
function isProblem(response) {
  assert.equal(mediaType(response.headers.get('content-type')), 'application/problem+json');
  assert.equal(spec.check(spec.component('Problem'), response.json), null, response.text);
  assert.equal(response.json.status, response.status);
}

async function runCase(kase) {
  const op = spec.operation(kase.op);
  try {
    const req = kase.request ? await kase.request(context) : {};
    const at = target(op.path, req.params, req.query);
    const token = req.token !== false;
    if (op.websocket && (kase.talk || kase.upgrade)) {
      const failures = [];
      const stream = await Stream.open(main, at, { token, origin: req.origin, onMessage: messageChecker(op.operationId, failures) });
      if (kase.upgrade) {
        assert.ok(stream.refused, `${op.operationId}: the upgrade was accepted`);
        assert.equal(stream.status, kase.status, stream.text);
        conforms(op.operationId, stream);
        return;
      }
      assert.ok(!stream.refused, `${op.operationId}: refused with ${stream.status} ${stream.text}`);
      cover(op.operationId, 101);
      const send = stream.send.bind(stream);
      const commands = spec.requestSchema(op.operationId);
      stream.send = (message, { invalid = false } = {}) => {
        if (!invalid) assert.equal(spec.check(commands, message), null, `a client message the spec refuses: ${JSON.stringify(message)}`);
        send(message);
      };
      try {
        await kase.talk(context, stream, req.params || {});
      } finally {
        await stream.close();
      }
      assert.deepEqual(failures, []);
      return;
    }
    const headers = { ...(req.headers || {}) };
    const success = kase.status >= 200 && kase.status < 300;
    if (success && req.body !== undefined && typeof req.body === 'object') {
      const type = headers['Content-Type'] || 'application/json';
      const schema = spec.requestSchema(op.operationId, type);
      assert.ok(schema, `${op.operationId} declares no ${type} request body`);
      assert.equal(spec.check(schema, req.body), null, `a request the spec refuses but the case expects to succeed`);
    }
    const response = await request(main, op.method, at, { body: req.body, headers, token });
    assert.equal(response.status, kase.status, response.text.slice(0, 500));
    conforms(op.operationId, response);
    if (kase.check) await kase.check(response, context, req);
  } finally {
    await context.cleanup();
  }
}

before(async () => {
  serial = await startSerialPair();
  main = await startServer(['--emulate', '1', '--serial', serial.device, '--body-limit', String(BODY_LIMIT),
    '--max-sessions', String(MAX_SESSIONS), '--max-batch-steps', '10000']);
  limited = await startServer(['--rate-limit', '0.001', '--rate-burst', '1']);
  const emu = await eventually(async () => {
    const { json } = await request(main, 'GET', '/api/v1/robots');
    return json?.robots.find((r) => r.id.startsWith('emu') && r.connected)?.id;
  }, 20000, 'the emulated robot');
  context = new Context({ spec, main, serial, emu, maxSessions: MAX_SESSIONS });
  monitor = await Stream.open(main, '/api/v1/stream', { onMessage: messageChecker('fleet_stream') });
});

after(async () => {
  await monitor?.close();
  await main?.stop();
  await limited?.stop();
  await serial?.stop();
});

test('every object the server sends is closed: a field the spec does not name fails', () => {
  assert.deepEqual(spec.openObjects(), []);
});

for (const kase of cases) {
  test(`${kase.op} ${kase.status}: ${kase.why}`, () => runCase(kase));
}

// ---- the responses every route shares --------------------------------------------------

for (const op of spec.operations.filter((o) => o.responses['401'])) {
  test(`${op.operationId} 401: no token`, async () => {
    const response = await request(main, op.method, target(op.path), { token: false });
    assert.equal(response.status, 401, response.text);
    conforms(op.operationId, response);
  });
}

for (const op of spec.operations.filter((o) => o.responses['413'])) {
  test(`${op.operationId} 413: a body above --body-limit`, async () => {
    const body = JSON.stringify({ pad: 'x'.repeat(BODY_LIMIT) });
    const response = await request(main, op.method, target(op.path), { body });
    assert.equal(response.status, 413, response.text);
    conforms(op.operationId, response);
  });
}

test('the rate-limited server\'s one request within its limit', async () => {
  assert.equal((await request(limited, 'GET', '/api/v1/curves')).status, 200);
});
for (const op of spec.operations.filter((o) => o.responses['429'])) {
  test(`${op.operationId} 429: above the rate limit`, async () => {
    const response = await request(limited, op.method, target(op.path));
    assert.equal(response.status, 429, response.text);
    conforms(op.operationId, response);
  });
}

for (const route of Object.keys(spec.doc.paths)) {
  const allowed = spec.methods(route);
  const other = ['PUT', 'PATCH', 'DELETE', 'POST', 'GET'].find((m) => !allowed.includes(m));
  test(`${route} 405: ${other}, a method the path does not take`, async () => {
    const response = await request(main, other, target(route));
    assert.equal(response.status, 405, response.text);
    isProblem(response);
    assert.deepEqual(response.headers.get('allow').split(', ').sort(), [...allowed].sort());
  });
}

// ---- what the run must have covered ----------------------------------------------------

test('every route of the server has its operation in the spec, and a case for each declared status', async () => {
  const { text } = await request(main, 'GET', '/metrics');
  const routes = [...text.matchAll(/^ddrive_http_route_info\{route="([^"]+)",method="([^"]+)",path="([^"]+)"\} 1$/gm)]
    .map(([, name, method, path]) => ({ name, method, path }));
  assert.ok(routes.length >= 38, `the route listing of GET /metrics has ${routes.length} routes`);
  const problems = [];
  for (const route of routes) {
    const op = spec.byId.get(route.name);
    if (!op) {
      problems.push(`${route.method} ${route.path} (${route.name}): no operation with this operationId in api/openapi.yaml`);
      continue;
    }
    if (op.method !== route.method || op.path !== route.path) {
      problems.push(`${route.name}: the spec has ${op.method} ${op.path}, the server ${route.method} ${route.path}`);
    }
    const done = covered.get(route.name) || new Set();
    const declared = Object.keys(op.responses);
    if (!declared.some((s) => (s.startsWith('2') || s === '101') && done.has(s))) {
      problems.push(`${route.name}: no contract case for a success (cases.mjs)`);
    }
    for (const status of declared.filter((s) => !done.has(s))) {
      problems.push(`${route.name}: the spec declares ${status}, no contract case produced it`);
    }
  }
  const served = new Set(routes.map((r) => r.name));
  for (const op of spec.operations.filter((o) => !served.has(o.operationId))) {
    problems.push(`${op.method} ${op.path} (${op.operationId}): in the spec, not in the server's route table`);
  }
  assert.deepEqual(problems, []);
  console.log(`contract: ${routes.length} routes, ${[...covered.values()].reduce((n, s) => n + s.size, 0)} (route, status) pairs covered`);
});

test('every kind of WebSocket message came, and every message conformed', () => {
  const missing = [];
  for (const union of ['SessionStreamMessage', 'FleetStreamMessage']) {
    for (const { name } of spec.branches(union)) {
      if (!kinds.get(union)?.has(name)) missing.push(`${union}: no ${name} seen`);
    }
  }
  assert.deepEqual(messageErrors, []);
  assert.deepEqual(missing, []);
});
