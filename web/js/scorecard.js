// The Scorecard view: a suite (the standard one, some of its scenarios, or the form's config
// as one scenario) x variants (the standard suite's controller options, and a JSON merge patch
// typed in) x seeds, run in the background (POST /api/v1/compare/jobs, polled for a progress
// bar, DELETE to cancel); the summary per variant sorted by the chosen figure with the best per
// column marked (the server's `best`), and the row of every run, each of which opens that run
// in the Simulation view (its config simulated again), two of them as A and B.

import { ApiError, placeProblems } from './api.js';
import { JobPoller } from './job-poller.js';
import { LatestClaim } from './claims.js';

const POLL_MS = 200;

// The figures of the summary table, in its order: how each is shown and which way is better.
// `digits` for toFixed, `percent` for a share shown in %.
// The figures come from the server's one table (GET /api/v1/scorecard/figures): each with its
// name, label, unit as shown, display scale, decimals and which way is better.
// The figures each run's row shows, of those the server's rows carry.
export const ROW_FIGURE_NAMES = ['rms_error', 'mean_error_after_2s', 'max_error', 'final_error', 'path_deviation_rms',
  'saturated_fraction', 'time_to_finish'];

export function figureTitle(figure) {
  return figure.unit ? `${figure.label} [${figure.unit}]` : figure.label;
}

// A figure's value as the tables show it: times its display scale, to its decimals.
export function formatFigure(figure, value) {
  if (value === null || value === undefined || !Number.isFinite(Number(value))) return '–';
  return (figure.display_scale * Number(value)).toFixed(figure.decimals);
}

// Seeds as typed ("1, 2 3"): whole numbers, or null when one is not.
export function parseSeeds(text) {
  const parts = String(text).split(/[\s,]+/).filter(Boolean);
  if (!parts.length) return null;
  const seeds = parts.map(Number);
  return seeds.every((s) => Number.isInteger(s) && s >= 0) ? seeds : null;
}

export const make = (tag, props = {}, children = []) => {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k in el && !k.startsWith('aria')) el[k] = v;
    else el.setAttribute(k, v);
  }
  el.append(...children);
  return el;
};

// The figure cells of one run's row (the server's row): each figure's value kept in data-value.
export function figureCells(figures, row) {
  return figures.map((f) => make('td', { className: 'num', dataset: { key: f.name, value: String(row[f.name]) } }, [formatFigure(f, row[f.name])]));
}

// A row's waypoints reached and stop reason cells.
export function endCells(row) {
  return [
    make('td', { className: 'num', dataset: { key: 'waypoints' } }, [row.waypoint_count ? `${row.waypoints_reached}/${row.waypoint_count}` : '–']),
    make('td', { dataset: { key: 'stop_reason' }, textContent: row.stop_reason }),
  ];
}

export class ScorecardView {
  // els: {source (the radios' fieldset), scenarios, variants, patchName, patch, patchError,
  //       seeds, seedsError, run, cancel, progress, progressText, status, error, summary,
  //       summaryBody, rows, rowsBody, overlay, results}
  // formConfig() gives the form's config; onOpen(config, body, label) shows a simulated run;
  // onOverlay(a, b) shows a and draws b over it (each {config, body, label}); claim(what) is
  // called at the click ('open' or 'overlay') and returns whether that request still holds
  // when its runs come back (by default: no other Open or Overlay of this view since);
  // onLoaded() once the standard suite or the figure table has come (the Tune panel reads them).
  constructor(api, els, { formConfig, onOpen, onOverlay, onError, claim, onLoaded }) {
    this.api = api;
    this.els = els;
    this.formConfig = formConfig;
    this.onOpen = onOpen;
    this.onOverlay = onOverlay;
    this.onError = onError;
    this.onLoaded = onLoaded || (() => {});
    const own = new LatestClaim();
    this.claim = claim || (() => own.claim());
    this.standard = null;  // the standard suite, once fetched
    this.figures = [];     // the server's figure table, once fetched
    this.suite = null;     // the suite of the job shown, as sent
    this.job = null;       // {id, state, done, total, result?}
    this.card = null;      // the job's result
    this.sort = { key: 'rms_error', descending: false };
    this.poller = new JobPoller(POLL_MS);
    this.selected = [];    // row indices picked for A and B, in the order picked
    els.source.addEventListener('change', () => this.syncSource());
    els.patch.addEventListener('input', () => this.checkPatch());
    els.seeds.addEventListener('input', () => this.clearFieldError(els.seeds, els.seedsError));
    els.run.addEventListener('click', () => this.start());
    els.cancel.addEventListener('click', () => this.cancel());
    els.overlay.addEventListener('click', () => this.overlaySelected());
    els.summary.querySelector('thead').addEventListener('click', (event) => {
      const button = event.target.closest('button[data-sort]');
      if (!button) return;
      const key = button.dataset.sort;
      const figure = this.figures.find((f) => f.name === key);
      const first = key === 'variant' ? false : !!figure?.higher_is_better;
      this.sort = this.sort.key === key ? { key, descending: !this.sort.descending } : { key, descending: first };
      this.renderSummary();
    });
    els.rowsBody.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-open]');
      if (button) this.openRow(Number(button.dataset.open));
    });
    els.rowsBody.addEventListener('change', (event) => {
      const box = event.target.closest('input[data-pick]');
      if (!box) return;
      const index = Number(box.dataset.pick);
      this.selected = this.selected.filter((i) => i !== index);
      if (box.checked) this.selected.push(index);
      // Two at most: a third pick drops the oldest.
      while (this.selected.length > 2) {
        const dropped = this.selected.shift();
        const other = els.rowsBody.querySelector(`input[data-pick="${dropped}"]`);
        if (other) other.checked = false;
      }
      this.syncOverlayButton();
    });
    this.renderResults();
  }

  setVisible(visible) {
    if (visible && !this.standard) this.loadStandard();
    if (visible && !this.figures.length) this.loadFigures();
  }

  async loadFigures() {
    try {
      this.figures = (await this.api.scorecardFigures()).figures;
    } catch (error) {
      this.onError(error);
      return;
    }
    this.buildHeads();
    this.renderResults();
    this.onLoaded();
  }

  rowFigures() {
    return ROW_FIGURE_NAMES.map((name) => this.figures.find((f) => f.name === name)).filter(Boolean);
  }

  async loadStandard() {
    const { els } = this;
    try {
      this.standard = await this.api.standardSuite();
    } catch (error) {
      els.scenarios.replaceChildren(make('p', { className: 'muted', textContent: 'the standard suite is unavailable' }));
      this.onError(error);
      return;
    }
    const box = (name, i, label, checked) => make('div', { className: 'check' }, [
      make('input', { type: 'checkbox', id: `sc-${name}-${i}`, checked, dataset: { index: String(i) } }),
      make('label', { htmlFor: `sc-${name}-${i}`, textContent: label }),
    ]);
    els.scenarios.replaceChildren(...this.standard.scenarios.map((s, i) => box('scenario', i, s.name, true)));
    els.variants.replaceChildren(...this.standard.variants.map((v, i) => {
      const row = box('variant', i, v.name, i === 0);
      row.title = JSON.stringify(v.patch ?? {});
      return row;
    }));
    els.seeds.value = (this.standard.seeds ?? [1]).join(', ');
    this.syncSource();
    this.onLoaded();
  }

  source() { return this.els.source.querySelector('input[type=radio]:checked')?.value || 'standard'; }

  syncSource() {
    this.els.scenarios.closest('fieldset').hidden = this.source() !== 'standard';
  }

  picked(box) { return [...box.querySelectorAll('input[type=checkbox]:checked')].map((el) => Number(el.dataset.index)); }

  // The typed patch: null when empty, an object, or undefined (and marked) when it is not one.
  checkPatch() {
    const { patch, patchError } = this.els;
    this.clearFieldError(patch, patchError);
    const text = patch.value.trim();
    if (!text) return null;
    let value;
    try {
      value = JSON.parse(text);
    } catch (error) {
      this.fieldError(patch, patchError, `not JSON: ${error.message}`);
      return undefined;
    }
    if (value === null || typeof value !== 'object' || Array.isArray(value)) {
      this.fieldError(patch, patchError, 'a JSON merge patch is an object, e.g. {"lqr": {"q": [2, 2, 1]}}');
      return undefined;
    }
    return value;
  }

  fieldError(el, box, message) {
    el.setAttribute('aria-invalid', 'true');
    box.textContent = message;
    box.hidden = false;
  }

  clearFieldError(el, box) {
    el.removeAttribute('aria-invalid');
    box.textContent = '';
    box.hidden = true;
  }

  // The suite the controls describe, or null (with the fields marked) when they do not make one.
  buildSuite() {
    const { els } = this;
    const patch = this.checkPatch();
    const seeds = this.seeds();
    if (patch === undefined || !seeds) return null;
    const variants = this.standard ? this.picked(els.variants).map((i) => structuredClone(this.standard.variants[i])) : [];
    if (patch) variants.push({ name: els.patchName.value.trim() || 'my patch', patch });
    if (!variants.length) {
      this.showError('Pick a variant, or type a patch.');
      return null;
    }
    const scenarios = this.scenarios((message) => this.showError(message));
    return scenarios && { scenarios, variants, seeds };
  }

  // The scenarios picked (the form's config, or those of the standard suite), or null after
  // saying why through `refuse(message)`.
  scenarios(refuse) {
    if (this.source() === 'form') return [{ name: 'the form', config: this.formConfig() }];
    if (!this.standard) { refuse('The standard suite has not loaded.'); return null; }
    const scenarios = this.picked(this.els.scenarios).map((i) => structuredClone(this.standard.scenarios[i]));
    if (!scenarios.length) { refuse('Pick a scenario.'); return null; }
    return scenarios;
  }

  // The seeds typed, or null with the field marked.
  seeds() {
    const { seeds, seedsError } = this.els;
    const parsed = parseSeeds(seeds.value);
    this.clearFieldError(seeds, seedsError);
    if (!parsed) this.fieldError(seeds, seedsError, 'whole numbers of 0 or more, e.g. 1, 2, 3');
    return parsed;
  }

  showError(message) {
    this.els.error.textContent = message;
    this.els.error.hidden = !message;
  }

  // The server's 422 placed next to the field its pointer names: the typed patch's variant,
  // the seeds, else the error line (with the pointer).
  showProblems(error, suite) {
    const { els } = this;
    const typed = suite.variants.length - 1;
    const hasTyped = suite.variants[typed] && els.patch.value.trim() !== '';
    this.showError(placeProblems(error, (pointer, text) => {
      if (hasTyped && (pointer === `/variants/${typed}` || pointer.startsWith(`/variants/${typed}/`))) {
        this.fieldError(els.patch, els.patchError, text);
      } else if (pointer.startsWith('/seeds')) {
        this.fieldError(els.seeds, els.seedsError, text);
      } else {
        return false;
      }
      return true;
    }));
  }

  async start() {
    const { els } = this;
    this.showError('');
    const suite = this.buildSuite();
    if (!suite) return;
    const ticket = this.poller.begin();
    els.run.disabled = true;
    let job;
    try {
      job = await this.api.startCompare(suite);
    } catch (error) {
      els.run.disabled = false;
      if (error instanceof ApiError && (error.status === 422 || error.status === 400 || error.status === 413)) this.showProblems(error, suite);
      else if (error instanceof ApiError) this.showError(`${error.status}: ${error.message}`);
      else this.onError(error);
      return;
    }
    this.suite = suite;
    this.card = null;
    this.selected = [];
    this.showJob(job);
    this.renderResults();
    els.cancel.disabled = false;
    try {
      job = await this.poller.follow(ticket, job, (j) => this.api.compareJob(j.id), (j) => this.showJob(j));
      if (!job) return;
      if (job.state === 'done') {
        this.card = job.result;
        this.renderResults();
      }
    } catch (error) {
      // A job cancelled (and so forgotten) while a poll was under way is not an error.
      if (this.poller.current(ticket) && !(error instanceof ApiError && error.status === 404)) this.showError(`${error.status ?? ''} ${error.message}`.trim());
    } finally {
      if (this.poller.current(ticket)) {
        els.run.disabled = false;
        els.cancel.disabled = true;
      }
    }
  }

  showJob(job) {
    const { progress, progressText, status } = this.els;
    this.job = job;
    const share = job.total > 0 ? job.done / job.total : 0;
    progress.max = 1;
    progress.value = share;
    progress.setAttribute('aria-valuetext', `${Math.round(100 * share)} %`);
    progressText.textContent = `${job.done} of ${job.total} runs, ${Math.round(100 * share)} %`;
    status.textContent = job.state === 'running' ? 'Running…' : job.state === 'done' ? `Done: ${job.total} ${job.total === 1 ? 'run' : 'runs'}.` : `Cancelled after ${job.done} of ${job.total} runs.`;
  }

  async cancel() {
    const job = this.job;
    if (!job || job.state !== 'running') return;
    this.els.cancel.disabled = true;
    await this.poller.cancel(job, (j) => this.api.cancelCompare(j.id), (text) => this.showError(text));
    this.showJob({ ...job, state: 'cancelled' });
    this.els.run.disabled = false;
  }

  // ---- tables
  buildHeads() {
    const tr = make('tr', {}, [
      make('th', { scope: 'col', dataset: { key: 'variant' } }, [make('button', { type: 'button', className: 'sort', textContent: 'variant', dataset: { sort: 'variant' } })]),
      make('th', { scope: 'col', className: 'num', textContent: 'rows' }),
      ...this.figures.map((f) => make('th', { scope: 'col', className: 'num', dataset: { key: f.name } }, [
        make('button', { type: 'button', className: 'sort', textContent: figureTitle(f), dataset: { sort: f.name }, title: f.higher_is_better ? 'higher is better' : 'lower is better' }),
      ])),
      make('th', { scope: 'col', className: 'num', textContent: 'finished' }),
    ]);
    this.els.summary.querySelector('thead').replaceChildren(tr);
    const col = (text, num = true) => make('th', { scope: 'col', className: num ? 'num' : '', textContent: text });
    this.els.rows.querySelector('thead').replaceChildren(make('tr', {}, [
      make('th', { scope: 'col' }, [make('span', { className: 'sr-only', textContent: 'Pick for A/B' })]),
      col('scenario', false), col('variant', false), col('seed'),
      ...this.rowFigures().map((f) => col(figureTitle(f))),
      col('waypoints'), col('stop', false),
      make('th', { scope: 'col' }, [make('span', { className: 'sr-only', textContent: 'Open' })]),
    ]));
  }

  renderResults() {
    const { results, overlay } = this.els;
    results.hidden = !this.card || !this.figures.length;
    overlay.disabled = true;
    if (results.hidden) return;
    this.renderSummary();
    this.renderRows();
  }

  // The summary in the order chosen: by a figure (a missing one last), by name, or as sent.
  sortedSummary() {
    const { key, descending } = this.sort;
    const list = [...this.card.summary];
    if (key === 'variant') {
      list.sort((a, b) => a.variant.localeCompare(b.variant));
    } else {
      const v = (s) => (Number.isFinite(s[key]) ? s[key] : null);
      list.sort((a, b) => {
        const x = v(a);
        const y = v(b);
        if (x === null || y === null) return (x === null) - (y === null);
        return descending ? y - x : x - y;
      });
    }
    if (key === 'variant' && descending) list.reverse();
    return list;
  }

  renderSummary() {
    const { summary, summaryBody } = this.els;
    const { key, descending } = this.sort;
    for (const th of summary.querySelectorAll('thead th[data-key]')) {
      if (th.dataset.key === key) th.setAttribute('aria-sort', descending ? 'descending' : 'ascending');
      else th.removeAttribute('aria-sort');
    }
    const best = this.card.best || {};
    summaryBody.replaceChildren(...this.sortedSummary().map((s) => make('tr', { dataset: { variant: s.variant } }, [
      make('th', { scope: 'row', textContent: s.variant }),
      make('td', { className: 'num', textContent: String(s.rows) }),
      ...this.figures.map((f) => {
        const isBest = best[f.name] === s.variant;
        const td = make('td', { className: `num${isBest ? ' best' : ''}`, dataset: { key: f.name, value: String(s[f.name]) } },
          [formatFigure(f, s[f.name])]);
        if (isBest) td.append(make('span', { className: 'sr-only', textContent: ' (best)' }));
        return td;
      }),
      make('td', { className: 'num', textContent: `${s.finished} of ${s.rows}` }),
    ])));
  }

  renderRows() {
    const { rowsBody } = this.els;
    rowsBody.replaceChildren(...this.card.rows.map((r, i) => {
      const name = `${r.scenario} × ${r.variant}, seed ${r.seed}`;
      return make('tr', { dataset: { index: String(i) } }, [
        make('td', {}, [make('input', { type: 'checkbox', dataset: { pick: String(i) }, 'aria-label': `Pick ${name} for A/B` })]),
        make('th', { scope: 'row', textContent: r.scenario }),
        make('td', { textContent: r.variant }),
        make('td', { className: 'num', textContent: String(r.seed) }),
        ...figureCells(this.rowFigures(), r),
        ...endCells(r),
        make('td', {}, [make('button', { type: 'button', textContent: 'Open', dataset: { open: String(i) }, 'aria-label': `Open ${name}` })]),
      ]);
    }));
    this.syncOverlayButton();
  }

  syncOverlayButton() {
    this.els.overlay.disabled = this.selected.length !== 2;
  }

  // Row i of the scorecard as a run: its config as the server made it (the scenario's, the
  // variant's patch merged in, the seed set) simulated again.
  async simulateRow(i) {
    const row = this.card.rows[i];
    const { config } = await this.api.scorecardRunConfig({
      suite: this.suite, scenario: row.scenario, variant: row.variant, seed: row.seed,
    });
    const body = await this.api.simulate(config);
    return { config, body, label: `${row.scenario} × ${row.variant}, seed ${row.seed}` };
  }

  async openRow(i) {
    const holds = this.claim('open');
    try {
      const { config, body, label } = await this.simulateRow(i);
      if (holds()) this.onOpen(config, body, label);
    } catch (error) { if (holds()) this.onError(error); }
  }

  async overlaySelected() {
    if (this.selected.length !== 2) return;
    const button = this.els.overlay;
    button.disabled = true;
    const holds = this.claim('overlay');
    try {
      const [a, b] = await Promise.all(this.selected.map((i) => this.simulateRow(i)));
      if (holds()) this.onOverlay(a, b);
    } catch (error) {
      if (holds()) this.onError(error);
    } finally {
      this.syncOverlayButton();
    }
  }
}
