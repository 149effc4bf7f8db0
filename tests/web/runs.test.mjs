// Recorded runs in Debian's chromium against the real ddrive-server: the history with its
// filters, a run opened into the Simulation view, replayed and scrubbed, the time plots'
// linked cursors and zoom, and run B drawn over the run shown.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  dashboardFixture, rest, fakeRobot, canvasInk, inkAll, waitState, settled, screenshot, PLOTS,
} from './harness.mjs';

let server;
let browser;
let page;
const { skip } = dashboardFixture({}, (f) => ({ server, browser, page } = f));

const frame2 = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

async function preset(name) {
  const { json } = await rest(server, 'GET', '/api/v1/presets');
  return structuredClone(json.presets.find((p) => p.name === name).config);
}

// Runs a config to its end over REST and returns the run the server recorded of it.
async function recorded(config, { robot = null, rate = 'max' } = {}) {
  const created = await rest(server, 'POST', '/api/v1/sessions', config);
  assert.equal(created.status, 201, created.text);
  const { id } = created.json;
  if (robot) assert.equal((await rest(server, 'POST', `/api/v1/sessions/${id}/bind`, { robot })).status, 200);
  assert.equal((await rest(server, 'POST', `/api/v1/sessions/${id}/start`, { rate })).status, 200);
  for (let i = 0; i < 600; i++) {
    // Listed from its first batch on: the record with its end.
    const run = (await rest(server, 'GET', '/api/v1/runs')).json.runs.find((r) => r.session === id && r.state !== 'running');
    if (run) return run;
    await new Promise((r) => setTimeout(r, 50));
  }
  throw new Error(`session ${id} was not recorded`);
}

const runs = {};

test('the history lists the recorded runs with their config and metrics, filters them, and opens one', { skip }, async () => {
  const figure8 = await preset('figure8');
  figure8.duration = 10;
  runs.figure8 = await recorded(figure8);
  runs.path = await recorded(await preset('sine_path'));
  runs.capped = await recorded({ ...figure8, constraints: { enabled: true, motor: { slope: 13, deadband: 100 } } });
  const robot = fakeRobot(await server.robotPort(), 'hist-1');
  await robot.connected;
  for (let i = 0; i < 100 && !(await rest(server, 'GET', '/api/v1/robots/hist-1')).json?.connected; i++) await page.waitForTimeout(25);
  runs.robot = await recorded({ ...figure8, duration: 1 }, { robot: 'hist-1', rate: 1 });
  robot.close();

  await page.click('.view-tab[data-view=history]');
  const rowIds = () => page.$$eval('#history-body tr[data-id]', (rows) => rows.map((r) => Number(r.dataset.id)));
  await page.waitForFunction(() => document.querySelectorAll('#history-body tr[data-id]').length === 4);
  const listed = (await rest(server, 'GET', '/api/v1/runs')).json.runs;
  assert.deepEqual(await rowIds(), listed.map((r) => r.id), 'newest first, as the server lists them');
  // Each row: the mode, plant and robot, the config in a line, the metrics as recorded.
  for (const r of listed) {
    const cells = await page.$$eval(`#history-body tr[data-id="${r.id}"] td`, (tds) => tds.map((td) => td.textContent));
    assert.equal(cells[3], r.mode);
    assert.equal(cells[4], r.plant);
    assert.equal(cells[5], r.robot ?? '–');
    assert.equal(cells[8], r.metrics.mean_error.toFixed(4));
    assert.equal(cells[9], r.metrics.max_error.toFixed(4));
    assert.equal(cells[10], `${(100 * r.metrics.saturated_fraction).toFixed(1)} %`);
    if (r.mode === 'path') assert.match(cells[7], new RegExp(`^${r.summary.path.waypoint_count} waypoints at 0\\.\\d\\d m/s; Q diag`));
    else assert.match(cells[7], /^x 1\.00·sin\(1\.00t\), y 0\.50·sin\(2\.00t\); Q diag\(1, 1, 1\), R diag\(1, 1\); Ts 0\.050 s/);
  }
  await screenshot(page, 'history');
  // The filters ask the server.
  const filtered = async (select, value, want) => {
    const asked = page.waitForResponse((r) => r.url().includes('/api/v1/runs?') && r.url().includes(`${select.slice(2)}=${value}`));
    await page.selectOption(`#${select}`, value);
    await asked;
    await page.waitForFunction((n) => document.querySelectorAll('#history-body tr[data-id]').length === n, want.length);
    assert.deepEqual(await rowIds(), want);
  };
  // (The sine path preset runs on the constrained plant, like the capped figure-8.)
  const where = (key, value) => listed.filter((r) => r[key] === value).map((r) => r.id);
  assert.deepEqual(where('plant', 'constrained'), [runs.capped.id, runs.path.id]);
  await filtered('h-mode', 'path', [runs.path.id]);
  await page.selectOption('#h-mode', '');
  await filtered('h-plant', 'constrained', where('plant', 'constrained'));
  await page.selectOption('#h-plant', '');
  await filtered('h-robot', 'hist-1', [runs.robot.id]);
  await page.selectOption('#h-robot', '');
  await page.waitForFunction(() => document.querySelectorAll('#history-body tr[data-id]').length === 4);

  // Open: the run in the Simulation view, its frames, config and metrics.
  await page.click(`#history-body tr[data-id="${runs.figure8.id}"] button[data-action=open]`);
  await page.waitForFunction((id) => window.ddrive.run.record?.id === id && window.ddrive.store.length === 200, runs.figure8.id);
  // The readouts and the plots are drawn from it on the next animation frames.
  await settled(page);
  assert.equal(await page.isVisible('#view-sim'), true);
  assert.equal(await page.textContent('#m-mean'), `${runs.figure8.metrics.mean_error.toFixed(3)} m`);
  assert.equal(await page.textContent('#m-state'), 'finished');
  assert.equal(await page.textContent('#session-label'), `run ${runs.figure8.id} (session ${runs.figure8.session})`);
  assert.equal(await page.inputValue('#f-duration-num'), '10', 'the form holds the run\'s config');
  const drawn = await inkAll(page);
  assert.ok(drawn.main.blue > 300, 'the robot\'s history is drawn');
  for (const name of ['error', 'input', 'gain']) assert.ok(drawn[name].color > 100, `the ${name} plot has curves`);
  assert.deepEqual(browser.errors, []);
});

test('scrubbed to a step, the readouts show that step\'s frame; the replay plays at 1x, 4x and max from the cursor', { skip }, async () => {
  const frames = (await rest(server, 'GET', `/api/v1/runs/${runs.figure8.id}/frames`)).json.frames;
  for (const k of [57, 0, 143]) {
    await page.locator('#scrub').fill(String(k));
    await page.waitForFunction((i) => window.ddrive.run.cursor === i, k);
    await frame2();
    const f = frames[k];
    const head = `step ${k}, t = ${f.t.toFixed(2)} s`;
    assert.equal(await page.textContent('#ro-error'), `${head}: error ${f.error.toFixed(4)} m`);
    assert.equal(await page.textContent('#ro-input'), `${head}: V ${f.v.toFixed(3)} m/s, ω ${f.omega.toFixed(3)} rad/s`);
    assert.equal(await page.textContent('#field-readout'),
      `${head}: robot (${f.x.toFixed(3)} m, ${f.y.toFixed(3)} m, ${f.theta.toFixed(3)} rad), desired (${f.x_ref.toFixed(3)} m, ${f.y_ref.toFixed(3)} m, ${f.theta_ref.toFixed(3)} rad)`);
    assert.ok((await page.textContent('#ro-gain')).startsWith(`${head}: k11 ${f.k[0][0].toFixed(3)}, k12 ${f.k[0][1].toFixed(3)}`));
    assert.equal(await page.textContent('#scrub-out'), `t = ${f.t.toFixed(2)} s`);
    assert.equal(await page.getAttribute('#scrub', 'aria-valuetext'), `step ${k}, ${f.t.toFixed(2)} seconds`);
    // Every plot's cursor is at that instant, the main plot shows the run up to it.
    assert.deepEqual(await page.evaluate(() => Object.values(window.ddrive.plots).map((p) => p.marker)), [f.t, f.t, f.t]);
    assert.equal(await page.evaluate(() => window.ddrive.field.shown()), k + 1);
  }
  // The keyboard steps the slider one control step at a time.
  await page.focus('#scrub');
  await page.keyboard.press('ArrowRight');
  await page.waitForFunction(() => window.ddrive.run.cursor === 144);
  await screenshot(page, 'scrubbed');

  // Play from the cursor, pause where it is, go on from there.
  for (const [rate, factor] of [['1', 1], ['4', 4], ['max', 50]]) {
    await page.selectOption('#replay-rate', rate);
    await page.locator('#scrub').fill('20');
    await page.click('#replay-btn');
    assert.equal(await page.textContent('#replay-btn'), 'Pause');
    assert.equal(await page.evaluate(() => window.ddrive.run.replay.rate), factor);
    assert.equal(await page.evaluate(() => window.ddrive.run.replay.t0), frames[20].t, 'from the cursor');
    if (rate !== 'max') {
      await page.waitForFunction(() => window.ddrive.run.cursor > 24);
      await page.click('#replay-btn');
      const held = await page.evaluate(() => window.ddrive.run.cursor);
      assert.equal(await page.evaluate(() => window.ddrive.run.replay), null);
      await page.waitForTimeout(200);
      assert.equal(await page.evaluate(() => window.ddrive.run.cursor), held, 'paused where it was');
      await page.keyboard.press('Tab');  // Play is operable from the keyboard too
      await page.focus('#replay-btn');
      await page.keyboard.press('Enter');
      assert.equal(await page.evaluate(() => window.ddrive.run.replay.t0), frames[held].t, 'on from the pause');
    }
    if (rate === '1') {
      // Scrubbing takes over from a replay (the 1x replay would take the rest of the run).
      await page.locator('#scrub').fill('199');
      assert.equal(await page.evaluate(() => window.ddrive.run.replay), null);
    }
    // At the end the cursor lets go: the whole run shows again.
    await page.waitForFunction(() => window.ddrive.run.replay === null && window.ddrive.run.cursor === null, null, { timeout: 20000 });
    assert.equal(await page.textContent('#replay-btn'), 'Play');
  }
});

// The x scale of every time plot: [min, max].
const scales = () => page.evaluate(() => Object.values(window.ddrive.plots).map((p) => [p.u.scales.x.min, p.u.scales.x.max]));

test('a cursor on one time plot moves the others and the main plot; a drag zooms every time axis; a click moves the timeline', { skip }, async () => {
  await page.click('.view-tab[data-view=sim]');
  await frame2();
  const over = await page.locator('#plot-error .u-over').boundingBox();
  await page.mouse.move(over.x + over.width * 0.3, over.y + over.height / 2);
  await page.waitForFunction(() => window.ddrive.field.hoverT !== null);
  const hover = await page.evaluate(() => {
    const { plots, field } = window.ddrive;
    return { t: field.hoverT, lefts: Object.values(plots).map((p) => p.u.cursor.left), at: Object.values(plots).map((p) => p.u.posToVal(p.u.cursor.left, 'x')) };
  });
  // The same instant on every plot (to a pixel's worth of time), and on the main plot.
  const pixel = (await scales())[0][1] / over.width;
  for (const t of hover.at) assert.ok(Math.abs(t - hover.t) <= 1.5 * pixel, `synced: ${hover.at} vs ${hover.t}`);
  assert.ok(Math.abs(hover.t - 0.3 * (await scales())[0][1]) <= 2 * pixel, `at 30 % of the axis: ${hover.t}`);
  await screenshot(page, 'linked-cursor');
  await page.mouse.move(over.x - 20, over.y - 20);
  await page.waitForFunction(() => window.ddrive.field.hoverT === null);

  // A click on a plot puts the timeline's cursor there.
  await page.mouse.click(over.x + over.width * 0.5, over.y + over.height / 2);
  await page.waitForFunction(() => window.ddrive.run.cursor !== null);
  // The cursor moves at the click; the slider follows on the next animation frame.
  await page.waitForFunction(() => Number(document.querySelector('#scrub').value) === window.ddrive.run.cursor);
  const picked = await page.evaluate(() => ({ i: window.ddrive.run.cursor, t: window.ddrive.store.value('t', window.ddrive.run.cursor), scrub: Number(document.querySelector('#scrub').value) }));
  assert.ok(Math.abs(picked.t - 0.5 * (await scales())[0][1]) <= 0.05 + 2 * pixel, `cursor at ${picked.t}`);
  assert.equal(picked.scrub, picked.i, 'the slider follows');

  // A drag across the error plot zooms every plot to that span.
  const full = await scales();
  await page.mouse.move(over.x + over.width * 0.2, over.y + over.height / 2);
  await page.mouse.down();
  await page.mouse.move(over.x + over.width * 0.3, over.y + over.height / 2, { steps: 4 });
  await page.mouse.move(over.x + over.width * 0.4, over.y + over.height / 2, { steps: 4 });
  await page.mouse.up();
  await page.waitForFunction(() => window.ddrive.timeAxis.zoom !== null);
  const zoomed = await scales();
  for (const s of zoomed) assert.deepEqual(s, zoomed[0], 'linked zoom');
  const span = full[0][1] - full[0][0];
  assert.ok(Math.abs(zoomed[0][0] - (full[0][0] + 0.2 * span)) <= 2 * pixel && Math.abs(zoomed[0][1] - (full[0][0] + 0.4 * span)) <= 2 * pixel,
    `zoomed to 20-40 %: ${zoomed[0]} of ${full[0]}`);
  assert.equal(picked.i, await page.evaluate(() => window.ddrive.run.cursor), 'a drag is not a click');
  await screenshot(page, 'linked-zoom');
  // The buttons zoom too (from the keyboard), and All shows the whole run again.
  await page.focus('#zoom-out');
  await page.keyboard.press('Enter');
  const out = await scales();
  assert.ok(out[0][1] - out[0][0] > zoomed[0][1] - zoomed[0][0], 'zoomed out');
  await page.focus('#zoom-all');
  await page.keyboard.press('Enter');
  assert.deepEqual(await scales(), full);
  assert.equal(await page.evaluate(() => window.ddrive.timeAxis.zoom), null);
  await page.click('#zoom-in');
  assert.notEqual(await page.evaluate(() => window.ddrive.timeAxis.zoom), null);
  // A double click on a plot zooms out all of them.
  await page.mouse.dblclick(over.x + over.width * 0.5, over.y + over.height / 2);
  await page.waitForFunction(() => window.ddrive.timeAxis.zoom === null);
  assert.deepEqual(await scales(), full);
});

test('run B (the form changed and simulated, or a recorded run) is drawn over the run shown on every plot, with an offset, and the metrics compared', { skip }, async () => {
  // A: a live figure-8 to its end.
  await page.click('#presets button[data-preset="figure8"]');
  await page.fill('#f-duration-num', '10');
  await page.selectOption('#rate', 'max');
  await page.click('#plot-btn');
  await waitState(page, ['finished']);
  await page.waitForFunction(() => window.ddrive.run.metrics !== null);
  await settled(page);
  const before = await inkAll(page);
  for (const name of Object.keys(PLOTS)) assert.equal(before[name].magenta, 0, `no B on the ${name} plot yet`);
  const a = (await rest(server, 'GET', `/api/v1/sessions/${await page.evaluate(() => window.ddrive.run.id)}`)).json.metrics;

  // B: the same config with heavier position weights, through POST /api/v1/simulate.
  await page.fill('#f-qx', '20');
  await page.fill('#f-qy', '20');
  const config = await page.evaluate(() => window.ddrive.form.read());
  await page.click('#ab-simulate');
  await page.waitForFunction(() => window.ddrive.overlay.active);
  // B goes on every plot within a few frames (each time plot within a frame's budget).
  await settled(page);
  const b = (await rest(server, 'POST', '/api/v1/simulate', config)).json;
  assert.equal(await page.evaluate(() => window.ddrive.overlay.store.length), b.frames.length);
  assert.equal(await page.textContent('#ab-label'), `B: the form, simulated (${b.frames.length} steps)`);
  const drawn = await inkAll(page);
  for (const name of Object.keys(PLOTS)) assert.ok(drawn[name].magenta > 60, `B on the ${name} plot (${drawn[name].magenta} px)`);
  assert.ok(drawn.main.blue > 300, 'A stays on the main plot');
  await screenshot(page, 'overlay');
  // The table: A, B and B - A, from the metrics of both.
  assert.equal(await page.isVisible('#ab-table'), true);
  assert.equal(await page.isVisible('#metrics'), false);
  for (const key of ['mean_error', 'max_error', 'mean_error_after_2s', 'final_error']) {
    assert.equal(await page.textContent(`#ab-a-${key}`), `${a[key].toFixed(4)} m`, `A ${key}`);
    assert.equal(await page.textContent(`#ab-b-${key}`), `${b.metrics[key].toFixed(4)} m`, `B ${key}`);
    const d = b.metrics[key] - a[key];
    assert.equal(await page.textContent(`#ab-d-${key}`), `${d > 0 ? '+' : ''}${d.toFixed(4)} m`, `B - A ${key}`);
  }
  // The readouts say B's value at the same instant too.
  await page.locator('#scrub').fill('40');
  await frame2();
  assert.equal(await page.textContent('#ro-error'), `step 40, t = 2.00 s: error ${(await page.evaluate(() => window.ddrive.store.value('error', 40))).toFixed(4)} m (B ${b.frames[40].error.toFixed(4)} m)`);

  // An offset shifts B on the time plots (and on the main plot, B's robot at t - offset).
  const shifted = await canvasInk(page, PLOTS.error);
  await page.fill('#ab-offset', '1.5');
  // B's series are made again on the next draw after the input.
  await page.waitForFunction(() => window.ddrive.plots.error.overlayData?.[0]?.[0] === 1.5);
  await frame2();
  assert.notEqual((await canvasInk(page, PLOTS.error)).hash, shifted.hash, 'B moved on the error plot');
  assert.equal(await page.textContent('#ro-error'), `step 40, t = 2.00 s: error ${(await page.evaluate(() => window.ddrive.store.value('error', 40))).toFixed(4)} m (B ${b.frames[10].error.toFixed(4)} m)`);
  assert.ok((await page.textContent('#field-readout')).includes(`; B robot (${b.frames[10].x.toFixed(3)} m, ${b.frames[10].y.toFixed(3)} m, ${b.frames[10].theta.toFixed(3)} rad) at t = 0.50 s`));

  // B from the history: a recorded run.
  await page.click('.view-tab[data-view=history]');
  await page.waitForSelector(`#history-body tr[data-id="${runs.capped.id}"]`);
  await page.click(`#history-body tr[data-id="${runs.capped.id}"] button[data-action=overlay]`);
  await page.waitForFunction((id) => document.querySelector('#ab-label').textContent.startsWith(`B: run ${id} `), runs.capped.id);
  // The label is set with B; the A/B table on the next animation frame.
  await settled(page);
  assert.equal(await page.isVisible('#view-sim'), true);
  assert.equal(await page.textContent('#ab-b-saturated_fraction'), `${(100 * runs.capped.metrics.saturated_fraction).toFixed(1)} %`);
  assert.ok((await canvasInk(page, PLOTS.main)).magenta > 60, 'the recorded B on the main plot');
  // Clear B: gone from every plot (each time plot within a frame's budget).
  await page.click('#ab-clear');
  await settled(page);
  const cleared = await inkAll(page);
  for (const name of Object.keys(PLOTS)) assert.equal(cleared[name].magenta, 0, `B gone from the ${name} plot`);
  assert.equal(await page.isVisible('#metrics'), true);
  assert.deepEqual(browser.errors, []);
});
