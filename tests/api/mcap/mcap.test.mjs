// ddrive's MCAP files read by the format's reference reader (@mcap/core, the TypeScript
// library Foxglove reads MCAP with): the files of a real ddrive-server (a finished session, a
// running one, a stored run) and of ddrive-sim --mcap. The indexed reader (footer, summary,
// chunk and message indexes) reads every message back equal to the frames the API serves;
// the CRCs hold (summary and chunks checked by the reader, the data section's here); a file
// cut inside a chunk, as a crash while writing leaves it, still reads with the stream reader
// up to its last whole chunk.

import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { after, before, test } from 'node:test';
import { fileURLToPath } from 'node:url';
import { TOKEN, eventually, request, startServer } from '../contract/server.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '..', '..', '..');
const require = createRequire(path.join(repo, 'web', 'package.json'));
const { McapIndexedReader, McapStreamReader } = require('@mcap/core');
const { loadDecompressHandlers } = require('@mcap/support');
const { crc32 } = require('@foxglove/crc');
const SIM_BIN = process.env.DDRIVE_SIM_BIN || path.join(repo, 'build', 'release', 'api', 'ddrive-sim');

const TOPICS = ['/ddrive/pose', '/ddrive/pose_true', '/ddrive/reference', '/ddrive/frame', '/ddrive/scene', '/ddrive/log'];
const REALISTIC = { motor_lag: 0.05, latency: 0.02, encoder_ticks: 360, wheel_speed_noise: 0.05, seed: 7 };

let server;
let decompressHandlers;

before(async () => {
  decompressHandlers = await loadDecompressHandlers();
  server = await startServer();
});
after(async () => { await server?.stop(); });

async function ok(method, target, body) {
  const response = await request(server, method, target, { body });
  assert.ok(response.status >= 200 && response.status < 300, `${method} ${target}: ${response.status} ${response.text}`);
  return response.json;
}

async function bytes(target) {
  const response = await fetch(server.url + target, { headers: { Authorization: `Bearer ${TOKEN}` } });
  assert.equal(response.status, 200, target);
  assert.equal(response.headers.get('content-type'), 'application/octet-stream');
  return new Uint8Array(await response.arrayBuffer());
}

// A session of `config` run to its end at rate max; its id.
async function finishedSession(config) {
  const { id } = await ok('POST', '/api/v1/sessions', config);
  await ok('POST', `/api/v1/sessions/${id}/start`, { rate: 'max' });
  await eventually(async () => ['finished', 'faulted'].includes((await ok('GET', `/api/v1/sessions/${id}`)).state), 20000, 'the run to end');
  return id;
}

function readable(data) {
  return {
    size: async () => BigInt(data.byteLength),
    read: async (offset, size) => data.subarray(Number(offset), Number(offset + size)),
  };
}

// Every message of the file by the indexed reader, by topic, CRCs checked.
async function readIndexed(data) {
  const reader = await McapIndexedReader.Initialize({ readable: readable(data), decompressHandlers });
  const byTopic = new Map(TOPICS.map((t) => [t, []]));
  const decoder = new TextDecoder();
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const topic = reader.channelsById.get(message.channelId).topic;
    byTopic.get(topic).push({ logTime: message.logTime, data: JSON.parse(decoder.decode(message.data)) });
  }
  return { reader, byTopic };
}

// The file's structure and CRCs, then every frame's messages against `frames`.
async function checkFile(data, frames, { truePose = false } = {}) {
  const { reader, byTopic } = await readIndexed(data);
  assert.equal(reader.header.profile, '');
  assert.equal(reader.header.library, 'ddrive');
  assert.deepEqual([...reader.channelsById.values()].map((c) => c.topic).sort(), [...TOPICS].sort());
  for (const channel of reader.channelsById.values()) {
    assert.equal(channel.messageEncoding, 'json');
    const schema = reader.schemasById.get(channel.schemaId);
    assert.equal(schema.encoding, 'jsonschema');
    JSON.parse(new TextDecoder().decode(schema.data));
  }
  assert.ok(reader.chunkIndexes.length >= 1);
  assert.ok(reader.chunkIndexes.every((c) => c.compression === 'zstd' && c.messageIndexOffsets.size > 0));
  // The data section's CRC (DataEnd) over every byte before DataEnd; the summary's was checked
  // by Initialize and each chunk's by readMessages.
  assert.equal(reader.dataSectionCrc, crc32(data.subarray(0, Number(reader.dataEndOffset))));
  const counts = Object.fromEntries([...reader.statistics.channelMessageCounts].map(([id, n]) => [reader.channelsById.get(id).topic, Number(n)]));
  assert.equal(counts['/ddrive/frame'], frames.length);
  assert.equal(Number(reader.statistics.messageCount), [...byTopic.values()].reduce((n, list) => n + list.length, 0));

  const ns = (t) => BigInt(Math.round(t * 1e9));
  const frameMessages = byTopic.get('/ddrive/frame');
  assert.equal(frameMessages.length, frames.length);
  frames.forEach((frame, i) => {
    assert.deepEqual(frameMessages[i].data, frame, `frame ${i}`);
    assert.equal(frameMessages[i].logTime, ns(frame.t));
  });
  const poses = byTopic.get('/ddrive/pose');
  const references = byTopic.get('/ddrive/reference');
  assert.equal(poses.length, frames.length);
  assert.equal(references.length, frames.length);
  frames.forEach((frame, i) => {
    const pose = poses[i].data;
    assert.equal(pose.frame_id, 'world');
    assert.equal(pose.pose.position.x, frame.x);
    assert.equal(pose.pose.position.y, frame.y);
    // The heading as a quaternion about z: theta = 2 atan2(z, w).
    assert.ok(Math.abs(2 * Math.atan2(pose.pose.orientation.z, pose.pose.orientation.w) - frame.theta) < 1e-12);
    assert.equal(BigInt(pose.timestamp.sec) * 1000000000n + BigInt(pose.timestamp.nsec), ns(frame.t));
    assert.equal(references[i].data.pose.position.x, frame.x_ref);
    assert.equal(references[i].data.pose.position.y, frame.y_ref);
  });
  const truePoses = byTopic.get('/ddrive/pose_true');
  if (truePose) {
    assert.equal(truePoses.length, frames.length);
    frames.forEach((frame, i) => assert.equal(truePoses[i].data.pose.position.x, frame.x_true));
  } else {
    assert.equal(truePoses.length, 0);
  }
  assert.equal(byTopic.get('/ddrive/scene').length, 1);
  const logs = byTopic.get('/ddrive/log');
  assert.ok(logs.length >= 1);
  if (frames.length > 0) assert.equal(logs[0].data.message, 'run started');
  for (const log of logs) assert.ok([2, 3, 4].includes(log.data.level));
  // Messages by time: the indexed reader's order is log time order.
  for (let i = 1; i < frameMessages.length; ++i) assert.ok(frameMessages[i].logTime > frameMessages[i - 1].logTime);
  return { reader, byTopic };
}

async function metadata(reader) {
  const out = {};
  for await (const record of reader.readMetadata()) out[record.name] = Object.fromEntries(record.metadata);
  return out;
}

test('a finished session: every frame back, the config in the metadata, the end in the log', async () => {
  const id = await finishedSession({ duration: 20 });
  const { frames } = await ok('GET', `/api/v1/sessions/${id}/frames`);
  const { config } = await ok('GET', `/api/v1/sessions/${id}`);
  const { reader, byTopic } = await checkFile(await bytes(`/api/v1/sessions/${id}/mcap`), frames);
  const meta = await metadata(reader);
  assert.deepEqual(JSON.parse(meta['ddrive.config'].config), config);
  assert.equal(meta['ddrive.run'].session, id);
  const logs = byTopic.get('/ddrive/log');
  assert.equal(logs.at(-1).data.message, 'run finished: duration reached');
  // The scene: the figure-8 reference curve, drawn from tau = 0 to the duration.
  const scene = byTopic.get('/ddrive/scene')[0].data;
  assert.equal(scene.entities[0].frame_id, 'world');
  assert.ok(scene.entities[0].lines[0].points.length > 100);
});

test('a path run on the realistic plant: the true pose, the waypoints reached, their discs', async () => {
  const waypoints = [[0.5, 0], [1, 0.5], [0.5, 1]];
  const id = await finishedSession({ mode: 'path', duration: 60, path: { waypoints }, plant: REALISTIC });
  const { frames } = await ok('GET', `/api/v1/sessions/${id}/frames`);
  const { byTopic } = await checkFile(await bytes(`/api/v1/sessions/${id}/mcap`), frames, { truePose: true });
  const messages = byTopic.get('/ddrive/log').map((l) => l.data.message);
  assert.ok(messages.includes('waypoint 0 reached'), messages.join('; '));
  const entity = byTopic.get('/ddrive/scene')[0].data.entities[0];
  assert.deepEqual(entity.lines[0].points.map((p) => [p.x, p.y]), waypoints);
  assert.equal(entity.cylinders.length, 3);
  assert.equal(entity.cylinders[2].size.x, 0.1);  // 2 x the 5 cm tolerance
});

test('a running session: the frames so far, and no end in the log yet', async () => {
  const { id } = await ok('POST', '/api/v1/sessions', { duration: 600 });
  await ok('POST', `/api/v1/sessions/${id}/start`, { rate: 10 });
  await eventually(async () => (await ok('GET', `/api/v1/sessions/${id}`)).step >= 20, 10000, '20 steps');
  await ok('POST', `/api/v1/sessions/${id}/pause`);
  const { frames } = await ok('GET', `/api/v1/sessions/${id}/frames`);
  const { byTopic } = await checkFile(await bytes(`/api/v1/sessions/${id}/mcap`), frames);
  assert.deepEqual(byTopic.get('/ddrive/log').map((l) => l.data.message), ['run started']);
  await ok('DELETE', `/api/v1/sessions/${id}`);
});

test('a stored run: the same file from the record', async () => {
  const session = await finishedSession({ duration: 5 });
  // A run is listed from its first batch on, while it records: the finished record.
  const run = await eventually(async () => (await ok('GET', '/api/v1/runs')).runs.find((r) => r.session === session && r.state === 'finished'), 10000, 'the run record');
  const { frames } = await ok('GET', `/api/v1/runs/${run.id}/frames`);
  assert.equal(frames.length, 100);
  const { reader } = await checkFile(await bytes(`/api/v1/runs/${run.id}/mcap`), frames);
  assert.equal((await metadata(reader))['ddrive.run'].run, String(run.id));
  assert.equal((await request(server, 'GET', '/api/v1/runs/999999/mcap')).status, 404);
});

// A session keeps only its last --history-window seconds of frames in memory: a run ten times
// as long (1 s window = 20 frames; 30 s = 600 frames) exports whole, its older frames read
// from the record, from the session and from the stored run alike.
test('a run longer than the history window: every frame in both files', async () => {
  const windowed = await startServer(['--history-window', '1']);
  try {
    const call = async (method, target, body) => {
      const response = await request(windowed, method, target, { body });
      assert.ok(response.status < 300, `${method} ${target}: ${response.status} ${response.text}`);
      return response;
    };
    const file = async (target) => {
      const response = await fetch(windowed.url + target, { headers: { Authorization: `Bearer ${TOKEN}` } });
      assert.equal(response.status, 200, target);
      return new Uint8Array(await response.arrayBuffer());
    };
    const { id } = (await call('POST', '/api/v1/sessions', { duration: 30 })).json;
    await call('POST', `/api/v1/sessions/${id}/start`, { rate: 'max' });
    await eventually(async () => (await call('GET', `/api/v1/sessions/${id}`)).json.state === 'finished', 20000, 'the run to end');
    const { frames } = (await call('GET', `/api/v1/sessions/${id}/frames`)).json;
    assert.equal(frames.length, 600);
    assert.deepEqual(frames.map((f) => f.step), [...Array(600).keys()]);
    await checkFile(await file(`/api/v1/sessions/${id}/mcap`), frames);
    const run = await eventually(async () => (await call('GET', '/api/v1/runs')).json.runs.find((r) => r.session === id && r.state === 'finished'), 10000, 'the run record');
    await checkFile(await file(`/api/v1/runs/${run.id}/mcap`), frames);
  } finally {
    await windowed.stop();
  }
});

test('cut inside a chunk, the stream reader reads every whole chunk before the cut', async () => {
  const id = await finishedSession({ duration: 60 });
  const data = await bytes(`/api/v1/sessions/${id}/mcap`);
  const { reader } = await readIndexed(data);
  const chunks = [...reader.chunkIndexes].sort((a, b) => Number(a.chunkStartOffset - b.chunkStartOffset));
  assert.ok(chunks.length >= 3, `a 60 s run in ${chunks.length} chunks`);
  // Messages per chunk, from the whole file's stream.
  const perChunk = [];
  for (const record of streamRecords(data, { includeChunks: true }).records) {
    if (record.type === 'Chunk') perChunk.push(0);
    if (record.type === 'Message') perChunk[perChunk.length - 1] += 1;
  }
  assert.equal(perChunk.length, chunks.length);
  for (let cut = 1; cut < chunks.length; ++cut) {
    const chunk = chunks[cut];
    const end = Number(chunk.chunkStartOffset) + Math.floor(Number(chunk.chunkLength) / 2);
    const { records, done, error } = streamRecords(data.subarray(0, end));
    assert.equal(error, undefined);
    assert.equal(done, false, 'a cut file is not done');
    const messages = records.filter((r) => r.type === 'Message').length;
    assert.equal(messages, perChunk.slice(0, cut).reduce((a, b) => a + b, 0), `cut in chunk ${cut}`);
  }
});

test('a corrupted chunk or summary is refused, not read wrong', async () => {
  const id = await finishedSession({ duration: 2 });
  const data = await bytes(`/api/v1/sessions/${id}/mcap`);
  const { reader } = await readIndexed(data);
  // A byte of the summary: Initialize checks the footer's summary CRC.
  const summary = new Uint8Array(data);
  summary[Number(reader.footer.summaryStart) + 20] ^= 0xff;
  await assert.rejects(() => McapIndexedReader.Initialize({ readable: readable(summary), decompressHandlers }), /CRC|Invalid|invalid/);
  // A byte of the first chunk's compressed records: zstd or the chunk's CRC refuses it.
  const chunk = new Uint8Array(data);
  const first = reader.chunkIndexes[0];
  chunk[Number(first.chunkStartOffset + first.chunkLength) - 10] ^= 0xff;
  assert.ok(streamRecords(chunk).error, 'the stream reader throws on the bad chunk');
});

test('ddrive-sim run --mcap writes the run the CSV holds', async () => {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ddrive-mcap-'));
  try {
    const config = path.join(dir, 'config.json');
    fs.writeFileSync(config, JSON.stringify({ duration: 10, plant: REALISTIC }));
    const out = path.join(dir, 'run.mcap');
    const csv = path.join(dir, 'run.csv');
    const run = spawnSync(SIM_BIN, ['run', config, '--mcap', out, '--csv', csv], { encoding: 'utf8' });
    assert.equal(run.status, 0, run.stderr);
    const [header, ...rows] = fs.readFileSync(csv, 'utf8').trim().split('\n');
    const columns = header.split(',');
    const parse = (v) => (v === 'true' ? true : v === 'false' ? false : Number(v));
    const frames = rows.map((row) => {
      const { k11, k12, k13, k21, k22, k23, ...frame } = Object.fromEntries(row.split(',').map((v, i) => [columns[i], parse(v)]));
      return { ...frame, k: [[k11, k12, k13], [k21, k22, k23]] };
    });
    assert.equal(frames.length, 200);  // 10 s at 0.05 s
    const data = new Uint8Array(fs.readFileSync(out));
    const { reader } = await checkFile(data, frames, { truePose: true });
    assert.equal((await metadata(reader))['ddrive.run'].source, 'ddrive-sim');
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
});

// The records McapStreamReader yields for `data`; `done` says whether it reached the footer.
function streamRecords(data, options = {}) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true, ...options });
  const records = [];
  try {
    reader.append(data);
    for (let record; (record = reader.nextRecord());) records.push(record);
  } catch (error) {
    return { records, done: reader.done(), error };
  }
  return { records, done: reader.done(), error: undefined };
}
