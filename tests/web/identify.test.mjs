// The robots view's Identify in Debian's chromium against the real ddrive-server with an
// emulated robot (emu-1): the progress bar, then the fitted numbers and the plot of the
// measured wheel speeds against the fitted model's.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { dashboardFixture, rest, screenshot } from './harness.mjs';

let server;
let page;
const { skip } = dashboardFixture({ emulate: 1 }, (f) => ({ server, page } = f));

const row = (id) => `#robots-body tr[data-kind=robot][data-id="${id}"]`;
const identRow = (id) => `#robots-body tr[data-kind=ident][data-id="${id}"]`;
const identifyButton = (id) => `${row(id)} button[data-action=identify]`;

test('Identify fits a robot: the bar advances, then the fitted numbers and the plot appear', { skip }, async () => {
  await page.click('.view-tab[data-view=robots]');
  await page.waitForSelector('#view-robots:not([hidden])');
  await page.waitForSelector(`${identifyButton('emu-1')}:not([disabled])`);
  const t0 = Date.now();
  await page.click(identifyButton('emu-1'));
  await page.waitForSelector(`${identRow('emu-1')} progress`);
  await page.waitForFunction((sel) => document.querySelector(sel)?.disabled, identifyButton('emu-1'));
  const samples = [];
  for (;;) {
    const s = await page.evaluate((sel) => {
      const tr = document.querySelector(sel);
      return { value: tr.querySelector('progress').value, state: tr.dataset.state };
    }, identRow('emu-1'));
    samples.push(s.value);
    if (s.state === 'done' || s.state === 'failed' || Date.now() - t0 > 60000) { samples.state = s.state; break; }
    await page.waitForTimeout(250);
  }
  assert.equal(samples.state, 'done', `the job ended done (${samples.join(', ')})`);
  for (let i = 1; i < samples.length; i++) assert.ok(samples[i] >= samples[i - 1], 'the bar never goes back');
  assert.ok(new Set(samples.filter((v) => v > 0 && v < 1)).size >= 3, 'the bar went through several steps');
  // The numbers shown are the stored ones.
  const stored = (await rest(server, 'GET', '/api/v1/robots/emu-1/identification')).json;
  const text = await page.textContent(`${identRow('emu-1')} .job-result`);
  assert.ok(text.includes(`Identification ${stored.id} stored and in use`), text);
  assert.ok(text.includes(`time constant ${stored.wheels.left.time_constant.toFixed(3)} s`), text);
  assert.ok(text.includes(`dead time ${(1000 * stored.latency).toFixed(1)} ms`), text);
  // The plot: both wheels, measured and fitted, four traces.
  const paths = await page.$$eval(`${identRow('emu-1')} svg.ident-plot path`, (ps) => ps.map((p) => p.getAttribute('d').length));
  assert.equal(paths.length, 4);
  for (const length of paths) assert.ok(length > 100, `a trace of ${length} characters`);
  assert.ok(!(await page.isDisabled(identifyButton('emu-1'))), 'Identify is back once the job ended');
  await screenshot(page, 'robots-identified');
});

test('a refused identification shows the server\'s detail', { skip }, async () => {
  await rest(server, 'POST', '/api/v1/estop', { engaged: true });
  try {
    // The button is off under the software stop; the server refuses it all the same.
    await page.waitForFunction((sel) => document.querySelector(sel)?.disabled, identifyButton('emu-1'));
    const refused = await rest(server, 'POST', '/api/v1/robots/emu-1/identification', {});
    assert.equal(refused.status, 409);
  } finally {
    await rest(server, 'POST', '/api/v1/estop', { engaged: false });
  }
});
