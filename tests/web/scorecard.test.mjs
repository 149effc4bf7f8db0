// The Scorecard view and the form's feasibility banner in Debian's chromium against the real
// ddrive-server: a small suite (2 scenarios x 2 variants x 1 seed) run as a job with its
// progress, its tables equal to the job's JSON, sorted and the best marked, a bad patch named by
// its pointer, a row opened as a run and two rows overlaid; the banner for the report's figure-8
// under constraints and its one click; the options in the form and in its JSON.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { dashboardFixture, checkOnly, rest, axeViolations, waitState, screenshot } from './harness.mjs';
import { ROW_FIGURE_NAMES, formatFigure } from '../../web/js/scorecard.js';
import { feasibilityText } from '../../web/js/feasibility.js';

let server;
let browser;
let page;
const { skip } = dashboardFixture({}, (f) => ({ server, browser, page } = f));

// The small suite: the figure-8 on the report's constrained plant and on the lab robot (a
// realistic plant, so the seed is set), the report's LQR and the auto time scaling.
const SCENARIOS = ['figure-8, constrained', 'figure-8, lab robot'];
const VARIANTS = ['report LQR', 'time scaling auto'];

async function showScorecard() {
  await page.click('.view-tab[data-view=scorecard]');
  await page.waitForSelector('#view-scorecard:not([hidden]) #sc-scenarios input[type=checkbox]');
}

function pick(box, names) { return checkOnly(page, box, names); }

// The table's cells of one row: {key: {value, text}}.
const cells = (selector) => page.$$eval(`${selector} td[data-key]`, (tds) => Object.fromEntries(
  tds.map((td) => [td.dataset.key, { value: td.dataset.value, text: td.textContent.replace(' (best)', ''), best: td.classList.contains('best') }])));

let card;  // the job's result, as the server answers GET /api/v1/compare/jobs/{id}

test('a small suite runs as a job to 100 %, and its tables are the job\'s JSON, sorted and the best marked', { skip }, async () => {
  await showScorecard();
  assert.deepEqual(await axeViolations(page), [], 'the view without results');
  await pick('sc-scenarios', SCENARIOS);
  await pick('sc-variants', VARIANTS);
  await page.fill('#sc-seeds', '1');
  const started = page.waitForResponse((r) => r.url().endsWith('/api/v1/compare/jobs') && r.request().method() === 'POST');
  await page.click('#sc-run');
  const sent = JSON.parse((await started).request().postData());
  assert.deepEqual(sent.scenarios.map((s) => s.name), SCENARIOS);
  assert.deepEqual(sent.variants.map((v) => v.name), VARIANTS);
  assert.deepEqual(sent.seeds, [1]);
  await page.waitForSelector('#sc-results:not([hidden])', { timeout: 30000 });
  assert.equal(await page.evaluate(() => document.querySelector('#sc-progress').value), 1);
  assert.equal(await page.textContent('#sc-progress-text'), '4 of 4 runs, 100 %');
  assert.equal(await page.textContent('#sc-status'), 'Done: 4 runs.');
  const id = await page.evaluate(() => window.ddrive.scorecard.job.id);
  const job = await rest(server, 'GET', `/api/v1/compare/jobs/${id}`);
  assert.equal(job.status, 200);
  assert.equal(job.json.state, 'done');
  card = job.json.result;
  assert.equal(card.rows.length, 4);
  // The tables read the server's figure table: every figure a column, titled by it.
  const figures = (await rest(server, 'GET', '/api/v1/scorecard/figures')).json.figures;
  const rowFigures = ROW_FIGURE_NAMES.map((name) => figures.find((f) => f.name === name));
  const titles = await page.$$eval('#sc-summary thead th[data-key] button', (bs) => bs.map((b) => b.textContent));
  assert.deepEqual(titles.slice(1), figures.map((f) => (f.unit ? `${f.label} [${f.unit}]` : f.label)));

  // Per variant: every figure as the server has it (the value exact, the text its format), the
  // best per column where the server's `best` says.
  for (const s of card.summary) {
    const row = await cells(`#sc-summary-body tr[data-variant="${s.variant}"]`);
    for (const f of figures) {
      assert.equal(row[f.name].value, String(s[f.name]), `${s.variant} ${f.name}`);
      assert.equal(row[f.name].text, formatFigure(f, s[f.name]));
      assert.equal(row[f.name].best, card.best[f.name] === s.variant, `${s.variant} best at ${f.name}`);
    }
  }
  // The auto time scaling keeps the wheels within their limits: it saturates less (a worked
  // expectation, not a stored figure), and the best mark says so.
  const bySat = Object.fromEntries(card.summary.map((s) => [s.variant, s.saturated_fraction]));
  assert.ok(bySat['time scaling auto'] < bySat['report LQR']);
  assert.equal(card.best.saturated_fraction, 'time scaling auto');
  assert.equal(await page.$$eval('#sc-summary-body td.best[data-key=saturated_fraction]', (tds) => tds.length), 1);

  // Sorted by the figure chosen: ascending, then descending on a second click.
  const order = () => page.$$eval('#sc-summary-body tr', (trs) => trs.map((tr) => tr.dataset.variant));
  const sortedBy = (key, down) => [...card.summary].sort((a, b) => (down ? b[key] - a[key] : a[key] - b[key])).map((s) => s.variant);
  await page.click('#sc-summary button[data-sort=max_error]');
  assert.deepEqual(await order(), sortedBy('max_error', false));
  assert.equal(await page.getAttribute('#sc-summary th[data-key=max_error]', 'aria-sort'), 'ascending');
  await page.click('#sc-summary button[data-sort=max_error]');
  assert.deepEqual(await order(), sortedBy('max_error', true));
  assert.equal(await page.getAttribute('#sc-summary th[data-key=max_error]', 'aria-sort'), 'descending');
  await page.click('#sc-summary button[data-sort=saturated_fraction]');
  assert.deepEqual(await order(), sortedBy('saturated_fraction', false));
  assert.equal(await page.$$eval('#sc-summary th[aria-sort]', (ths) => ths.length), 1);

  // Per scenario: every run in the server's order with its figures.
  assert.equal(await page.$$eval('#sc-rows-body tr', (trs) => trs.length), card.rows.length);
  for (let i = 0; i < card.rows.length; i++) {
    const r = card.rows[i];
    const head = await page.$$eval(`#sc-rows-body tr[data-index="${i}"] > *`, (els) => els.slice(1, 4).map((el) => el.textContent));
    assert.deepEqual(head, [r.scenario, r.variant, String(r.seed)]);
    const row = await cells(`#sc-rows-body tr[data-index="${i}"]`);
    for (const f of rowFigures) {
      assert.equal(row[f.name].value, String(r[f.name]), `row ${i} ${f.name}`);
      assert.equal(row[f.name].text, formatFigure(f, r[f.name]));
    }
    assert.equal(row.stop_reason.text, r.stop_reason);
  }
  await screenshot(page, 'scorecard');
  assert.deepEqual(await axeViolations(page), [], 'the view with results');
});

test('a patch that is not JSON is refused in the page, and one the server refuses shows its pointer', { skip }, async () => {
  await showScorecard();
  let posted = 0;
  const count = (r) => { if (r.url().endsWith('/api/v1/compare/jobs') && r.method() === 'POST') posted += 1; };
  page.on('request', count);
  await page.fill('#sc-patch', '{"lqr": {"q": [1, 1');
  assert.match(await page.textContent('#sc-patch-error'), /^not JSON: /);
  assert.equal(await page.getAttribute('#sc-patch', 'aria-invalid'), 'true');
  await page.click('#sc-run');
  assert.equal(posted, 0, 'nothing sent');
  page.off('request', count);
  // Valid JSON, a Q the server refuses: its pointer is inside the typed variant (the third).
  await page.fill('#sc-patch', '{"lqr": {"q": [1, -1, 1]}}');
  assert.equal(await page.isHidden('#sc-patch-error'), true);
  const refused = page.waitForResponse((r) => r.url().endsWith('/api/v1/compare/jobs') && r.status() === 422);
  await page.click('#sc-run');
  const problem = await (await refused).json();
  assert.equal(problem.pointer, '/variants/2/patch/lqr/q');
  await page.waitForSelector('#sc-patch-error:not([hidden])');
  assert.match(await page.textContent('#sc-patch-error'), /^\/variants\/2\/patch\/lqr\/q: on scenario 'figure-8, constrained': .*positive diagonal/);
  assert.equal(await page.getAttribute('#sc-patch', 'aria-invalid'), 'true');
  // The results of the last job stay.
  assert.equal(await page.isVisible('#sc-results'), true);
  await page.fill('#sc-patch', '');
});

test('a row opens its run in the Simulation view, and two rows overlay as A and B', { skip }, async () => {
  await showScorecard();
  // The lab robot's auto-scaled run (a realistic plant, seed 1, the patch merged in).
  const i = card.rows.findIndex((r) => r.scenario === SCENARIOS[1] && r.variant === VARIANTS[1]);
  const simulated = page.waitForResponse((r) => r.url().endsWith('/api/v1/simulate') && r.request().method() === 'POST');
  await page.click(`#sc-rows-body button[data-open="${i}"]`);
  const config = JSON.parse((await simulated).request().postData());
  assert.equal(config.trajectory.time_scaling.mode, 'auto');
  assert.equal(config.plant.seed, 1);
  await page.waitForSelector('#view-sim:not([hidden])');
  await waitState(page, ['finished']);
  const shown = await page.evaluate(() => ({
    steps: window.ddrive.store.length, metrics: window.ddrive.run.metrics, label: document.querySelector('#session-label').textContent,
  }));
  const row = card.rows[i];
  // The same run as the scorecard's: the same steps and figures (the simulation is deterministic).
  assert.equal(shown.steps, row.steps);
  for (const key of ['rms_error', 'mean_error_after_2s', 'max_error', 'final_error', 'saturated_fraction']) assert.equal(shown.metrics[key], row[key], key);
  assert.equal(shown.label, `${row.scenario} × ${row.variant}, seed 1`);
  assert.deepEqual(await page.evaluate(() => window.ddrive.form.read().plant?.seed), 1, 'the run\'s config in the form');

  // Two rows picked: the first as A, the second as B.
  await showScorecard();
  const a = card.rows.findIndex((r) => r.scenario === SCENARIOS[0] && r.variant === VARIANTS[0]);
  const b = card.rows.findIndex((r) => r.scenario === SCENARIOS[0] && r.variant === VARIANTS[1]);
  assert.equal(await page.isDisabled('#sc-overlay'), true);
  await page.check(`#sc-rows-body input[data-pick="${a}"]`);
  await page.check(`#sc-rows-body input[data-pick="${b}"]`);
  await page.click('#sc-overlay');
  await page.waitForFunction(() => window.ddrive.overlay.active);
  const both = await page.evaluate(() => ({
    a: window.ddrive.run.metrics, b: window.ddrive.overlay.metrics, label: window.ddrive.overlay.label,
  }));
  assert.equal(both.a.rms_error, card.rows[a].rms_error);
  assert.equal(both.b.rms_error, card.rows[b].rms_error);
  assert.equal(both.label, `${SCENARIOS[0]} × ${VARIANTS[1]}, seed 1`);
  assert.equal(await page.isVisible('#ab-table'), true);
  await page.click('#ab-clear');
  assert.deepEqual(browser.errors, []);
});

test('the scorecard is worked from the keyboard: sort, pick, overlay, open', { skip }, async () => {
  await showScorecard();
  for (const box of await page.$$('#sc-rows-body input[data-pick]')) await box.uncheck();
  await page.focus('#sc-summary button[data-sort=rms_error]');
  await page.keyboard.press('Enter');
  assert.equal(await page.getAttribute('#sc-summary th[data-key=rms_error]', 'aria-sort'), 'ascending');
  await page.focus('#sc-rows-body input[data-pick="0"]');
  await page.keyboard.press('Space');
  // Tab moves from a row's pick box through its Open button to the next row's box.
  await page.keyboard.press('Tab');
  assert.equal(await page.evaluate(() => document.activeElement.dataset.open), '0');
  await page.keyboard.press('Tab');
  assert.equal(await page.evaluate(() => document.activeElement.dataset.pick), '1');
  await page.keyboard.press('Space');
  assert.equal(await page.isDisabled('#sc-overlay'), false);
  await page.focus('#sc-rows-body button[data-open="1"]');
  await page.keyboard.press('Enter');
  await page.waitForSelector('#view-sim:not([hidden])');
  await waitState(page, ['finished']);
  assert.equal(await page.evaluate(() => window.ddrive.run.metrics.rms_error), card.rows[1].rms_error);
});

test('the form\'s config runs as the one scenario of a suite', { skip }, async () => {
  await page.click('.view-tab[data-view=sim]');
  await page.click('#presets button[data-preset="point"]');
  const config = await page.evaluate(() => window.ddrive.form.read());
  await showScorecard();
  await page.check('#sc-source-form');
  assert.equal(await page.isHidden('#sc-scenarios'), true, 'no scenarios to pick');
  await pick('sc-variants', [VARIANTS[0]]);
  const started = page.waitForResponse((r) => r.url().endsWith('/api/v1/compare/jobs') && r.request().method() === 'POST');
  await page.click('#sc-run');
  assert.deepEqual(JSON.parse((await started).request().postData()).scenarios, [{ name: 'the form', config }]);
  await page.waitForFunction(() => document.querySelector('#sc-status').textContent === 'Done: 1 run.');
  assert.deepEqual(await page.$$eval('#sc-rows-body tr th', (ths) => ths.map((th) => th.textContent)), ['the form']);
  // The point is reached: the row says so.
  assert.equal(await page.textContent('#sc-rows-body td[data-key=stop_reason]'), 'reached');
  await page.check('#sc-source-standard');
});

test('a cancelled job stops and says how far it got', { skip }, async () => {
  await showScorecard();
  await pick('sc-scenarios', await page.$$eval('#sc-scenarios label', (ls) => ls.map((l) => l.textContent)));
  // The whole standard suite (hundreds of runs, seconds of work): cancelled long before its end.
  await pick('sc-variants', await page.$$eval('#sc-variants label', (ls) => ls.map((l) => l.textContent)));
  await page.fill('#sc-seeds', '1, 2, 3');
  await page.click('#sc-run');
  await page.waitForFunction(() => window.ddrive.scorecard.job?.state === 'running');
  const { id, total } = await page.evaluate(() => window.ddrive.scorecard.job);
  assert.ok(total > 100, `the whole suite: ${total} runs`);
  await page.click('#sc-cancel');
  await page.waitForFunction((n) => new RegExp(`^Cancelled after \\d+ of ${n} runs\\.$`).test(document.querySelector('#sc-status').textContent), total);
  assert.equal((await rest(server, 'GET', `/api/v1/compare/jobs/${id}`)).status, 404, 'forgotten');
  assert.equal(await page.isDisabled('#sc-run'), false);
});

test('the feasibility banner: the report\'s figure-8 under constraints is too fast, one click sets the auto time scaling', { skip }, async () => {
  await page.click('.view-tab[data-view=sim]');
  // The report's default config carries none of the options.
  const plain = await page.evaluate(() => { window.ddrive.form.load({}); return window.ddrive.form.read(); });
  assert.equal(plain.plant, undefined);
  assert.equal(plain.trajectory.time_scaling, undefined);
  assert.equal(plain.lqr.integral, undefined);
  assert.equal(plain.constraints.allocation, undefined);
  assert.equal(plain.path.follower, undefined);

  await page.click('#presets button[data-preset="figure8"]');
  // The banner's check runs 300 ms after the edit; without the constraints it hides the banner
  // at once, asking nothing.
  await page.waitForFunction(() => window.ddrive.feasibility.timer === 0);
  assert.equal(await page.isHidden('#feasibility'), true, 'no banner without the constraints');
  const asked = page.waitForResponse((r) => r.url().endsWith('/api/v1/feasibility'));
  await page.check('#f-constraints');
  const answer = await (await asked).json();
  await page.waitForSelector('#feasibility:not([hidden])');
  // Worked out: the figure-8 asks a wheel for about 43.6 rad/s; 255 counts are (255 - 100) / 13
  // = 11.9 rad/s: 3.7 times too fast.
  assert.ok(answer.peak_ratio > 3.5 && answer.peak_ratio < 3.8, String(answer.peak_ratio));
  assert.ok(Math.abs(answer.worst_limit - 155 / 13) < 1e-9);
  const text = await page.textContent('#feasibility-text');
  assert.equal(text, feasibilityText(answer, 'none'));
  assert.match(text, /^The robot cannot follow it: the (left|right) wheel needs 4\d\.\d rad\/s at t = \d+\.\d s; the motors do 11\.9: 3\.7× too fast\.$/);
  await screenshot(page, 'feasibility');
  assert.deepEqual(await axeViolations(page), [], 'the banner shown');

  // One click: the time scaling is auto, and the next check's simulate is within the limits.
  const simulated = page.waitForResponse((r) => r.url().includes('/api/v1/simulate'), { timeout: 10000 });
  await page.click('#feasibility-fix');
  assert.equal(await page.inputValue('#f-ts-mode'), 'auto');
  const response = await simulated;
  assert.equal(JSON.parse(response.request().postData()).trajectory.time_scaling.mode, 'auto');
  const { feasibility, metrics } = await response.json();
  assert.ok(feasibility.scaled_peak_ratio <= 1, String(feasibility.scaled_peak_ratio));
  assert.equal(metrics.saturated_fraction, 0, 'no wheel saturates');
  await page.waitForSelector('#feasibility[data-state=ok]');
  assert.match(await page.textContent('#feasibility-text'), /^With time scaling \(auto\) the robot can follow it: the wheels ask for at most \d+ % of their limit/);
  assert.equal(await page.isHidden('#feasibility-fix'), true);

  // The start's turn in place: off until checked, its empty numbers left to the server.
  assert.equal(await page.isHidden('#align-fields'), true);
  await page.check('#f-align');
  assert.equal(await page.isHidden('#align-fields'), false);
  await page.fill('#f-align-tol', '0.1');
  assert.deepEqual(await page.evaluate(() => window.ddrive.form.read().trajectory.align), { tolerance: 0.1 });
  await page.uncheck('#f-align');
  assert.equal(await page.evaluate(() => window.ddrive.form.read().trajectory.align), undefined);

  // The options and the realistic plant in the form, its JSON and the server's checks.
  await page.click('#plant-details summary');
  await page.check('#f-plant');
  await page.fill('#f-gain-l', '1');
  await page.fill('#f-gain-r', '0.95');
  await page.fill('#f-ticks', '1440');
  const refused = page.waitForResponse((r) => r.url().includes('/api/v1/simulate') && r.status() === 422, { timeout: 10000 });
  await page.fill('#f-motor-lag', '-1');
  assert.equal((await (await refused).json()).pointer, '/plant/motor_lag');
  await page.waitForSelector('.field-error[data-for="/plant/motor_lag"]');
  await page.fill('#f-motor-lag', '0.06');
  const read = await page.evaluate(() => window.ddrive.form.read());
  assert.deepEqual(read.plant, { motor_lag: 0.06, encoder_ticks: 1440, motor_gain: [1, 0.95], pose_source: 'odometry' });
  await browser.context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: server.url });
  await page.click('#curl-btn');
  await page.waitForFunction(() => document.querySelector('#curl-btn').textContent === 'Copied');
  const command = await page.evaluate(() => navigator.clipboard.readText());
  assert.match(command, /"time_scaling":\{[^}]*"mode":"auto"/);
  assert.match(command, /"plant":\{"motor_lag":0\.06,"encoder_ticks":1440,"motor_gain":\[1,0\.95\]/);
  assert.deepEqual(browser.errors, []);
});
