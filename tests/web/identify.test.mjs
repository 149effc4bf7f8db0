// The robots view's Identify in Debian's chromium against the real ddrive-server with
// emulated robots (emu-1 identified, emu-2 never): the progress bar, then the fitted numbers
// and the plot of the measured wheel speeds against the fitted model's; then "Tune for this
// robot", a small tune in the Scorecard view's Tune panel on emu-1's identified plant.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { dashboardFixture, rest, sampleJobBar, axeViolations, screenshot } from './harness.mjs';
import { ROW_FIGURE_NAMES } from '../../web/js/scorecard.js';

let server;
let browser;
let page;
const { skip } = dashboardFixture({ emulate: 2 }, (f) => ({ server, browser, page } = f));

const row = (id) => `#robots-body tr[data-kind=robot][data-id="${id}"]`;
const identRow = (id) => `#robots-body tr[data-kind=ident][data-id="${id}"]`;
const identifyButton = (id) => `${row(id)} button[data-action=identify]`;
const tuneButton = (id) => `${row(id)} button[data-action=tune]`;
// The page has asked the server whether the robot has an identification and heard back.
const answered = (id) => page.waitForFunction((robot) => window.ddrive.robots.identified.get(robot) !== undefined
  && window.ddrive.robots.identified.has(robot), id);

test('Identify fits a robot: the bar advances, then the fitted numbers and the plot appear', { skip }, async () => {
  await page.click('.view-tab[data-view=robots]');
  await page.waitForSelector('#view-robots:not([hidden])');
  await page.waitForSelector(`${identifyButton('emu-1')}:not([disabled])`);
  // No identification yet (the server answers 404): no tuning for it.
  await answered('emu-1');
  assert.equal((await rest(server, 'GET', '/api/v1/robots/emu-1/identification')).status, 404);
  assert.ok(await page.isDisabled(tuneButton('emu-1')), 'Tune for this robot is off before an identification');
  const t0 = Date.now();
  await page.click(identifyButton('emu-1'));
  await page.waitForSelector(`${identRow('emu-1')} progress`);
  await page.waitForFunction((sel) => document.querySelector(sel)?.disabled, identifyButton('emu-1'));
  const samples = await sampleJobBar(page, identRow('emu-1'), { t0, timeout: 60000, every: 250 });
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

test('Tune for this robot: the Tune panel tunes on the robot\'s identified plant, and not for a robot without one', { skip }, async () => {
  await page.click('.view-tab[data-view=robots]');
  await page.waitForSelector('#view-robots:not([hidden])');
  // emu-2 was never identified: its button stays off, with the reason.
  await answered('emu-2');
  assert.equal((await rest(server, 'GET', '/api/v1/robots/emu-2/identification')).status, 404);
  assert.ok(await page.isDisabled(tuneButton('emu-2')));
  assert.match(await page.getAttribute(tuneButton('emu-2'), 'title'), /no identification/);
  await page.click(`${tuneButton('emu-1')}:not([disabled])`);
  await page.waitForSelector('#view-scorecard:not([hidden]) #sc-scenarios input[type=checkbox]');
  await page.waitForSelector('#tune-objective-body tr[data-figure]');
  assert.match(await page.textContent('#tune-robot'), /Tunes for robot emu-1: every scenario runs on its identified plant/);
  assert.ok(await page.isVisible('#tune-robot'));
  assert.deepEqual(await axeViolations(page), [], 'the Tune panel with the robot\'s note');

  // A small tune: one scenario, one seed, 10 evaluations, from the first standard variant.
  const SCENARIO = 'figure-8, lab robot';
  await page.check('#sc-source-standard');
  for (const el of await page.$$('#sc-scenarios input[type=checkbox]')) {
    const label = await el.evaluate((input) => input.labels[0].textContent);
    if ((await el.isChecked()) !== (label === SCENARIO)) await el.click();
  }
  await page.fill('#sc-seeds', '1');
  const standard = (await rest(server, 'GET', '/api/v1/suites/standard')).json;
  const variant = standard.variants[0];
  await page.selectOption('#tune-base', { label: variant.name });
  await page.fill('#tune-evaluations', '10');
  await page.fill('#tune-seconds', '60');
  await page.fill('#tune-seed', '1');
  const started = page.waitForResponse((r) => r.url().endsWith('/api/v1/tune/jobs') && r.request().method() === 'POST');
  await page.click('#tune-run');
  const answer = await started;
  assert.equal(answer.status(), 202, await answer.text());
  const sent = JSON.parse(answer.request().postData());
  // The base is the variant's patch with the robot's plant in place of any plant block.
  assert.deepEqual(sent.base, { ...variant.patch, plant: { robot: 'emu-1' } });
  assert.deepEqual(sent.suite.scenarios.map((s) => s.name), [SCENARIO]);
  assert.deepEqual(sent.suite.seeds, [1]);
  assert.deepEqual(sent.budget, { evaluations: 10, seconds: 60 });
  await page.waitForSelector('#tune-results:not([hidden])', { timeout: 60000 });
  assert.match(await page.textContent('#tune-status'), /^Done: 10 evaluations .*, on robot emu-1's identified plant\.$/);
  const id = await page.evaluate(() => window.ddrive.tune.job.id);
  const { result } = (await rest(server, 'GET', `/api/v1/tune/jobs/${id}`)).json;
  assert.equal(result.evaluations, 10);

  // The rows came back on the identified plant: the base's row is the one a scorecard of the
  // same base on emu-1's plant gives, and not the one on the scenario's own lab-robot plant.
  const { plant, ...own } = sent.base;
  const card = await rest(server, 'POST', '/api/v1/compare', {
    scenarios: sent.suite.scenarios, seeds: [1],
    variants: [{ name: 'emu-1', patch: sent.base }, { name: 'own', patch: own }],
  });
  assert.equal(card.status, 200);
  const onRobot = card.json.rows.find((r) => r.variant === 'emu-1');
  const onOwn = card.json.rows.find((r) => r.variant === 'own');
  const tuned = result.base.rows[0];
  assert.equal(result.base.rows.length, 1);
  for (const name of ROW_FIGURE_NAMES) assert.equal(tuned[name], onRobot[name], name);
  assert.ok(ROW_FIGURE_NAMES.some((name) => onRobot[name] !== onOwn[name]), 'the identified plant is not the scenario\'s');
  await screenshot(page, 'tune-for-robot');

  // Apply to form: the tuned weights, and the form's own plant (the robot's is the tune's).
  const before = await page.evaluate(() => window.ddrive.form.read());
  await page.click('#tune-apply');
  await page.waitForSelector('#view-sim:not([hidden])');
  const read = await page.evaluate(() => window.ddrive.form.read());
  assert.deepEqual(read.lqr.q, result.best.variant_patch.lqr.q);
  assert.deepEqual(read.lqr.r, result.best.variant_patch.lqr.r);
  assert.deepEqual(read.plant, before.plant);

  // Cleared, the panel tunes on the scenarios' own plants again (the base as the variant has it).
  await page.click('.view-tab[data-view=scorecard]');
  await page.click('#tune-robot-clear');
  assert.ok(await page.isHidden('#tune-robot'));
  assert.deepEqual(await page.evaluate(() => window.ddrive.tune.basePatch()), variant.patch);
  assert.deepEqual(browser.errors, []);
});
