// Script time per animation frame of the Sessions view (the fleet map, the alerts and the
// sessions table) while 500 sessions run at 1x and the fleet stream sends their summaries at
// 5 Hz, on both of the stream's views in the same run: "full" (every session's summary with
// its latest frame, the page opened with ?fleet_view=full) as the peer, then "map" (the lean,
// column-oriented view the dashboard uses). Each sample is one animation frame: the stream
// messages handled since the previous one (JSON parsing included) plus the redraw. Then a CPU
// profile of a few seconds more says where the script time goes (the top functions by self
// time; the whole profile is written for the browser's devtools). The figures are recorded
// (printed and written to artifacts/fleet-perf.json), not asserted: wall-clock times depend
// on the machine. The goal is a median at most 4 ms and no long task over 50 ms.
//
// DDRIVE_WEB_FLEET_N sets the number of sessions (500), DDRIVE_WEB_FLEET_SECONDS the sample of
// each view (15), DDRIVE_WEB_FLEET_PROFILE_SECONDS the profile of each view (5).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import {
  requirements, startServer, launchBrowser, rest, screenshot, artifacts, webDir, TOKEN, frameFigures,
} from './harness.mjs';

const WebSocket = createRequire(path.join(webDir, 'package.json'))('ws');

const missing = requirements();
const skip = missing.length ? `missing ${missing.join(', ')}` : false;
const N = Number(process.env.DDRIVE_WEB_FLEET_N || 500);
const SECONDS = Number(process.env.DDRIVE_WEB_FLEET_SECONDS || 15);
const PROFILE_SECONDS = Number(process.env.DDRIVE_WEB_FLEET_PROFILE_SECONDS || 5);
const VIEWS = ['full', 'map'];

let server;
let browser;

before(async () => {
  if (skip) return;
  server = await startServer({ args: ['--rate-limit', '0', '--max-sessions', String(N + 10)] });
  browser = await launchBrowser({ width: 1366, height: 768 });
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

// N sessions in lanes 0.1 m apart, each along x at 0.1 m/s, started at 1x, 16 requests at a time.
async function fleet(n) {
  const ids = new Array(n);
  let next = 0;
  const worker = async () => {
    for (let i = next++; i < n; i = next++) {
      const lane = 0.1 * (i % 100) - 5;
      const created = await rest(server, 'POST', '/api/v1/sessions', {
        duration: 300,
        initial_pose: { x: 2 * Math.floor(i / 100), y: lane, theta: 0 },
        trajectory: { x: { curve: 't', amplitude: 0.1, frequency: 1 }, y: { curve: '1', amplitude: lane, frequency: 1 }, point_speed: 0.3 },
      });
      assert.equal(created.status, 201, created.text);
      ids[i] = created.json.id;
      assert.equal((await rest(server, 'POST', `/api/v1/sessions/${ids[i]}/start`, { rate: 1 })).status, 200);
    }
  };
  await Promise.all(Array.from({ length: 16 }, worker));
  return ids;
}

// The first summary a fleet stream client of `view` gets: its bytes and the message.
async function firstSummary(view) {
  const ws = new WebSocket(`${server.url.replace('http', 'ws')}/api/v1/stream?view=${view}&token=${TOKEN}`,
    { headers: { Origin: server.url } });
  try {
    return await new Promise((resolve, reject) => {
      ws.on('message', (data) => resolve({ bytes: data.length, message: JSON.parse(data.toString()) }));
      ws.on('error', reject);
    });
  } finally {
    ws.close();
  }
}

// A sampling CPU profile of the page over `seconds`: the functions by self time [ms], most
// first ("(program)" is the browser's own work on the main thread, "(garbage collector)" V8's).
async function profile(page, seconds, file) {
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Profiler.enable');
  await cdp.send('Profiler.setSamplingInterval', { interval: 250 });  // [us]
  await cdp.send('Profiler.start');
  await page.waitForTimeout(seconds * 1000);
  const { profile: p } = await cdp.send('Profiler.stop');
  await cdp.detach();
  fs.writeFileSync(file, JSON.stringify(p));
  const byId = new Map(p.nodes.map((n) => [n.id, n]));
  const self = new Map();
  for (let i = 0; i < p.samples.length; i++) {
    const { functionName, url, lineNumber } = byId.get(p.samples[i]).callFrame;
    const where = url ? ` ${url.split('/').pop().split('?')[0]}:${lineNumber + 1}` : '';
    const key = `${functionName || '(anonymous)'}${where}`;
    self.set(key, (self.get(key) || 0) + (p.timeDeltas[i] || 0) / 1000);
  }
  self.delete('(idle)');
  const total = [...self.values()].reduce((a, b) => a + b, 0);
  const top = [...self.entries()].sort((a, b) => b[1] - a[1]).slice(0, 10)
    .map(([name, ms]) => `${name} ${(ms / seconds).toFixed(2)} ms/s`);
  return { busy_ms_per_s: +(total / seconds).toFixed(1), top };
}

async function measure(page, view) {
  await page.goto(`${server.url}/?token=${TOKEN}${view === 'full' ? '&fleet_view=full' : ''}`);
  await page.waitForSelector('#presets button');
  await page.click('.view-tab[data-view=sessions]');
  await page.waitForFunction((n) => window.ddrive.fleetMap.shownIds.length === n, N, { timeout: 30000 });
  assert.equal(await page.evaluate(() => window.ddrive.fleetView()), view);
  await page.evaluate(() => window.ddrivePerf.start());
  const messages0 = await page.evaluate(() => window.ddrive.alerts.seq);
  await page.waitForTimeout(SECONDS * 1000);
  const stats = await page.evaluate(() => window.ddrivePerf.stop());
  const messages = (await page.evaluate(() => window.ddrive.alerts.seq)) - messages0;
  assert.ok(stats.frames > 0, 'animation frames were sampled');
  // The table holds every session, and draws only the rows in view.
  assert.equal(await page.getAttribute('.sessions-table', 'aria-rowcount'), String(N + 1));
  assert.equal(await page.textContent('#session-count'), String(N));
  const drawn = await page.locator('#sessions-body tr[data-id]').count();
  assert.ok(drawn > 0 && drawn < 60, `${drawn} rows in the document`);
  const profiled = await profile(page, PROFILE_SECONDS, path.join(artifacts, `fleet-perf-${view}.cpuprofile`));
  await screenshot(page, `fleet-perf-${view}`);
  return {
    view, fleet_messages: messages, ...frameFigures(stats),
    profile: profiled, long_frames: stats.long_frames,
  };
}

test(`script time per animation frame, the Sessions view with ${N} sessions at the fleet stream's 5 Hz, full view and map view`, { skip, timeout: 300000 }, async (t) => {
  const { page } = browser;
  await fleet(N);
  fs.mkdirSync(artifacts, { recursive: true });
  // The bytes of one summary in each view, and the same sessions in both.
  const full = await firstSummary('full');
  const map = await firstSummary('map');
  assert.equal(full.message.type, 'fleet');
  assert.equal(map.message.type, 'fleet_map');
  assert.equal(full.message.sessions.length, N);
  assert.deepEqual([...map.message.sessions.id].sort(), full.message.sessions.map((s) => s.id).sort());
  const results = [];
  for (const view of VIEWS) results.push(await measure(page, view));
  const figures = {
    sessions: N, seconds: SECONDS, load_average: os.loadavg().map((v) => +v.toFixed(2)),
    bytes: { full: full.bytes, map: map.bytes, ratio: +(full.bytes / map.bytes).toFixed(2) },
    views: results.map(({ long_frames: _, profile: __, ...r }) => r),
    median_ratio: +(results[0].median_ms / results[1].median_ms).toFixed(2),
  };
  fs.writeFileSync(path.join(artifacts, 'fleet-perf.json'), `${JSON.stringify({ ...figures, views: results }, null, 2)}\n`);
  t.diagnostic(`fleet perf ${JSON.stringify(figures)}`);
  for (const r of results) t.diagnostic(`fleet perf profile (${r.view}): ${r.profile.busy_ms_per_s} ms/s busy; ${r.profile.top.join('; ')}`);
});
