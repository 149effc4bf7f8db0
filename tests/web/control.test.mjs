// The control law in the form (control.*: law, horizon, max_iterations, the model) and MPC's
// predicted path drawn beside the robot, live and in replay, in Debian's chromium against the
// real ddrive-server.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { dashboardFixture, plotRun, rest, waitState, settled, screenshot } from './harness.mjs';

let server;
let browser;
let page;
const { skip } = dashboardFixture({}, (f) => ({ server, browser, page } = f));

async function openOptions() {
  await page.evaluate(() => { document.getElementById('options-details').open = true; });
}

function plot(rate) { return plotRun(page, rate); }

test('the form writes control.* and reads it back', { skip }, async () => {
  await page.click('#presets button[data-preset="figure8"]');
  await openOptions();
  assert.equal(await page.isHidden('#f-horizon'), true, 'the horizon shows under MPC only');
  assert.notEqual(await page.evaluate(() => window.ddrive.form.read().control?.law), 'mpc', 'the preset\'s LQR');
  await page.selectOption('#f-law', 'mpc');
  assert.equal(await page.isVisible('#f-horizon'), true);
  await page.fill('#f-horizon', '30');
  await page.fill('#f-max-iter', '40');
  await page.check('#f-model');
  await page.fill('#f-model-lag', '0.25');
  await page.fill('#f-model-latency', '0.15');
  const control = await page.evaluate(() => window.ddrive.form.read().control);
  assert.deepEqual(control, { law: 'mpc', horizon: 30, max_iterations: 40, model: { motor_lag: 0.25, latency: 0.15 } });
  // Loaded back into the form, the same fields.
  await page.evaluate((c) => window.ddrive.form.load({ ...window.ddrive.form.read(), control: c }), control);
  assert.equal(await page.inputValue('#f-law'), 'mpc');
  assert.equal(await page.inputValue('#f-horizon'), '30');
  assert.equal(await page.isChecked('#f-model'), true);
  assert.equal(await page.inputValue('#f-model-latency'), '0.15');
  await page.uncheck('#f-model');
  assert.equal((await page.evaluate(() => window.ddrive.form.read().control)).model, undefined);
});

// Each bad value gets the server's message next to its own field, as the form does for others.
for (const [field, value, pointer] of [
  ['#f-horizon', '0', '/control/horizon'],
  ['#f-horizon', '101', '/control/horizon'],
  ['#f-max-iter', '0', '/control/max_iterations'],
  ['#f-model-lag', '-0.1', '/control/model/motor_lag'],
  ['#f-model-latency', '1.5', '/control/model/latency'],
]) {
  test(`${pointer} = ${value} shows the server's message on its field`, { skip }, async () => {
    await page.click('#presets button[data-preset="figure8"]');
    await openOptions();
    await page.selectOption('#f-law', 'mpc');
    await page.check('#f-model');
    await page.fill('#f-model-lag', '0.1');
    await page.fill('#f-model-latency', '0.05');
    const response = page.waitForResponse((r) => r.url().endsWith('/api/v1/sessions') && r.request().method() === 'POST');
    await page.fill(field, value);
    await page.click('#plot-btn');
    const answer = await response;
    assert.equal(answer.status(), 422);
    const problem = await answer.json();
    assert.equal(problem.pointer ?? problem.errors?.[0]?.pointer, pointer);
    const message = page.locator(`.field:has(${field}) .field-error`);
    await message.waitFor();
    assert.ok((await message.textContent()).length > 0);
    assert.equal(await page.getAttribute(field, 'aria-invalid'), 'true');
    await page.fill(field, field === '#f-horizon' ? '20' : field === '#f-max-iter' ? '30' : '0.1');
    await page.waitForFunction((f) => !document.querySelector(`.field:has(${f}) .field-error`), field);
  });
}

test('MPC\'s predicted path is drawn beside the robot, live and in replay', { skip }, async () => {
  await page.click('#presets button[data-preset="figure8"]');
  await openOptions();
  await page.fill('#f-duration', '8');
  await page.selectOption('#f-law', 'mpc');
  // Every plan the field draws, as the frame gave it.
  await page.evaluate(() => {
    const field = window.ddrive.field;
    window.plans = [];
    const draw = field.drawPlan.bind(field);
    field.drawPlan = (robot, plan) => { window.plans.push(plan.length); draw(robot, plan); };
  });
  const id = await plot(2);
  await page.waitForFunction(() => window.plans.length > 3, null, { timeout: 20000 });
  // Live: the last frame's path, every 4th of the 20 steps: 5 points, ahead of the robot.
  const live = await page.evaluate(() => {
    const s = window.ddrive.store;
    const i = s.length - 1;
    return { path: s.mpcPath(i), x: s.value('x', i), y: s.value('y', i) };
  });
  assert.equal(live.path.length, 5);
  const reach = Math.hypot(live.path[4][0] - live.x, live.path[4][1] - live.y);
  assert.ok(reach > 0.05 && reach < 1.5, `the plan reaches ${reach} m over 1 s`);
  await screenshot(page, 'mpc-plan');
  await page.selectOption('#rate', 'max');
  await waitState(page, ['finished', 'stopped'], 60000);
  // The session's frames carry it (the replay's and the record's source).
  const frames = (await rest(server, 'GET', `/api/v1/sessions/${id}/frames?from=0&to=10`)).json;
  const list = Array.isArray(frames) ? frames : frames.frames;
  assert.ok(list.every((f) => Array.isArray(f.mpc_path) && f.mpc_path.length === 5));
  // Replay: scrubbing back draws the plan of the frame shown.
  await settled(page);
  const n = await page.evaluate(() => window.ddrive.store.length);
  await page.evaluate(() => { window.plans = []; });
  await page.locator('#scrub').fill(String(Math.floor(n / 2)));
  await page.waitForFunction(() => window.ddrive.run.cursor !== null);
  await settled(page);
  assert.ok(await page.evaluate(() => window.plans.length > 0), 'the plan drawn at the cursor');
});

test('the LQR law draws no plan', { skip }, async () => {
  await page.click('#presets button[data-preset="figure8"]');
  await openOptions();
  await page.selectOption('#f-law', 'lqr');
  await page.fill('#f-duration', '2');
  await plot('max');
  await waitState(page, ['finished', 'stopped'], 60000);
  assert.equal(await page.evaluate(() => window.ddrive.store.paths.length), 0);
});
