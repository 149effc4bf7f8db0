// Script time per animation frame while the four plots stream a 60 s figure-8 with its full
// history, at 1x and at max. The figures are recorded (printed and written to
// artifacts/perf.json), not asserted: wall-clock times depend on the machine. The goal is a
// median under 4 ms and no long task over 50 ms.
//
// DDRIVE_WEB_PERF_RATES picks the rates (default "max,1"; the 1x run takes 60 s).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import {
  requirements, startServer, launchBrowser, openDashboard, waitState, screenshot, artifacts,
} from './harness.mjs';

const missing = requirements();
const skip = missing.length ? `missing ${missing.join(', ')}` : false;
const rates = (process.env.DDRIVE_WEB_PERF_RATES || 'max,1').split(',').map((r) => r.trim()).filter(Boolean);

let server;
let browser;
const results = {};

before(async () => {
  if (skip) return;
  server = await startServer();
  browser = await launchBrowser({ width: 1366, height: 768 });
  await openDashboard(browser.page, server);
});

after(async () => {
  if (Object.keys(results).length) {
    fs.mkdirSync(artifacts, { recursive: true });
    fs.writeFileSync(path.join(artifacts, 'perf.json'), `${JSON.stringify(results, null, 2)}\n`);
  }
  await browser?.close();
  await server?.stop();
});

for (const rate of rates) {
  test(`script time per animation frame, 60 s figure-8 at ${rate === 'max' ? 'max' : `${rate}x`}`, { skip, timeout: 120000 }, async (t) => {
    const { page } = browser;
    await page.click('#presets button[data-preset="figure8"]');
    await page.fill('#f-duration', '60');
    await page.selectOption('#rate', rate);
    await page.evaluate(() => window.ddrivePerf.start());
    const before = await page.evaluate(() => window.ddrive.run.id);
    await page.click('#plot-btn');
    await page.waitForFunction((id) => window.ddrive.run.id !== null && window.ddrive.run.id !== id, before);
    await waitState(page, ['finished', 'stopped', 'faulted'], 100000);
    // Let the last frames reach the screen before closing the sample.
    await page.waitForFunction(() => window.ddrive.store.length >= 1200 && window.ddrive.run.metrics !== null, null, { timeout: 10000 });
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const stats = await page.evaluate(() => window.ddrivePerf.stop());
    const frames = await page.evaluate(() => window.ddrive.store.length);
    assert.equal(frames, 1200, 'a 60 s run at Ts = 0.05 s has 1200 frames');
    assert.ok(stats.frames > 0, 'animation frames were sampled');
    const figures = {
      rate, frames_streamed: frames, animation_frames: stats.frames,
      median_ms: +stats.median_ms.toFixed(3), p95_ms: +stats.p95_ms.toFixed(3), max_ms: +stats.max_ms.toFixed(3),
      median_messages_ms: +stats.median_messages_ms.toFixed(3), median_draw_ms: +stats.median_draw_ms.toFixed(3),
      long_tasks: stats.long_tasks, max_long_task_ms: +stats.max_long_task_ms.toFixed(1),
      // Frames over 50 ms and how much of each was script (the rest is style, layout, paint
      // and time the page did not get the CPU).
      long_animation_frames: stats.long_frames.length,
      max_script_in_long_frame_ms: +Math.max(0, ...stats.long_frames.map((f) => f.script)).toFixed(1),
    };
    results[rate] = { ...figures, long_frames: stats.long_frames };
    t.diagnostic(`perf ${JSON.stringify(figures)}`);
    await screenshot(page, `perf-figure8-${rate}`);
  });
}
