// The Scorecard view's Tune panel in Debian's chromium against the real ddrive-server: a small
// tune (1 scenario x 1 seed, 20 evaluations) started from the panel, its progress and its
// convergence plot drawn from every poll, its rows and validation equal to the job's JSON, the
// server's default parameters learned for the base, the best patch applied to the form (merged
// by the server, a variant's motor slope over the form's per-wheel ones); a long tune watched
// as it grows and cancelled; bad ranges and a budget of 0 refused by the server and shown
// beside their fields.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { dashboardFixture, checkOnly, rest, axeViolations, screenshot } from './harness.mjs';
import { ROW_FIGURE_NAMES, formatFigure } from '../../web/js/scorecard.js';

let server;
let browser;
let page;
const { skip } = dashboardFixture({}, (f) => ({ server, browser, page } = f));

// The figure-8 on the lab robot (a realistic plant: the seed sets its noise), tuned from the
// combined options (time scaling auto and LQI among them), so the server's default parameters
// add the integral weights and the time-scaling margin to the diagonals of Q and R.
const SCENARIO = 'figure-8, lab robot';
const BASE = 'all: auto, align, turn first, LQI, crosstrack';

async function showScorecard() {
  await page.click('.view-tab[data-view=scorecard]');
  await page.waitForSelector('#view-scorecard:not([hidden]) #sc-scenarios input[type=checkbox]');
  await page.waitForSelector('#tune-objective-body tr[data-figure]');
}

function pickOnly(box, names) { return checkOnly(page, box, names); }

async function setUp({ evaluations, seconds = '60' }) {
  await showScorecard();
  await page.check('#sc-source-standard');
  await pickOnly('sc-scenarios', [SCENARIO]);
  await page.fill('#sc-seeds', '1');
  await page.selectOption('#tune-base', { label: BASE });
  await page.fill('#tune-evaluations', evaluations);
  await page.fill('#tune-seconds', seconds);
  await page.fill('#tune-seed', '1');
}

const tuneJobsUrl = (r) => r.url().endsWith('/api/v1/tune/jobs');
const tuneJobUrl = (r) => /\/api\/v1\/tune\/jobs\/[0-9a-f]{16}(\?|$)/.test(r.url());

test('a small tune runs from the panel: progress and convergence drawn live, its rows and validation, its best applied to the form', { skip }, async () => {
  await setUp({ evaluations: '20' });
  assert.deepEqual(await axeViolations(page), [], 'the view with the Tune panel');
  // Before a run the table shows the documented default parameters, left to the server.
  assert.equal(await page.isChecked('#tune-defaults'), true);
  assert.equal(await page.$$eval('#tune-params-body tr[data-index]', (trs) => trs.length), 4);

  // Every poll's answer, and what the page shows right after it: the page draws each answer's
  // new trace entries, so the plot's points are the trace so far at every poll.
  const answers = [];  // each poll's {since, entries}, read as it comes (in order)
  const onPoll = (response) => {
    if (!tuneJobUrl(response) || response.request().method() !== 'GET') return;
    const since = Number(new URL(response.url()).searchParams.get('since') || 0);
    answers.push(response.json().then((job) => ({ since, entries: job.trace.length })));
  };
  page.on('response', onPoll);
  const started = page.waitForResponse((r) => tuneJobsUrl(r) && r.request().method() === 'POST');
  await page.click('#tune-run');
  const sent = JSON.parse((await started).request().postData());
  assert.deepEqual(sent.suite.scenarios.map((s) => s.name), [SCENARIO]);
  assert.deepEqual(sent.suite.seeds, [1]);
  assert.equal(sent.parameters, undefined, 'the defaults are the server\'s');
  assert.deepEqual(sent.budget, { evaluations: 20, seconds: 60 });
  assert.equal(sent.seed, 1);
  assert.deepEqual(sent.objective, {
    figures: { mean_error_after_2s: 1, path_deviation_rms: 1 },
    constraints: { saturated_fraction: { max: 0.02 }, smoothness: { max_ratio: 1.5 }, time_to_finish: { max_ratio: 1.5 } },
  });
  const standard = (await rest(server, 'GET', '/api/v1/suites/standard')).json;
  assert.deepEqual(sent.base, standard.variants.find((v) => v.name === BASE).patch);

  // While it runs, the plot's points follow the trace (sampled at the page's own pace).
  const seen = [];
  while (!(await page.isVisible('#tune-results'))) {
    seen.push(await page.evaluate(() => ({
      points: window.ddrive.tune.plot.length, trace: window.ddrive.tune.trace.length,
      progress: document.querySelector('#tune-progress').value, state: window.ddrive.tune.job?.state,
    })));
    await page.waitForTimeout(50);
  }
  page.off('response', onPoll);
  for (const s of seen) assert.equal(s.points, s.trace, 'each entry drawn once, as it comes');
  for (let i = 1; i < seen.length; i++) {
    assert.ok(seen[i].points >= seen[i - 1].points, 'the plot only grows');
    assert.ok(seen[i].progress >= seen[i - 1].progress, 'the progress only grows');
  }
  // Each poll asks only for the entries after those it has: the sum of their entries is the trace.
  const polls = await Promise.all(answers);
  assert.ok(polls.length >= 1);
  let have = 0;
  for (const p of polls) {
    assert.equal(p.since, have, 'a poll asks for what it has not');
    have += p.entries;
  }
  assert.equal(have, 20);

  const id = await page.evaluate(() => window.ddrive.tune.job.id);
  const job = (await rest(server, 'GET', `/api/v1/tune/jobs/${id}`)).json;
  assert.equal(job.state, 'done');
  const result = job.result;
  assert.equal(result.evaluations, 20);
  assert.equal(await page.evaluate(() => document.querySelector('#tune-progress').value), 1);
  assert.equal(await page.textContent('#tune-progress-text'), '20 of 20 evaluations, 100 %');
  assert.match(await page.textContent('#tune-status'), /^Done: 20 evaluations in \d+\.\d s \(stopped: the budget's evaluations\)\.$/);
  // The plot holds the whole trace: the best so far and each evaluation's score, as the server has them.
  const plotted = await page.evaluate(() => window.ddrive.tune.plot.data);
  assert.deepEqual(plotted[0], result.trace.map((e) => e.evaluation));
  assert.deepEqual(plotted[1], result.trace.map((e) => e.best));
  assert.deepEqual(plotted[2], result.trace.map((e) => e.score));
  // The best so far never rises (the search keeps it).
  for (let i = 1; i < plotted[1].length; i++) assert.ok(plotted[1][i] <= plotted[1][i - 1]);
  const last = result.trace[19];
  assert.equal(await page.textContent('#tune-plot-text'),
    `Evaluation 20 (${last.stage}): score ${last.score.toPrecision(4)}${last.feasible ? '' : ', infeasible'}; the best so far ${last.best.toPrecision(4)}.`);

  // The server's defaults for this base: the table now shows them, integral and margin included.
  assert.deepEqual(result.parameters.map((p) => p.pointer), [
    ['/lqr/q/0', '/lqr/q/1'], ['/lqr/q/2'], ['/lqr/r/0'], ['/lqr/r/1'], ['/lqr/integral/q/0', '/lqr/integral/q/1'], ['/trajectory/time_scaling/margin']]);
  const table = await page.$$eval('#tune-params-body tr[data-index]', (trs) => trs.map((tr) => ['pointer', 'lo', 'hi', 'scale'].map((p) => tr.querySelector(`[data-part=${p}]`).value)));
  assert.deepEqual(table, result.parameters.map((p) => [p.pointer.join(', '), String(p.range[0]), String(p.range[1]), p.scale]));

  // Tuned against the base: the objective on the search's seeds and on the validation seeds
  // (2 and 3: the two after the largest search seed), as the job has them.
  assert.deepEqual(result.validation.seeds, [2, 3]);
  const objective = (set) => page.$eval(`#tune-summary-body tr[data-set=${set}] td[data-key=objective]`, (td) => td.dataset.value);
  assert.equal(await objective('search-base'), String(result.base.objective));
  assert.equal(await objective('search-best'), String(result.best.objective));
  assert.equal(await objective('validation-base'), String(result.validation.base.objective));
  assert.equal(await objective('validation-best'), String(result.validation.best.objective));
  // The search keeps the best it saw; the base is evaluation 0 of it, so the best is no worse.
  assert.ok(result.best.score <= result.base.score);

  // The rows: each run of the base, then the tuned one, their figures the server's.
  const figures = (await rest(server, 'GET', '/api/v1/scorecard/figures')).json.figures;
  const rowFigures = ROW_FIGURE_NAMES.map((name) => figures.find((f) => f.name === name));
  assert.equal(await page.$$eval('#tune-rows-body tr', (trs) => trs.length), 2 * result.base.rows.length);
  for (const [variant, scored] of [['base', result.base], ['tuned', result.best]]) {
    const row = scored.rows[0];
    const shown = await page.$$eval(`#tune-rows-body tr[data-variant=${variant}][data-index="0"] td[data-key]`,
      (tds) => Object.fromEntries(tds.map((td) => [td.dataset.key, { value: td.dataset.value, text: td.textContent }])));
    for (const f of rowFigures) {
      assert.equal(shown[f.name].value, String(row[f.name]), `${variant} ${f.name}`);
      assert.equal(shown[f.name].text, formatFigure(f, row[f.name]));
    }
  }
  await page.$eval('#tune-title', (el) => el.scrollIntoView());
  await screenshot(page, 'tune');
  await page.$eval('#tune-results', (el) => el.scrollIntoView());
  await screenshot(page, 'tune-results');
  assert.deepEqual(await axeViolations(page), [], 'the view with a tune\'s results');

  // Apply to form: the server merges the tuned variant (the base with the best patch) into the
  // form's config, and the form loads its answer.
  const patch = result.best.variant_patch;
  const typed = await page.evaluate(() => window.ddrive.form.read());
  const merging = page.waitForResponse((r) => r.url().endsWith('/api/v1/config/merge'));
  await page.click('#tune-apply');
  const merged = await merging;
  assert.equal(merged.status(), 200, await merged.text());
  assert.deepEqual(JSON.parse(merged.request().postData()), { config: typed, patch });
  const { config } = await merged.json();
  await page.waitForSelector('#view-sim:not([hidden])');
  assert.deepEqual(config.lqr.q, patch.lqr.q);
  assert.equal(config.constraints.allocation, patch.constraints.allocation);
  const q = result.best.patch.lqr.q;
  const r = result.best.patch.lqr.r;
  assert.deepEqual(await Promise.all(['#f-qx', '#f-qy', '#f-qt', '#f-rv', '#f-rw'].map((s) => page.inputValue(s))), [...q, ...r].map(String));
  const read = await page.evaluate(() => window.ddrive.form.read());
  assert.deepEqual(read.lqr.q, q);
  assert.deepEqual(read.lqr.r, r);
  assert.deepEqual(read.lqr.integral.q, patch.lqr.integral.q);
  assert.equal(read.trajectory.time_scaling.margin, patch.trajectory.time_scaling.margin);
  assert.equal(read.trajectory.time_scaling.mode, 'auto');
  // The tied weights took one value.
  assert.equal(q[0], q[1]);
  // What the variant does not set is the form's as it was.
  for (const key of Object.keys(typed).filter((k) => !(k in patch))) assert.deepEqual(read[key], typed[key], key);
  assert.deepEqual(read.trajectory.x, typed.trajectory.x);
  assert.deepEqual(read.path.waypoints, typed.path.waypoints);
  assert.equal(await page.isHidden('#tune-error'), true);
  assert.deepEqual(browser.errors, []);
});

// The merge is the scorecard's: a variant's motor slope replaces the per-wheel slopes of the
// form's config, which would otherwise win over it (a merge patch alone keeps them); the rest
// of the form's config stays as it was. A form the server refuses is named in the panel and
// left as it is.
test('Apply to form: the server\'s merge, a variant\'s motor slope over the form\'s per-wheel ones, a refusal shown in the panel', { skip }, async () => {
  await setUp({ evaluations: '5' });
  await page.fill('#sc-patch', '{"constraints": {"motor": {"slope": 11}}}');
  await page.selectOption('#tune-base', 'typed');
  // The form: a hand calibration's per-wheel slopes and the left wheel's deadband, a path.
  const own = {
    mode: 'path', duration: 7, path: { waypoints: [[0, 0], [1, 0], [1, 1]], speed: 0.25 },
    constraints: { enabled: true, motor: { left: { slope: 14, deadband: 90 }, right: { slope: 12 } } },
  };
  await page.evaluate((config) => window.ddrive.form.load(config), own);
  const typed = await page.evaluate(() => window.ddrive.form.read());
  assert.deepEqual(typed.constraints.motor, own.constraints.motor, 'the form keeps a motor block it does not show');
  await page.click('#tune-run');
  await page.waitForSelector('#tune-results:not([hidden])', { timeout: 60000 });
  const id = await page.evaluate(() => window.ddrive.tune.job.id);
  const { result } = (await rest(server, 'GET', `/api/v1/tune/jobs/${id}`)).json;
  const patch = result.best.variant_patch;
  assert.deepEqual(patch.constraints, { motor: { slope: 11 } });

  const merging = page.waitForResponse((r) => r.url().endsWith('/api/v1/config/merge'));
  await page.click('#tune-apply');
  assert.equal((await merging).status(), 200);
  await page.waitForSelector('#view-sim:not([hidden])');
  const read = await page.evaluate(() => window.ddrive.form.read());
  // Slope 11 on every wheel: the per-wheel slopes gone, the left deadband (no slope) kept.
  assert.deepEqual(read.constraints, { enabled: true, motor: { slope: 11, left: { deadband: 90 }, right: {} } });
  assert.deepEqual(read.lqr.q, patch.lqr.q);
  assert.deepEqual(read.lqr.r, patch.lqr.r);
  assert.equal(read.mode, 'path');
  assert.equal(read.duration, 7);
  assert.deepEqual(read.path.waypoints, own.path.waypoints);
  assert.equal(read.path.speed, 0.25);
  // A config the server runs as it is.
  const run = await rest(server, 'POST', '/api/v1/simulate?frames=false', read);
  assert.equal(run.status, 200, run.text);

  // A form the server refuses (a step of 5 s): named in the panel, the form left as it is.
  await page.evaluate((config) => window.ddrive.form.load(config), { ...own, dt: 5 });
  const bad = await page.evaluate(() => window.ddrive.form.read());
  await page.click('.view-tab[data-view=scorecard]');
  const refusing = page.waitForResponse((r) => r.url().endsWith('/api/v1/config/merge'));
  await page.click('#tune-apply');
  const refused = await refusing;
  assert.equal(refused.status(), 422);
  assert.equal((await refused.json()).pointer, '/config/dt');
  await page.waitForSelector('#tune-error:not([hidden])');
  assert.match(await page.textContent('#tune-error'), /^Apply to form: 422: \/config\/dt: /);
  assert.ok(await page.isVisible('#view-scorecard'), 'the view stays');
  assert.deepEqual(await page.evaluate(() => window.ddrive.form.read()), bad);
  assert.equal(await page.isEnabled('#tune-apply'), true);
  await page.fill('#sc-patch', '');
  await page.evaluate(() => window.ddrive.form.load({}));
  assert.deepEqual(browser.errors, []);
});

test('a long tune is drawn as it runs, and cancelled', { skip }, async () => {
  await setUp({ evaluations: '5000', seconds: '900' });
  // On perturbed plants too, validated on seeds of its own.
  await page.check('#tune-robust');
  await page.fill('#tune-motor-gain', '0.15');
  await page.fill('#tune-latency-steps', '2');
  await page.fill('#tune-validation', '7, 8');
  const started = page.waitForResponse((r) => tuneJobsUrl(r) && r.request().method() === 'POST');
  await page.click('#tune-run');
  const sent = JSON.parse((await started).request().postData());
  assert.deepEqual(sent.robust, { motor_gain: 0.15, latency_steps: 2 });
  assert.deepEqual(sent.validation_seeds, [7, 8]);
  assert.deepEqual(sent.budget, { evaluations: 5000, seconds: 900 });
  const { id } = await (await started).json();
  assert.equal(await page.isEnabled('#tune-cancel'), true);
  // Drawn live: at three polls with new entries (an evaluation of one short scenario takes a few
  // ms, so the 20 of the small tune may all come in one poll), the progress bar is the share
  // of the budget done and the plot holds every entry so far, more at each.
  const samples = [];
  let points = 0;
  while (samples.length < 3) {
    await page.waitForFunction((n) => window.ddrive.tune.plot.length > n, points, { timeout: 30000 });
    samples.push(await page.evaluate(() => ({
      points: window.ddrive.tune.plot.length, trace: window.ddrive.tune.trace.length, done: window.ddrive.tune.job.done,
      state: window.ddrive.tune.job.state, progress: document.querySelector('#tune-progress').value,
      text: document.querySelector('#tune-progress-text').textContent,
    })));
    points = samples[samples.length - 1].points;
  }
  for (const s of samples) {
    assert.equal(s.state, 'running');
    assert.equal(s.points, s.trace);
    assert.equal(s.trace, s.done, 'every evaluation the job reports is drawn');
    assert.equal(s.progress, s.done / 5000);
    assert.equal(s.text, `${s.done} of 5000 evaluations, ${Math.round((100 * s.done) / 5000)} %`);
  }
  assert.ok(samples[2].points > samples[1].points && samples[1].points > samples[0].points);
  assert.equal(await page.isHidden('#tune-results'), true);
  const deleted = page.waitForResponse((r) => tuneJobUrl(r) && r.request().method() === 'DELETE');
  await page.click('#tune-cancel');
  assert.equal((await deleted).status(), 204);
  assert.match(await page.textContent('#tune-status'), /^Cancelled after \d+ of 5000 evaluations\.$/);
  assert.equal(await page.isDisabled('#tune-cancel'), true);
  assert.equal(await page.isEnabled('#tune-run'), true);
  assert.equal((await rest(server, 'GET', `/api/v1/tune/jobs/${id}`)).status, 404, 'cancelled and forgotten');
  assert.equal(await page.isHidden('#tune-results'), true);
  await page.uncheck('#tune-robust');
  await page.fill('#tune-validation', '');
  assert.deepEqual(browser.errors, []);
});

test('what the server refuses is shown beside its field, with its pointer: bad ranges, a budget of 0, a pointer to no number, an objective with no figure', { skip }, async () => {
  await setUp({ evaluations: '5' });
  await page.uncheck('#tune-defaults');
  assert.equal(await page.isEnabled('#tune-p0-lo'), true);
  // A log scale over a range that reaches 0.
  await page.fill('#tune-p0-lo', '0');
  const refused = page.waitForResponse((r) => tuneJobsUrl(r) && r.status() === 422);
  await page.click('#tune-run');
  const problem = await (await refused).json();
  assert.equal(problem.pointer, '/parameters/0/range/0');
  await page.waitForSelector('#tune-p0-error:not([hidden])');
  assert.match(await page.textContent('#tune-p0-error'), /^\/parameters\/0\/range\/0: /);
  assert.equal(await page.getAttribute('#tune-p0-lo', 'aria-invalid'), 'true');
  assert.equal(await page.getAttribute('#tune-p0-hi', 'aria-invalid'), null);
  assert.equal(await page.isHidden('#tune-error'), true, 'nothing left without its field');
  await page.$eval('#tune-title', (el) => el.scrollIntoView());
  await screenshot(page, 'tune-error');
  assert.deepEqual(await axeViolations(page), [], 'the panel with an error shown');
  // An inverted range on the second parameter, named by the server in that row.
  await page.fill('#tune-p0-lo', '0.1');
  assert.equal(await page.isHidden('#tune-p0-error'), true, 'editing the field clears its error');
  await page.fill('#tune-p1-lo', '50');
  await page.fill('#tune-p1-hi', '5');
  const inverted = page.waitForResponse((r) => tuneJobsUrl(r) && r.status() === 422);
  await page.click('#tune-run');
  const second = await (await inverted).json();
  assert.match(second.pointer, /^\/parameters\/1\/range/);
  await page.waitForSelector('#tune-p1-error:not([hidden])');
  // A budget of 0 evaluations, beside its field.
  await page.fill('#tune-p1-lo', '0.1');
  await page.fill('#tune-p1-hi', '100');
  await page.fill('#tune-evaluations', '0');
  const budget = page.waitForResponse((r) => tuneJobsUrl(r) && r.status() === 422);
  await page.click('#tune-run');
  assert.equal((await (await budget).json()).pointer, '/budget/evaluations');
  await page.waitForSelector('#tune-evaluations-error:not([hidden])');
  assert.match(await page.textContent('#tune-evaluations-error'), /^\/budget\/evaluations: /);
  // A parameter added whose pointer names no number of the config, beside its pointer; removed.
  await page.fill('#tune-evaluations', '5');
  const before = await page.$$eval('#tune-params-body tr[data-index]', (trs) => trs.length);
  await page.click('#tune-add-param');
  const added = before;  // its index
  assert.equal(await page.evaluate(() => document.activeElement.id), `tune-p${added}-pointer`, 'the new row\'s pointer has the focus');
  await page.keyboard.type('/lqr/no_such');
  await page.fill(`#tune-p${added}-lo`, '1');
  await page.fill(`#tune-p${added}-hi`, '2');
  const unknown = page.waitForResponse((r) => tuneJobsUrl(r) && r.status() === 422);
  await page.click('#tune-run');
  assert.match((await (await unknown).json()).pointer, new RegExp(`^/parameters/${added}/pointer`));
  await page.waitForSelector(`#tune-p${added}-error:not([hidden])`);
  assert.match(await page.textContent(`#tune-p${added}-error`), /names no number/);
  assert.equal(await page.getAttribute(`#tune-p${added}-pointer`, 'aria-invalid'), 'true');
  await page.click(`#tune-params-body button[data-remove="${added}"]`);
  assert.equal(await page.$$eval('#tune-params-body tr[data-index]', (trs) => trs.length), before);

  // An objective with no figure: named under the objective's table.
  await page.fill('#tune-o-mean_error_after_2s-weight', '');
  await page.fill('#tune-o-path_deviation_rms-weight', '');
  const empty = page.waitForResponse((r) => tuneJobsUrl(r) && r.status() === 422);
  await page.click('#tune-run');
  assert.match((await (await empty).json()).pointer, /^\/objective\/figures/);
  await page.waitForSelector('#tune-objective-error:not([hidden])');
  assert.match(await page.textContent('#tune-objective-error'), /^\/objective\/figures/);
  await page.check('#tune-defaults');
  assert.deepEqual(browser.errors, []);
});
