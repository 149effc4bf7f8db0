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
  requirements, startServer, launchBrowser, openDashboard, waitState, screenshot, artifacts, frameFigures,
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
      rate, frames_streamed: frames, ...frameFigures(stats),
    };
    results[rate] = { ...figures, long_frames: stats.long_frames };
    t.diagnostic(`perf ${JSON.stringify(figures)}`);
    await screenshot(page, `perf-figure8-${rate}`);
  });
}
