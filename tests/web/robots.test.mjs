// The robots view in Debian's chromium against the real ddrive-server with two emulated robots
// (emu-1, emu-2): the fleet table, a calibration from its button, the software stop, and a
// session bound to a robot from the tracking form.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { dashboardFixture, rest, sampleJobBar, waitState, screenshot } from './harness.mjs';

let server;
let browser;
let page;
const { skip } = dashboardFixture({ emulate: 2 }, (f) => ({ server, browser, page } = f));

const row = (id) => `#robots-body tr[data-kind=robot][data-id="${id}"]`;
const jobRow = (id) => `#robots-body tr[data-kind=job][data-id="${id}"]`;
const cell = (id, i) => page.textContent(`${row(id)} td:nth-child(${i})`);
const calibrateButton = (id) => `${row(id)} button[data-action=calibrate]`;

async function showRobots() {
  await page.click('.view-tab[data-view=robots]');
  await page.waitForSelector('#view-robots:not([hidden])');
}

// Shorter calibration options, so that a job takes about ten seconds, not half a minute. The
// settle time still spans four of the emulated motor's 50 ms time constants: shorter, a probe
// under the deadband right after one above it still sees the wheel spinning down.
async function quickOptions() {
  if (!(await page.isVisible('#cal-settle'))) await page.click('.cal-options summary');
  await page.fill('#cal-settle', '0.2');
  await page.fill('#cal-measure', '0.3');
  await page.fill('#cal-points', '3');
}

test('the robots view lists the emulated robots, connected, with live link figures', { skip }, async () => {
  await showRobots();
  await page.waitForFunction(() => document.querySelectorAll('#robots-body tr[data-kind=robot] .state-connected').length === 2,
    null, { timeout: 15000 });
  const { json } = await rest(server, 'GET', '/api/v1/robots');
  const ids = await page.$$eval('#robots-body tr[data-kind=robot]', (rows) => rows.map((r) => r.dataset.id));
  assert.deepEqual(ids, json.robots.map((r) => r.id).sort());
  assert.deepEqual(ids, ['emu-1', 'emu-2']);
  for (const id of ids) {
    assert.equal(await cell(id, 2), 'connected');
    assert.match(await cell(id, 3), /^tcp 127\.0\.0\.1:\d+$/);
    assert.match(await cell(id, 4), /^\d+ s ago$/);
    assert.equal(await cell(id, 8), 'none', 'no calibration yet');
    assert.equal(await cell(id, 10), '–', 'no session');
    assert.equal(await cell(id, 11), '–', 'no driver');
  }
  // The emulators report 50 lines/s: the refresh shows it.
  await page.waitForFunction((sel) => Number(document.querySelector(sel).textContent) > 10, `${row('emu-1')} td:nth-child(5)`,
    { timeout: 5000 });
  assert.equal(await cell('emu-1', 6), '0', 'no malformed lines');
  assert.match(await cell('emu-1', 7), /^(\d+\.\d|–) \/ (\d+\.\d|–)$/);

  // About once a second while shown, never while hidden: counted on the page's own clock
  // (Playwright's fake timers), a second at a time, so that no wall-clock time is asserted.
  // Shown again once the clock is installed, the view's timer is one of the fake ones.
  const count = () => browser.requests.filter((u) => u.endsWith('/api/v1/robots')).length;
  // Resolves once the listing in flight, if any, is back (evaluate awaits the promise).
  const settled = () => page.evaluate(() => window.ddrive.robots.inflight);
  await page.click('.view-tab[data-view=sim]');
  await settled();
  await page.clock.install();
  await showRobots();  // one listing at once
  await settled();
  let n = count();
  for (let second = 0; second < 3; ++second) {
    await page.clock.runFor(1000);
    await settled();
  }
  assert.equal(count() - n, 3, 'one listing a second while shown');
  await page.click('.view-tab[data-view=sim]');
  await settled();
  n = count();
  await page.clock.runFor(3000);
  await settled();
  assert.equal(count() - n, 0, 'no refresh while the view is hidden');
  await page.clock.resume();  // time flows again for the tests after this one
  await showRobots();

  // Every control has a name.
  const unnamed = await page.evaluate(() => [...document.querySelectorAll('#view-robots input, #view-robots button, #view-robots progress, #estop-banner button')]
    .filter((el) => !el.closest('[hidden]'))
    .filter((el) => !((el.id && document.querySelector(`label[for="${el.id}"]`)) || el.getAttribute('aria-label') || (el.tagName === 'BUTTON' && el.textContent.trim())))
    .map((el) => el.outerHTML.slice(0, 80)));
  assert.deepEqual(unnamed, []);
  // Calibrate is reachable with the keyboard.
  await page.focus('#estop-engage');
  let reached = false;
  for (let i = 0; i < 10 && !reached; i++) {
    await page.keyboard.press('Tab');
    reached = await page.evaluate(() => document.activeElement.dataset.action === 'calibrate');
  }
  assert.ok(reached, 'Tab reaches a Calibrate button');
  assert.deepEqual(browser.errors, []);
});

test('a refused calibration shows the server\'s detail', { skip }, async () => {
  await showRobots();
  await quickOptions();
  await page.fill('#cal-settle', '0.01');
  const response = page.waitForResponse((r) => r.url().endsWith('/api/v1/robots/emu-1/calibration') && r.request().method() === 'POST');
  await page.click(calibrateButton('emu-1'));
  const problem = await (await response).json();
  assert.equal((await response).status(), 422);
  await page.waitForSelector(`${jobRow('emu-1')}[data-state=refused]`);
  const text = await page.textContent(`${jobRow('emu-1')} .job-result`);
  assert.ok(text.includes(problem.detail), `${text} names "${problem.detail}"`);
  assert.equal(await page.getAttribute('#cal-settle', 'aria-invalid'), 'true');
  await page.click(`${jobRow('emu-1')} button[data-action=dismiss]`);
  await page.waitForSelector(jobRow('emu-1'), { state: 'detached' });
});

test('Calibrate measures a robot: the progress bar advances and the new figures appear', { skip }, async () => {
  await showRobots();
  await quickOptions();
  const polls = () => browser.requests.filter((u) => u.endsWith('/api/v1/robots/emu-1/calibration/job')).length;
  const polled = polls();
  const t0 = Date.now();
  await page.click(calibrateButton('emu-1'));
  await page.waitForSelector(`${jobRow('emu-1')} progress`);
  assert.ok(await page.isDisabled(calibrateButton('emu-1')), 'Calibrate is off while the job runs');
  await page.waitForFunction((sel) => document.querySelector(sel).textContent === 'calibration', `${row('emu-1')} td:nth-child(11)`);
  // Sample the bar until the job ends.
  const samples = await sampleJobBar(page, jobRow('emu-1'), { t0, timeout: 40000, every: 150 });
  assert.equal(samples.state, 'done', `the job ended done (${samples.join(', ')})`);
  const between = new Set(samples.filter((v) => v > 0 && v < 1));
  assert.ok(between.size >= 3, `the bar went through several steps: ${[...between].join(', ')}`);
  for (let i = 1; i < samples.length; i++) assert.ok(samples[i] >= samples[i - 1], 'the bar never goes back');
  assert.equal(samples.at(-1), 1);
  // The fleet stream's calibration events fed the bar: hardly any polling.
  assert.ok(polls() - polled <= 2, `${polls() - polled} polls of the job`);

  // The result names the stored figures, as the server has them; `--emulate` robots have the
  // report's motors, L = 100 and slope 13 counts s/rad on every wheel and direction.
  const cal = (await rest(server, 'GET', '/api/v1/robots/emu-1/calibration')).json;
  for (const m of [cal.left.forward, cal.left.reverse, cal.right.forward, cal.right.reverse]) {
    assert.ok(Math.abs(m.deadband - 100) <= 3, `L ${m.deadband} within 3 counts of 100`);
    assert.ok(Math.abs(m.slope - 13) <= 0.39, `slope ${m.slope} within 3% of 13`);
  }
  const job = (await rest(server, 'GET', '/api/v1/robots/emu-1/calibration/job')).json;
  assert.equal(job.state, 'done');
  await page.waitForFunction((sel) => document.querySelector(sel)?.textContent.includes('slope'), `${jobRow('emu-1')} .job-result`);
  const result = await page.textContent(`${jobRow('emu-1')} .job-result`);
  assert.ok(result.includes(`Calibration ${job.calibration_id} stored`), result);
  assert.ok(result.includes(`forward L ${cal.left.forward.deadband.toFixed(0)}, slope ${cal.left.forward.slope.toFixed(2)}`), result);
  assert.ok(result.includes(`reverse L ${cal.right.reverse.deadband.toFixed(0)}, slope ${cal.right.reverse.slope.toFixed(2)}`), result);
  // The calibration column: per wheel and direction, L · slope; the age from `created`.
  const cells = await page.$$eval(`${row('emu-1')} td:nth-child(8) td`, (tds) => tds.map((td) => td.textContent));
  assert.deepEqual(cells, [cal.left.forward, cal.left.reverse, cal.right.forward, cal.right.reverse]
    .map((m) => `${m.deadband.toFixed(0)} · ${m.slope.toFixed(2)}`));
  assert.match(await cell('emu-1', 9), /^\d+ s ago$/);
  await page.waitForFunction((sel) => document.querySelector(sel).textContent === '–', `${row('emu-1')} td:nth-child(11)`);
  assert.ok(!(await page.isDisabled(calibrateButton('emu-1'))), 'Calibrate is back once the job ended');
  assert.equal(await cell('emu-2', 8), 'none', 'the other robot is unchanged');
  await screenshot(page, 'robots-calibrated');
  // The age grows with time.
  const age = Number((await cell('emu-1', 9)).split(' ')[0]);
  await page.waitForFunction(([sel, a]) => Number(document.querySelector(sel).textContent.split(' ')[0]) >= a + 2,
    [`${row('emu-1')} td:nth-child(9)`, age], { timeout: 5000 });
});

test('Stop all latches the software stop: the calibration ends, Calibrate is off until Release, which starts nothing', { skip }, async () => {
  await showRobots();
  await quickOptions();
  // A calibration that the software stop ends: the page shows the reason the server gives.
  // The view ignores the stream's calibration events here, so the bar must come from polling.
  await page.fill('#cal-points', '8');
  await page.evaluate(() => {
    const view = window.ddrive.robots;
    view.event = (msg) => { if (msg.event !== 'calibration') Object.getPrototypeOf(view).event.call(view, msg); };
  });
  const polls = () => browser.requests.filter((u) => u.endsWith('/api/v1/robots/emu-2/calibration/job')).length;
  const polled = polls();
  await page.click(calibrateButton('emu-2'));
  await page.waitForFunction((sel) => document.querySelector(sel)?.value > 0, `${jobRow('emu-2')} progress`, { timeout: 10000 });
  assert.ok(polls() > polled, 'the job was polled');
  await page.click('#estop-engage');
  await page.waitForSelector('#estop-banner:not([hidden])');
  assert.match(await page.textContent('#estop-banner'), /Software stop engaged/);
  assert.ok(await page.isVisible('#estop'), 'the top bar says so too');
  assert.equal((await rest(server, 'GET', '/api/v1/estop')).json.engaged, true);
  await page.waitForSelector(`${jobRow('emu-2')}[data-state=failed]`, { timeout: 5000 });
  await page.evaluate(() => { delete window.ddrive.robots.event; });
  const job = (await rest(server, 'GET', '/api/v1/robots/emu-2/calibration/job')).json;
  assert.equal(job.state, 'failed');
  assert.ok((await page.textContent(`${jobRow('emu-2')} .job-result`)).includes(job.reason), `the reason: ${job.reason}`);
  for (const id of ['emu-1', 'emu-2']) {
    await page.waitForFunction((sel) => document.querySelector(sel).disabled, calibrateButton(id));
    assert.match(await page.getAttribute(calibrateButton(id), 'title'), /software stop/);
  }
  await screenshot(page, 'robots-software-stop');
  // The latch holds in every view.
  await page.click('.view-tab[data-view=sim]');
  assert.ok(await page.isVisible('#estop-banner'));
  const sessions = (await rest(server, 'GET', '/api/v1/sessions')).json.sessions.map((s) => `${s.id}:${s.state}`);
  await page.click('#estop-release');
  await page.waitForSelector('#estop-banner', { state: 'hidden' });
  assert.equal((await rest(server, 'GET', '/api/v1/estop')).json.engaged, false);
  await page.waitForTimeout(500);
  assert.deepEqual((await rest(server, 'GET', '/api/v1/sessions')).json.sessions.map((s) => `${s.id}:${s.state}`), sessions,
    'releasing starts nothing');
  const robots = (await rest(server, 'GET', '/api/v1/robots')).json.robots;
  assert.deepEqual(robots.map((r) => r.driver), [null, null], 'nothing drives the robots');
  await showRobots();
  for (const id of ['emu-1', 'emu-2']) await page.waitForFunction((sel) => !document.querySelector(sel).disabled, calibrateButton(id));
  assert.deepEqual(browser.errors, []);
});

test('a session bound to a robot from the tracking form runs on it, and the robots view names it', { skip }, async () => {
  await page.click('.view-tab[data-view=sim]');
  await page.click('#presets button[data-preset="figure8"]');
  await page.fill('#f-duration-num', '4');
  await page.selectOption('#rate', '10');
  await page.focus('#f-robot');
  await page.waitForFunction(() => [...document.querySelectorAll('#f-robot option')].map((o) => o.value).join() === ',emu-1,emu-2');
  assert.equal(await page.textContent('#f-robot option[value=""]'), 'Simulated');
  await page.selectOption('#f-robot', 'emu-2');
  assert.equal(await page.textContent('#plot-btn'), 'Plot path on emu-2');
  // A robot runs in real time: the rate goes to 1x and the others are off while it is chosen.
  assert.equal(await page.inputValue('#rate'), '1');
  assert.deepEqual(await page.$$eval('#rate option', (os) => os.filter((o) => o.disabled).map((o) => o.value)), ['2', '10', 'max']);
  const before = await page.evaluate(() => window.ddrive.run.id);
  const bound = page.waitForResponse((r) => /\/api\/v1\/sessions\/[^/]+\/bind$/.test(r.url()));
  await page.click('#plot-btn');
  assert.equal((await bound).status(), 200);
  await page.waitForFunction((id) => window.ddrive.run.id !== null && window.ddrive.run.id !== id, before);
  const id = await page.evaluate(() => window.ddrive.run.id);
  await page.waitForFunction(() => window.ddrive.store.length > 10, null, { timeout: 15000 });
  assert.equal(await page.evaluate(() => window.ddrive.run.state), 'running');
  assert.match(await page.textContent('#session-label'), new RegExp(`session ${id} on emu-2`));
  const robot = (await rest(server, 'GET', '/api/v1/robots/emu-2')).json;
  assert.equal(robot.session, id, 'the robot names the session');
  assert.equal(robot.driver, 'session');
  const summary = (await rest(server, 'GET', `/api/v1/sessions/${id}`)).json;
  assert.equal(summary.robot, 'emu-2');
  // The robots view shows who drives what, and opens the session from there.
  await showRobots();
  await page.waitForFunction((sel) => document.querySelector(sel)?.textContent === 'session', `${row('emu-2')} td:nth-child(11)`);
  assert.equal(await cell('emu-2', 10), id);
  assert.match(await page.getAttribute(calibrateButton('emu-2'), 'title'), /driven by session/);
  assert.ok(await page.isDisabled(calibrateButton('emu-2')));
  await screenshot(page, 'robots-driven');
  await page.click(`${row('emu-2')} button[data-action=open]`);
  await page.waitForSelector('#view-sim:not([hidden])');
  assert.equal(await page.evaluate(() => window.ddrive.run.id), id);
  await waitState(page, ['finished', 'stopped', 'faulted'], 20000);
  assert.equal(await page.evaluate(() => window.ddrive.run.state), 'finished');
  const frames = (await rest(server, 'GET', `/api/v1/sessions/${id}/frames`)).json.frames;
  await page.waitForFunction((n) => window.ddrive.store.length === n, frames.length);
  assert.ok(frames.length >= 70, `${frames.length} frames`);
  await page.selectOption('#f-robot', '');
  assert.equal(await page.textContent('#plot-btn'), 'Plot path');
  assert.equal(await page.$$eval('#rate option', (os) => os.filter((o) => o.disabled).length), 0, 'every rate for the simulator');
  assert.deepEqual(browser.errors, []);
});

// The server's own children: the ddrive-robot process it started for --emulate.
function childrenOf(pid) {
  const out = [];
  for (const task of fs.readdirSync(`/proc/${pid}/task`)) {
    const text = fs.readFileSync(`/proc/${pid}/task/${task}/children`, 'utf8').trim();
    if (text) out.push(...text.split(/\s+/).map(Number));
  }
  return out;
}

test('robots that leave show as disconnected, live, and cannot be calibrated or chosen', { skip }, async () => {
  await showRobots();
  const emulators = childrenOf(server.pid).filter((pid) => fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8').includes('ddrive-robot'));
  assert.equal(emulators.length, 1, 'one ddrive-robot process runs both robots');
  process.kill(emulators[0], 'SIGTERM');
  await page.waitForFunction(() => document.querySelectorAll('#robots-body tr[data-kind=robot] .state-disconnected').length === 2,
    null, { timeout: 10000 });
  const robots = (await rest(server, 'GET', '/api/v1/robots')).json.robots;
  assert.deepEqual(robots.map((r) => r.connected), [false, false]);
  for (const id of ['emu-1', 'emu-2']) {
    assert.ok(await page.isDisabled(calibrateButton(id)));
    assert.match(await page.getAttribute(calibrateButton(id), 'title'), /not connected/);
  }
  // The calibration stays with the robot that left.
  assert.equal(await page.locator(`${row('emu-1')} td:nth-child(8) td`).count(), 4);
  await page.click('.view-tab[data-view=sim]');
  await page.focus('#f-robot');
  await page.waitForFunction(() => [...document.querySelectorAll('#f-robot option')].map((o) => o.value).join() === '');
  await screenshot(page, 'robots-disconnected');
  assert.deepEqual(browser.errors, []);
});
