// Script time per animation frame of the Sessions view (the fleet map, the alerts and the
// sessions table) while 500 sessions run at 1x and the fleet stream sends their summaries at
// 5 Hz. Each sample is one animation frame: the stream messages handled since the previous
// one (JSON parsing included) plus the redraw. The figures are recorded (printed and written
// to artifacts/fleet-perf.json), not asserted: wall-clock times depend on the machine. The
// goal is a median at most 4 ms and no long task over 50 ms.
//
// DDRIVE_WEB_FLEET_N sets the number of sessions (500), DDRIVE_WEB_FLEET_SECONDS the sample (15).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import {
  requirements, startServer, launchBrowser, openDashboard, rest, screenshot, artifacts,
} from './harness.mjs';

const missing = requirements();
const skip = missing.length ? `missing ${missing.join(', ')}` : false;
const N = Number(process.env.DDRIVE_WEB_FLEET_N || 500);
const SECONDS = Number(process.env.DDRIVE_WEB_FLEET_SECONDS || 15);

let server;
let browser;

before(async () => {
  if (skip) return;
  server = await startServer({ args: ['--rate-limit', '0', '--max-sessions', String(N + 10)] });
  browser = await launchBrowser({ width: 1366, height: 768 });
  await openDashboard(browser.page, server);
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

test(`script time per animation frame, the Sessions view with ${N} sessions at the fleet stream's 5 Hz`, { skip, timeout: 180000 }, async (t) => {
  const { page } = browser;
  await fleet(N);
  await page.click('.view-tab[data-view=sessions]');
  await page.waitForFunction((n) => window.ddrive.fleetMap.shownIds.length === n, N, { timeout: 30000 });
  // The summary as the browser gets it.
  const bytes = (await rest(server, 'GET', '/api/v1/sessions')).text.length;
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
  const figures = {
    sessions: N, seconds: SECONDS, fleet_messages: messages, summary_bytes: bytes,
    animation_frames: stats.frames,
    median_ms: +stats.median_ms.toFixed(3), p95_ms: +stats.p95_ms.toFixed(3), max_ms: +stats.max_ms.toFixed(3),
    median_messages_ms: +stats.median_messages_ms.toFixed(3), median_draw_ms: +stats.median_draw_ms.toFixed(3),
    long_tasks: stats.long_tasks, max_long_task_ms: +stats.max_long_task_ms.toFixed(1),
    long_animation_frames: stats.long_frames.length,
    max_script_in_long_frame_ms: +Math.max(0, ...stats.long_frames.map((f) => f.script)).toFixed(1),
  };
  fs.mkdirSync(artifacts, { recursive: true });
  fs.writeFileSync(path.join(artifacts, 'fleet-perf.json'), `${JSON.stringify({ ...figures, long_frames: stats.long_frames }, null, 2)}\n`);
  t.diagnostic(`fleet perf ${JSON.stringify(figures)}`);
  await screenshot(page, 'fleet-perf');
});
