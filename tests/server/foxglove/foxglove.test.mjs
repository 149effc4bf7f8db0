// The live Foxglove connection (GET /foxglove, subprotocol foxglove.websocket.v1) held against
// the real ddrive-server by the protocol's own client, @foxglove/ws-protocol's FoxgloveClient
// (what Foxglove connects with): serverInfo and the advertise of every session's channels, a
// subscription's messages in step order and equal to the frames the API records, sessions
// advertised as they are created and unadvertised as they are deleted, status errors for an
// unknown channel or a malformed message with the connection kept, and the upgrade's rules
// (token, Origin, subprotocol).

import assert from 'node:assert/strict';
import path from 'node:path';
import { createRequire } from 'node:module';
import { after, before, test } from 'node:test';
import { fileURLToPath } from 'node:url';
import { TOKEN, eventually, request, startServer } from '../../api/contract/server.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, '..', '..', '..', 'web', 'package.json'));
const { FoxgloveClient, StatusLevel } = require('@foxglove/ws-protocol');
const WebSocket = require('ws');

let server;
before(async () => { server = await startServer(); });
after(async () => { await server?.stop(); });

async function ok(method, target, body) {
  const response = await request(server, method, target, { body });
  assert.ok(response.status >= 200 && response.status < 300, `${method} ${target}: ${response.status} ${response.text}`);
  return response.json;
}

// A FoxgloveClient on a `ws` socket, with everything it hears kept in order.
async function connect({ token = TOKEN } = {}) {
  const ws = new WebSocket(`ws://127.0.0.1:${server.port}/foxglove?token=${token}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const heard = { serverInfo: [], advertise: [], unadvertise: [], status: [], message: [], errors: [] };
  const channels = new Map();  // id -> channel
  client.on('serverInfo', (info) => heard.serverInfo.push(info));
  client.on('advertise', (list) => {
    heard.advertise.push(list);
    for (const channel of list) channels.set(channel.id, channel);
  });
  client.on('unadvertise', (ids) => {
    heard.unadvertise.push(ids);
    for (const id of ids) channels.delete(id);
  });
  client.on('status', (status) => heard.status.push(status));
  client.on('message', (message) => heard.message.push(message));
  client.on('error', (error) => heard.errors.push(error));
  const closed = new Promise((resolve) => client.on('close', resolve));
  await new Promise((resolve, reject) => {
    client.on('open', resolve);
    ws.once('error', reject);
  });
  assert.equal(ws.protocol, 'foxglove.websocket.v1');
  const topic = (name) => [...channels.values()].find((c) => c.topic === name);
  return {
    ws, client, heard, channels, topic, closed,
    messagesOf: (subscription) => heard.message.filter((m) => m.subscriptionId === subscription)
      .map((m) => ({ timestamp: m.timestamp, data: JSON.parse(new TextDecoder().decode(m.data)) })),
    async close() {
      client.close();
      await closed;
    },
  };
}

test('serverInfo, then every session\'s channels advertised with their schemas', async () => {
  const { id } = await ok('POST', '/api/v1/sessions', { duration: 600 });
  const fox = await connect();
  try {
    await eventually(() => fox.heard.serverInfo.length === 1 && fox.topic(`/sessions/${id}/log`), 5000, 'serverInfo and the advertise');
    assert.equal(fox.heard.serverInfo[0].name, 'ddrive');
    const expected = { pose: 'foxglove.PoseInFrame', pose_true: 'foxglove.PoseInFrame', reference: 'foxglove.PoseInFrame',
      frame: 'ddrive.Frame', scene: 'foxglove.SceneUpdate', log: 'foxglove.Log' };
    for (const [name, schemaName] of Object.entries(expected)) {
      const channel = fox.topic(`/sessions/${id}/${name}`);
      assert.ok(channel, name);
      assert.equal(channel.encoding, 'json');
      assert.equal(channel.schemaName, schemaName);
      assert.equal(channel.schemaEncoding, 'jsonschema');
      assert.equal(JSON.parse(channel.schema).title, schemaName);
    }
  } finally {
    await fox.close();
    await ok('DELETE', `/api/v1/sessions/${id}`);
  }
});

test('a session\'s pose and frames, in step order, equal to the recorded frames', async () => {
  const { id } = await ok('POST', '/api/v1/sessions', { duration: 600 });
  const fox = await connect();
  try {
    await eventually(() => fox.topic(`/sessions/${id}/frame`), 5000, 'the advertise');
    const pose = fox.client.subscribe(fox.topic(`/sessions/${id}/pose`).id);
    const frame = fox.client.subscribe(fox.topic(`/sessions/${id}/frame`).id);
    const scene = fox.client.subscribe(fox.topic(`/sessions/${id}/scene`).id);
    const log = fox.client.subscribe(fox.topic(`/sessions/${id}/log`).id);
    // The scene is sent on subscribing: the figure-8 reference curve.
    await eventually(() => fox.messagesOf(scene).length === 1, 5000, 'the scene');
    assert.ok(fox.messagesOf(scene)[0].data.entities[0].lines[0].points.length > 100);
    await new Promise((resolve) => setTimeout(resolve, 100));  // the subscriptions land first
    await ok('POST', `/api/v1/sessions/${id}/start`, { rate: 10 });
    await eventually(() => fox.messagesOf(frame).length >= 60, 10000, '60 frames');
    await ok('POST', `/api/v1/sessions/${id}/stop`);
    await eventually(() => fox.messagesOf(log).some((m) => m.data.message === 'run stopped'), 5000, 'the stop in the log');

    const { frames } = await ok('GET', `/api/v1/sessions/${id}/frames`);
    const got = fox.messagesOf(frame);
    const poses = fox.messagesOf(pose);
    assert.ok(got.length >= 60);
    // Every step once, in order, from the first: the subscription came before the start.
    assert.deepEqual(got.map((m) => m.data.step), frames.map((f) => f.step));
    got.forEach((m, i) => {
      assert.deepEqual(m.data, frames[i]);
      assert.equal(m.timestamp, BigInt(Math.round(frames[i].t * 1e9)));
    });
    assert.equal(poses.length, frames.length);
    poses.forEach((m, i) => {
      assert.equal(m.data.frame_id, 'world');
      assert.equal(m.data.pose.position.x, frames[i].x);
      assert.equal(m.data.pose.position.y, frames[i].y);
      assert.ok(Math.abs(2 * Math.atan2(m.data.pose.orientation.z, m.data.pose.orientation.w) - frames[i].theta) < 1e-12);
    });
    const logs = fox.messagesOf(log).map((m) => m.data);
    assert.equal(logs[0].message, 'run started');
    assert.equal(logs.at(-1).level, 3);  // WARNING: stopped by a user
    // Unsubscribed: no more messages on it.
    fox.client.unsubscribe(frame);
    assert.deepEqual(fox.heard.status, []);
  } finally {
    await fox.close();
    await ok('DELETE', `/api/v1/sessions/${id}`);
  }
});

test('a new session is advertised, a deleted one unadvertised', async () => {
  const fox = await connect();
  try {
    await eventually(() => fox.heard.advertise.length >= 1, 5000, 'the first advertise');
    const { id } = await ok('POST', '/api/v1/sessions', { duration: 600 });
    const pose = await eventually(() => fox.topic(`/sessions/${id}/pose`), 5000, 'the new session advertised');
    const ids = [...fox.channels.values()].filter((c) => c.topic.startsWith(`/sessions/${id}/`)).map((c) => c.id).sort((a, b) => a - b);
    assert.equal(ids.length, 6);
    fox.client.subscribe(pose.id);
    await ok('DELETE', `/api/v1/sessions/${id}`);
    await eventually(() => fox.heard.unadvertise.some((list) => list.length === 6), 5000, 'the unadvertise');
    assert.deepEqual(fox.heard.unadvertise.find((list) => list.length === 6).sort((a, b) => a - b), ids);
    assert.equal(fox.topic(`/sessions/${id}/pose`), undefined);
    // Its channel is gone: subscribing to it now is an unknown channel.
    fox.client.subscribe(pose.id);
    await eventually(() => fox.heard.status.length === 1, 5000, 'a status');
    assert.equal(fox.heard.status[0].level, StatusLevel.ERROR);
    assert.match(fox.heard.status[0].message, new RegExp(`unknown channel ${pose.id}`));
  } finally {
    await fox.close();
  }
});

test('an unknown channel or a malformed message gets a status error; the connection stays up', async () => {
  const { id } = await ok('POST', '/api/v1/sessions', { duration: 600 });
  const fox = await connect();
  try {
    await eventually(() => fox.topic(`/sessions/${id}/pose`), 5000, 'the advertise');
    fox.client.subscribe(987654321);
    fox.ws.send('not json');
    fox.ws.send(JSON.stringify({ op: 'subscribe', subscriptions: [{ id: 'x', channelId: 1 }] }));
    fox.ws.send(JSON.stringify({ op: 'getParameters', parameterNames: [] }));
    fox.ws.send(Buffer.from([1, 0, 0, 0, 0]));
    await eventually(() => fox.heard.status.length === 5, 5000, 'five statuses');
    assert.ok(fox.heard.status.every((s) => s.level === StatusLevel.ERROR), JSON.stringify(fox.heard.status));
    assert.match(fox.heard.status[0].message, /unknown channel 987654321/);
    assert.match(fox.heard.status[2].message, /\/subscriptions\/0\/id/);
    assert.match(fox.heard.status[3].message, /getParameters/);
    // Still up: a good subscription works.
    const pose = fox.client.subscribe(fox.topic(`/sessions/${id}/pose`).id);
    await new Promise((resolve) => setTimeout(resolve, 100));
    await ok('POST', `/api/v1/sessions/${id}/start`, { rate: 10 });
    await eventually(() => fox.messagesOf(pose).length >= 5, 10000, 'poses after the errors');
    assert.equal(fox.ws.readyState, WebSocket.OPEN);
    assert.deepEqual(fox.heard.errors, []);
  } finally {
    await fox.close();
    await ok('DELETE', `/api/v1/sessions/${id}`);
  }
});

// The HTTP status of an upgrade the server refuses (or 101).
function upgradeStatus({ token = TOKEN, protocols = ['foxglove.websocket.v1'], origin } = {}) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(`ws://127.0.0.1:${server.port}/foxglove${token ? `?token=${token}` : ''}`, protocols, { origin });
    ws.once('open', () => { ws.close(); resolve(101); });
    ws.once('unexpected-response', (req, response) => { response.resume(); resolve(response.statusCode); });
    ws.once('error', () => {});
    setTimeout(() => reject(new Error('no answer to the upgrade')), 5000);
  });
}

test('the upgrade: the token in the query, the API\'s Origin rules, the subprotocol', async () => {
  assert.equal(await upgradeStatus(), 101);
  assert.equal(await upgradeStatus({ token: '' }), 401);
  assert.equal(await upgradeStatus({ token: 'wrong' }), 401);
  assert.equal(await upgradeStatus({ origin: 'http://evil.example' }), 403);
  assert.equal(await upgradeStatus({ origin: server.url }), 101);
  assert.equal(await upgradeStatus({ protocols: ['something.else'] }), 400);
  // Without an upgrade: 426, as the API's streams answer.
  const plain = await request(server, 'GET', '/foxglove');
  assert.equal(plain.status, 426);
  assert.equal(plain.headers.get('upgrade'), 'websocket');
});
