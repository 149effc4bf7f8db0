// The dashboard in Debian's chromium against the real ddrive-server.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import {
  dashboardFixture, plotRun, rest, canvasInk, inkAll, waitState, settled, screenshot, parseCsv, PLOTS, TOKEN,
} from './harness.mjs';

let server;
let browser;
let page;
const { skip } = dashboardFixture({}, (f) => ({ server, browser, page } = f));

async function loadPreset(name) {
  await page.click(`#presets button[data-preset="${name}"]`);
}

function plot(rate) { return plotRun(page, rate); }

test('the page is served by ddrive-server and lists curves and presets', { skip }, async () => {
  const curves = await page.$$eval('#f-x-curve option', (options) => options.map((o) => o.value));
  const { json } = await rest(server, 'GET', '/api/v1/curves');
  assert.deepEqual(curves, json.curves.map((c) => c.name));
  const presets = await page.$$eval('#presets button', (buttons) => buttons.map((b) => b.dataset.preset));
  const listed = (await rest(server, 'GET', '/api/v1/presets')).json.presets.map((p) => p.name);
  assert.deepEqual(presets, listed);
  assert.ok(presets.length >= 4, 'the report has four scenarios');
  assert.ok(!page.url().includes('token'), 'the token leaves the address bar');
  // Everything comes from ddrive-server itself: the page works offline.
  const outside = browser.requests.filter((url) => !url.startsWith(server.url) && !/^(data|blob):/.test(url));
  assert.deepEqual(outside, []);
  assert.ok(browser.requests.some((url) => url.endsWith('/node_modules/uplot/dist/uPlot.esm.js')), 'uPlot from the server');
  assert.deepEqual(browser.errors, []);
});

test('every control has a name, and the keyboard reaches the form, the run buttons and the plot', { skip }, async () => {
  const unnamed = await page.evaluate(() => [...document.querySelectorAll('input, select, button, textarea, canvas[tabindex]')]
    .filter((el) => !el.closest('[hidden]') && el.type !== 'hidden')
    .filter((el) => {
      const byFor = el.id && document.querySelector(`label[for="${el.id}"]`);
      const wrapped = el.closest('label');
      const aria = el.getAttribute('aria-label') || el.getAttribute('aria-labelledby');
      const text = el.tagName === 'BUTTON' && el.textContent.trim();
      return !(byFor || wrapped || aria || text);
    })
    .map((el) => el.outerHTML.slice(0, 80)));
  assert.deepEqual(unnamed, []);
  await page.focus('#presets button');
  const reached = new Set();
  for (let i = 0; i < 60; i++) {
    await page.keyboard.press('Tab');
    reached.add(await page.evaluate(() => document.activeElement.id || document.activeElement.dataset.mode || document.activeElement.name));
  }
  for (const id of ['tab-trajectory', 'f-x-curve', 'f-theta0', 'f-qx', 'f-rw', 'f-duration', 'f-constraints', 'rate', 'plot-btn', 'png-btn', 'field', 'fit-btn', 'input-view']) {
    assert.ok(reached.has(id), `Tab reaches ${id}`);
  }
});

test('each preset loads, runs, and every plot draws as frames arrive', { skip }, async () => {
  const { json } = await rest(server, 'GET', '/api/v1/presets');
  const blank = await inkAll(page);  // no run yet: empty axes
  let previous = blank;
  for (const preset of json.presets) {
    await loadPreset(preset.name);
    const c = preset.config;
    // The form now holds the preset.
    const mode = await page.getAttribute(`[role=tab][data-mode="${c.mode}"]`, 'aria-selected');
    assert.equal(mode, 'true', `${preset.name}: mode tab`);
    assert.equal(await page.isChecked('#f-constraints'), !!c.constraints?.enabled, `${preset.name}: constraints`);
    assert.equal(Number(await page.inputValue('#f-theta0')), c.initial_pose?.theta ?? 0);
    if (c.mode === 'path') {
      assert.equal(await page.locator('#wp-body tr').count(), c.path.waypoints.length);
    }

    // Before the run the main plot shows the preset's reference ahead (dashed orange); the
    // run replaces it with the histories, so there the robot's blue counts. The preset is
    // drawn on the next animation frame (and its reference when the form's check answers):
    // read before, the plot would still show the previous run's history.
    await settled(page);
    const loaded = await canvasInk(page, PLOTS.main);
    const live = preset.name === 'figure8';
    const id = await plot(live ? 10 : 'max');
    if (live) {
      // Frames arrive and are drawn while the run goes on (figure-8 at 10x takes 2 s): every
      // time plot has drawn frames of this run (each is drawn within a frame's budget, so not
      // all in the frame that first has them; the main plot goes first in every frame).
      await page.waitForFunction(() => window.ddrive.store.length > 10 && window.ddrive.run.state === 'running'
        && Object.values(window.ddrive.plots).every((p) => p.shownLength > 0), null, { timeout: 20000 });
      const mid = await inkAll(page);
      for (const name of Object.keys(PLOTS)) assert.notEqual(mid[name].hash, blank[name].hash, `figure8: ${name} drawn mid-run`);
      await screenshot(page, 'preset-figure8-running');
      previous = mid;
    }
    await waitState(page, ['finished', 'stopped', 'faulted']);
    await page.waitForFunction(() => window.ddrive.run.metrics !== null, null, { timeout: 10000 });
    await settled(page);
    const drawn = await inkAll(page);
    for (const name of Object.keys(PLOTS)) {
      if (name === 'main') {
        assert.ok(drawn.main.blue > loaded.blue + 100, `${preset.name}: the robot's history is drawn`);
      } else {
        assert.ok(drawn[name].color > blank[name].color + 100, `${preset.name}: the ${name} plot has curves`);
      }
      assert.notEqual(drawn[name].hash, previous[name].hash, `${preset.name}: the ${name} plot was redrawn`);
    }
    previous = drawn;
    const frames = (await rest(server, 'GET', `/api/v1/sessions/${id}/frames`)).json.frames;
    const steps = await page.evaluate(() => Array.from(window.ddrive.store.col('step')));
    assert.deepEqual(steps, frames.map((f) => f.step), `${preset.name}: every frame is on the page, in order`);
    const state = await page.textContent('#m-state');
    assert.match(state, /finished|stopped/);
    await screenshot(page, `preset-${preset.name}`);
  }
  assert.deepEqual(browser.errors, []);
});

test('the input view switches mid-run and after it', { skip }, async () => {
  await loadPreset('forward_backward');
  await page.fill('#f-duration', '20');
  await plot(2);
  await page.waitForFunction(() => window.ddrive.store.length > 20, null, { timeout: 20000 });
  assert.equal(await page.evaluate(() => window.ddrive.run.state), 'running');
  const views = ['unicycle', 'wheels', 'commands'];
  let last = await canvasInk(page, PLOTS.input);
  for (const view of views) {
    await page.check(`input[name=input-view][value=${view}]`);
    await page.waitForFunction((v) => window.ddrive.plots.input.view === v, view);
    const n = await page.evaluate(() => window.ddrive.store.length);
    // The input plot itself has drawn more frames (it may lag the store by a few frames).
    await page.waitForFunction((k) => window.ddrive.plots.input.shownLength > k + 2, n);
    const legend = await page.textContent('#plot-input .u-legend');
    assert.match(legend, { unicycle: /V \[m\/s\]/, wheels: /ω_L/, commands: /cmd_L/ }[view]);
    const ink = await canvasInk(page, PLOTS.input);
    assert.notEqual(ink.hash, last.hash, `the ${view} view drew`);
    last = ink;
  }
  assert.equal(await page.evaluate(() => window.ddrive.run.state), 'running', 'switched during the run');
  await page.click('#end-btn');
  await waitState(page, ['stopped']);
  await page.check('input[name=input-view][value=unicycle]');
  await page.waitForFunction(() => window.ddrive.plots.input.view === 'unicycle');
  assert.notEqual((await canvasInk(page, PLOTS.input)).hash, last.hash, 'switched after the run');
  await screenshot(page, 'input-views');
});

test('a run pauses, takes new LQR weights and resumes', { skip }, async () => {
  await loadPreset('figure8');
  await page.fill('#f-duration', '20');
  const id = await plot(2);
  await page.waitForFunction(() => window.ddrive.store.length > 10, null, { timeout: 20000 });
  await page.click('#pause-btn');
  await waitState(page, ['paused']);
  assert.equal(await page.textContent('#pause-btn'), 'Resume');
  const paused = await page.evaluate(() => window.ddrive.store.length);
  await page.fill('#f-rw', '5');
  await page.click('#pause-btn');
  await waitState(page, ['running']);
  await page.waitForFunction((n) => window.ddrive.store.length > n + 5, paused);
  const { json } = await rest(server, 'GET', `/api/v1/sessions/${id}`);
  const r = json.config.lqr.r;
  assert.equal(Array.isArray(r[0]) ? r[1][1] : r[1], 5, 'the new cost is in the session');
  await page.click('#end-btn');
  await waitState(page, ['stopped']);
});

test('θ = 4 shows the server\'s message next to the θ field', { skip }, async () => {
  await loadPreset('figure8');
  const sessionsBefore = (await rest(server, 'GET', '/api/v1/sessions')).json.sessions.length;
  // Before a run the plot shows the reference path the server computed for the form.
  await page.waitForFunction(() => window.ddrive.field.preview !== null && window.ddrive.store.length === 0);
  await page.fill('#f-theta0', '4');
  // Checked as typed, through the server's own validation...
  const live = page.locator('.field:has(#f-theta0) .field-error');
  await live.waitFor();
  assert.equal(await page.evaluate(() => window.ddrive.field.preview), null, 'no preview for a bad config');
  // ...and again when Plot path sends it.
  const response = page.waitForResponse((r) => r.url().endsWith('/api/v1/sessions') && r.request().method() === 'POST');
  await page.click('#plot-btn');
  const problem = await (await response).json();
  assert.equal((await response).status(), 422);
  const message = page.locator('#f-theta0 ~ .field-error, .field:has(#f-theta0) .field-error');
  await message.waitFor();
  assert.equal(await message.textContent(), problem.detail);
  assert.equal(await page.getAttribute('#f-theta0', 'aria-invalid'), 'true');
  const described = await page.getAttribute('#f-theta0', 'aria-describedby');
  assert.ok(described.includes(await message.getAttribute('id')), 'the message describes the field');
  assert.equal(await page.evaluate(() => document.activeElement.id), 'f-theta0');
  assert.equal((await rest(server, 'GET', '/api/v1/sessions')).json.sessions.length, sessionsBefore, 'nothing created');
  await screenshot(page, 'theta-error');
  // Fixing the value clears the message, and the preview comes back.
  await page.fill('#f-theta0', '0');
  assert.equal(await message.count(), 0);
  await page.waitForFunction(() => window.ddrive.field.preview !== null);
  await screenshot(page, 'preview');
});

test('waypoints are added by clicking the plot, dragged and deleted', { skip }, async () => {
  await loadPreset('sine_path');
  // The main plot fits the preset on its next frame, and again when the form's check answers
  // (the previous preset's reference goes): the view the clicks are aimed with is the last one.
  await settled(page);
  const rows = () => page.locator('#wp-body tr').count();
  const n = await rows();
  const box = await page.locator('#field').boundingBox();
  // An empty spot near the bottom-right corner of the plot.
  const px = box.width * 0.8;
  const py = box.height * 0.85;
  const expected = await page.evaluate(([x, y]) => [window.ddrive.field.wx(x), window.ddrive.field.wy(y)], [px, py]);
  await page.mouse.click(box.x + px, box.y + py);
  assert.equal(await rows(), n + 1, 'a click adds a waypoint');
  const added = await page.evaluate(() => window.ddrive.form.waypoints.at(-1));
  assert.ok(Math.abs(added[0] - expected[0]) < 0.02 && Math.abs(added[1] - expected[1]) < 0.02, `added at ${added}`);
  assert.equal(Number(await page.inputValue(`#wp-body tr:nth-child(${n + 1}) input[data-axis="0"]`)), added[0]);

  // Drag it 40 px to the left (once the check of the new waypoint has refitted the view).
  await settled(page);
  const at = await page.evaluate(([x, y]) => [window.ddrive.field.px(x), window.ddrive.field.py(y)], added);
  await page.mouse.move(box.x + at[0], box.y + at[1]);
  await page.mouse.down();
  await page.mouse.move(box.x + at[0] - 20, box.y + at[1], { steps: 3 });
  await page.mouse.move(box.x + at[0] - 40, box.y + at[1], { steps: 3 });
  await page.mouse.up();
  const moved = await page.evaluate(() => window.ddrive.form.waypoints.at(-1));
  assert.equal(await rows(), n + 1, 'a drag does not add');
  assert.ok(moved[0] < added[0] - 0.01, `dragged from ${added} to ${moved}`);
  await screenshot(page, 'waypoint-added');

  // The server takes the edited path.
  const config = await page.evaluate(() => window.ddrive.form.read());
  assert.equal(config.path.waypoints.length, n + 1);

  // A coordinate out of range is marked in its cell by the server's check.
  const cell = '#wp-body tr:nth-child(2) input[data-axis="1"]';
  const before = await page.inputValue(cell);
  await page.fill(cell, '2e7');
  const message = page.locator('#wp-body tr:nth-child(2) td:has(input[data-axis="1"]) .field-error');
  await message.waitFor();
  assert.match(await message.textContent(), /\S/);
  await page.fill(cell, before);
  await message.waitFor({ state: 'detached' });

  // Right-click deletes it (aimed in the view as the last check left it).
  await settled(page);
  const now = await page.evaluate(([x, y]) => [window.ddrive.field.px(x), window.ddrive.field.py(y)], moved);
  await page.mouse.click(box.x + now[0], box.y + now[1], { button: 'right' });
  assert.equal(await rows(), n, 'a right-click deletes');
});

test('the MCAP button downloads the server\'s MCAP file of the session', { skip }, async () => {
  await loadPreset('sine_path');
  const id = await plot('max');
  await waitState(page, ['finished', 'stopped']);
  await page.waitForFunction(() => !document.querySelector('#mcap-btn').disabled);
  const download = page.waitForEvent('download');
  await page.click('#mcap-btn');
  const saved = await download;
  assert.equal(saved.suggestedFilename(), `ddrive-session-${id}.mcap`);
  const file = fs.readFileSync(await saved.path());
  const response = await fetch(`${server.url}/api/v1/sessions/${id}/mcap`, { headers: { Authorization: `Bearer ${TOKEN}` } });
  const served = Buffer.from(await response.arrayBuffer());
  // The writer is deterministic: the same run makes the same bytes.
  assert.ok(file.subarray(0, 8).equals(Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a])));
  assert.ok(file.equals(served), `${file.length} bytes downloaded, ${served.length} served`);
});

test('the CSV export has the rows of GET .../frames', { skip }, async () => {
  await loadPreset('sine_path');
  const id = await plot('max');
  await waitState(page, ['finished', 'stopped']);
  const download = page.waitForEvent('download');
  await page.click('#csv-btn');
  const file = await (await download).path();
  const csv = parseCsv(fs.readFileSync(file, 'utf8'));
  const frames = (await rest(server, 'GET', `/api/v1/sessions/${id}/frames`)).json.frames;
  assert.ok(frames.length > 10);
  assert.equal(csv.rows.length, frames.length);
  const col = (name) => csv.header.indexOf(name);
  for (const name of ['step', 't', 'x', 'y', 'theta', 'error', 'v', 'omega', 'cmd_left', 'saturated', 'waypoint', 'k11', 'k23', 'spectral_radius']) {
    assert.ok(col(name) >= 0, `CSV column ${name}`);
  }
  frames.forEach((f, i) => {
    const row = csv.rows[i];
    const close = (name, value) => {
      const got = Number(row[col(name)]);
      assert.ok(Math.abs(got - value) <= 1e-9 * Math.max(1, Math.abs(value)), `row ${i} ${name}: ${got} vs ${value}`);
    };
    for (const name of ['step', 't', 'x', 'y', 'theta', 'x_ref', 'y_ref', 'theta_ref', 'error', 'v', 'omega',
      'omega_left', 'omega_right', 'cmd_left', 'cmd_right', 'waypoint', 'spectral_radius']) close(name, f[name]);
    close('k11', f.k[0][0]);
    close('k23', f.k[1][2]);
    assert.equal(row[col('saturated')].trim(), String(f.saturated));
  });
});

test('a dropped WebSocket reconnects and redraws the run from its history', { skip }, async () => {
  await loadPreset('figure8');
  await page.fill('#f-duration', '8');
  await plot(2);
  await page.waitForFunction(() => window.ddrive.store.length > 10, null, { timeout: 20000 });
  const version = await page.evaluate(() => window.ddrive.store.version);
  await page.evaluate(() => window.ddrive.dropStream());
  await page.waitForFunction((v) => window.ddrive.store.version > v && window.ddrive.store.length > 10, version, { timeout: 20000 });
  await page.waitForSelector('#link-status[data-state=live]');
  await waitState(page, ['finished']);
  const steps = await page.evaluate(() => Array.from(window.ddrive.store.col('step')));
  steps.forEach((s, i) => assert.equal(s, i, 'contiguous steps after the reconnect'));
  const id = await page.evaluate(() => window.ddrive.run.id);
  const frames = (await rest(server, 'GET', `/api/v1/sessions/${id}/frames`)).json.frames;
  assert.equal(steps.length, frames.length);
});

test('the sessions view lists sessions from the fleet stream and stops them', { skip }, async () => {
  await loadPreset('figure8');
  await page.fill('#f-duration', '60');
  const id = await plot(1);
  await page.click('.view-tab[data-view=sessions]');
  const row = page.locator(`#sessions-body tr[data-id="${id}"]`);
  await row.waitFor();
  await page.waitForFunction((sid) => document.querySelector(`#sessions-body tr[data-id="${sid}"] .state`)?.textContent === 'running', id);
  await screenshot(page, 'sessions');
  await row.locator('button[data-action=stop]').click();
  await page.waitForFunction((sid) => document.querySelector(`#sessions-body tr[data-id="${sid}"] .state`)?.textContent === 'stopped', id);
  // Stop all: two more sessions started over REST.
  const others = [];
  for (let i = 0; i < 2; i++) {
    const created = await rest(server, 'POST', '/api/v1/sessions', { duration: 60 });
    assert.equal(created.status, 201);
    others.push(created.json.id);
    assert.equal((await rest(server, 'POST', `/api/v1/sessions/${created.json.id}/start`, { rate: 1 })).status, 200);
  }
  await page.waitForFunction((ids) => ids.every((sid) => document.querySelector(`#sessions-body tr[data-id="${sid}"] .state`)?.textContent === 'running'), others);
  // Open one while it runs: the page joins late, draws the history and follows the run.
  await page.click(`#sessions-body tr[data-id="${others[1]}"] button[data-action=open]`);
  await page.waitForFunction((sid) => window.ddrive.run.id === sid && window.ddrive.store.length > 0, others[1]);
  const joined = await page.evaluate(() => window.ddrive.store.length);
  await page.waitForFunction((n) => window.ddrive.store.length > n + 3, joined);
  const steps = await page.evaluate(() => Array.from(window.ddrive.store.col('step')));
  steps.forEach((step, i) => assert.equal(step, i, 'history and live frames join without a gap'));
  assert.equal(await page.evaluate(() => window.ddrive.run.state), 'running');
  await page.click('.view-tab[data-view=sessions]');
  await page.click('#stop-all');
  await page.waitForFunction((ids) => ids.every((sid) => document.querySelector(`#sessions-body tr[data-id="${sid}"] .state`)?.textContent === 'stopped'), others);
  // An ended session can be deleted.
  await page.click(`#sessions-body tr[data-id="${others[0]}"] button[data-action=delete]`);
  await page.waitForFunction((sid) => !document.querySelector(`#sessions-body tr[data-id="${sid}"]`), others[0]);
  assert.equal((await rest(server, 'GET', `/api/v1/sessions/${others[0]}`)).status, 404);
  await row.locator('button[data-action=open]').click();
  await page.waitForSelector('#view-sim:not([hidden])');
  // The view is shown at the click; the session is, once GET .../sessions/{id} answers.
  await page.waitForFunction((sid) => window.ddrive.run.id === sid, id);
  await page.click('.view-tab[data-view=robots]');
  await page.waitForFunction(() => !document.querySelector('#robots-body').textContent.includes('Checking'));
  await page.click('.view-tab[data-view=sim]');
  // The software stop latch shows in the top bar, from the fleet stream.
  assert.equal((await rest(server, 'POST', '/api/v1/estop', { engaged: true })).status, 200);
  await page.waitForSelector('#estop:not([hidden])');
  assert.equal((await rest(server, 'POST', '/api/v1/estop', { engaged: false })).status, 200);
  await page.waitForSelector('#estop', { state: 'hidden' });
});

test('without a token in the URL the page asks for one and keeps it for the tab', { skip }, async () => {
  const other = await browser.context.newPage();
  try {
    await other.goto(`${server.url}/`);
    await other.waitForSelector('#token-dialog[open]');
    assert.equal(await other.inputValue('#f-x-amp'), '1', 'the form holds the default config meanwhile');
    const { TOKEN } = await import('./harness.mjs');
    await other.fill('#token-input', TOKEN);
    await other.click('#token-dialog button[value=ok]');
    await other.waitForSelector('#presets button');
    await other.reload();
    await other.waitForSelector('#presets button');
    assert.equal(await other.isVisible('#token-dialog'), false, 'kept across a reload');
  } finally {
    await other.close();
  }
});

test('the layout on a laptop and a large monitor', { skip }, async () => {
  await loadPreset('sine_path');
  await plot('max');
  await waitState(page, ['finished', 'stopped']);
  for (const [w, h] of [[1366, 768], [2560, 1440]]) {
    await page.setViewportSize({ width: w, height: h });
    await page.waitForFunction(([ww]) => Math.abs(document.querySelector('#field').width / devicePixelRatio - document.querySelector('#field').getBoundingClientRect().width) < 2 && window.innerWidth === ww, [w]);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    // Nothing overflows the window sideways, and the run button is on screen.
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert.ok(overflow <= 0, `no horizontal scroll at ${w}x${h}`);
    const plotButton = await page.locator('#plot-btn').boundingBox();
    assert.ok(plotButton.y + plotButton.height <= h, `Plot path visible at ${w}x${h}`);
    await screenshot(page, `layout-${w}x${h}`);
  }
  await page.setViewportSize({ width: 1366, height: 768 });
  assert.deepEqual(browser.errors, []);
});

test('after a run the timeline scrubs and replays', { skip }, async () => {
  await loadPreset('figure8');
  await page.fill('#f-duration', '10');
  await plot('max');
  await waitState(page, ['finished']);
  // The end as drawn: the last frames and the time axes set to the run's end.
  await settled(page);
  const n = await page.evaluate(() => window.ddrive.store.length);
  const end = await inkAll(page);
  // Half way: the robot and the histories go back, the time plots get a cursor.
  await page.locator('#scrub').fill(String(Math.floor(n / 2)));
  await page.waitForFunction(() => window.ddrive.run.cursor !== null);
  await settled(page);
  const half = await inkAll(page);
  for (const name of Object.keys(PLOTS)) assert.notEqual(half[name].hash, end[name].hash, `${name} shows the cursor`);
  const t = await page.evaluate((i) => window.ddrive.store.value('t', i), Math.floor(n / 2));
  assert.equal(await page.textContent('#scrub-out'), `t = ${t.toFixed(2)} s`);
  // Replay runs the cursor to the end and lets go of it.
  await page.selectOption('#replay-rate', '4');
  await page.click('#replay-btn');
  await page.waitForFunction(() => window.ddrive.run.replay !== null);
  await page.waitForFunction(() => window.ddrive.run.replay === null && window.ddrive.run.cursor === null, null, { timeout: 10000 });
});

test('the plots export as PNG and the config copies as JSON and as a working curl command', { skip }, async () => {
  await browser.context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: server.url });
  await loadPreset('point');
  await plot('max');
  await waitState(page, ['finished']);
  const download = page.waitForEvent('download');
  await page.click('#png-btn');
  const png = fs.readFileSync(await (await download).path());
  assert.deepEqual([...png.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], 'a PNG');
  assert.ok(png.length > 5000, 'with something drawn');

  await page.click('#json-btn');
  await page.waitForFunction(() => document.querySelector('#json-btn').textContent === 'Copied');
  const json = JSON.parse(await page.evaluate(() => navigator.clipboard.readText()));
  assert.deepEqual(json, await page.evaluate(() => window.ddrive.form.read()));
  assert.equal(json.trajectory.x.curve, '1');

  await page.click('#curl-btn');
  await page.waitForFunction(() => document.querySelector('#curl-btn').textContent === 'Copied');
  const command = await page.evaluate(() => navigator.clipboard.readText());
  assert.match(command, /^curl .*\/api\/v1\/simulate/);
  if (!fs.existsSync('/usr/bin/curl')) return;
  const { execFileSync } = await import('node:child_process');
  const out = JSON.parse(execFileSync('bash', ['-c', command], { encoding: 'utf8', timeout: 20000 }));
  assert.equal(out.metrics.waypoints_reached, 1, 'the curl command runs the config');
});
