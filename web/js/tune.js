// The Scorecard view's Tune panel: a tune document (api/openapi.yaml, Tune) built from the
// scenarios and seeds picked above, a base variant, the parameters with their ranges and
// scales, the objective's figures and weights with its constraints, the budget, the seed, the
// validation seeds and the robust option; the job (POST /api/v1/tune/jobs) polled for its
// progress and its new trace entries (?since=), drawn as the best score against the
// evaluation; at the end the tuned rows against the base's, the validation on seeds the
// search never saw, and the best patch applied to the form. The server's 422 is shown beside
// the field its pointer names.

import { ApiError, placeProblems } from './api.js';
import { JobPoller } from './job-poller.js';
import { make, figureCells, endCells, figureTitle, formatFigure, ROW_FIGURE_NAMES } from './scorecard.js';

const POLL_MS = 200;

// The tuner's documented default parameters (api/openapi.yaml, tune_job_create): the server
// also adds lqr.integral.q when the base integrates and the time-scaling margin when it scales
// time. Shown until a run with the defaults tells the exact list for a base.
export const DOCUMENTED_PARAMETERS = [
  { pointer: ['/lqr/q/0', '/lqr/q/1'], range: [0.1, 100], scale: 'log' },
  { pointer: '/lqr/q/2', range: [0.1, 100], scale: 'log' },
  { pointer: '/lqr/r/0', range: [0.1, 10], scale: 'log' },
  { pointer: '/lqr/r/1', range: [0.1, 10], scale: 'log' },
];
// The documented default objective: figure -> weight, and figure -> bound.
export const DOCUMENTED_OBJECTIVE = {
  figures: { mean_error_after_2s: 1, path_deviation_rms: 1 },
  constraints: { saturated_fraction: { max: 0.02 }, smoothness: { max_ratio: 1.5 }, time_to_finish: { max_ratio: 1.5 } },
};
export const DOCUMENTED_BUDGET = { evaluations: 300, seconds: 120 };
export const DOCUMENTED_ROBUST = { motor_gain: 0.1, latency_steps: 1 };

// A parameter of the document as the table's row shows it: tied pointers comma-separated.
export function parameterRow(p) {
  const pointers = Array.isArray(p.pointer) ? p.pointer : [p.pointer];
  return { pointer: pointers.join(', '), lo: String(p.range[0]), hi: String(p.range[1]), scale: p.scale || 'linear' };
}

// A number typed, or null for an empty field (sent as null, so the server names it).
function typed(text) {
  const s = String(text).trim();
  return s === '' ? null : Number(s);
}

// A table row as a document parameter: one pointer, or several tied ("a, b" or "a b").
export function readParameter(row) {
  const pointers = String(row.pointer).split(/[\s,]+/).filter(Boolean);
  return {
    pointer: pointers.length === 1 ? pointers[0] : pointers,
    range: [typed(row.lo), typed(row.hi)],
    scale: row.scale,
  };
}

// The tune document. `parameters` null leaves the choice to the server (its defaults for the
// base); `validationSeeds` null or empty, its default (the two after the largest search seed);
// `robust` null, none.
export function tuneDocument({ scenarios, seeds, base, parameters, objective, budget, seed, validationSeeds, robust }) {
  const doc = { suite: { scenarios, seeds }, base };
  if (parameters) doc.parameters = parameters;
  doc.objective = objective;
  doc.budget = budget;
  doc.seed = seed;
  if (validationSeeds && validationSeeds.length) doc.validation_seeds = validationSeeds;
  if (robust) doc.robust = robust;
  return doc;
}

// Where a pointer into the tune document is shown: {field, index?, part?, figure?}, or null
// for one no field of the panel holds. `field` is one of parameter, parameters, weight,
// bound, objective, evaluations, seconds, seed, validation, motor_gain, latency_steps, seeds,
// scenarios, base.
export function problemTarget(pointer) {
  const tokens = String(pointer).split('/').slice(1).map((t) => t.replace(/~1/g, '/').replace(/~0/g, '~'));
  const [head, a, b, c] = tokens;
  switch (head) {
    case 'parameters':
      if (a === undefined || !/^\d+$/.test(a)) return { field: 'parameters' };
      if (b === 'range') return { field: 'parameter', index: Number(a), part: c === '1' ? 'hi' : 'lo' };
      return { field: 'parameter', index: Number(a), part: b === 'scale' ? 'scale' : 'pointer' };
    case 'objective':
      if (a === 'figures' && b !== undefined) return { field: 'weight', figure: b };
      if (a === 'constraints' && b !== undefined) return { field: 'bound', figure: b };
      return { field: 'objective' };
    case 'budget':
      return a === 'seconds' ? { field: 'seconds' } : { field: 'evaluations' };
    case 'seed': return { field: 'seed' };
    case 'validation_seeds': return { field: 'validation' };
    case 'robust': return a === 'latency_steps' ? { field: 'latency_steps' } : { field: 'motor_gain' };
    case 'suite':
      if (a === 'seeds') return { field: 'seeds' };
      if (a === 'scenarios') return { field: 'scenarios' };
      return null;
    case 'base': return { field: 'base' };
    default: return null;
  }
}

// Seeds typed ("3, 4"): whole numbers of 0 or more, [] for none, or null when one is not.
export function parseSeedList(text) {
  const parts = String(text).split(/[\s,]+/).filter(Boolean);
  const seeds = parts.map(Number);
  return seeds.every((s) => Number.isInteger(s) && s >= 0) ? seeds : null;
}

// The row under a table's row that holds its fields' errors, hidden while there is none.
function errorRow(id, columns) {
  return make('tr', { className: 'tune-error-row', hidden: true }, [
    make('td', { colSpan: columns }, [make('p', { id, className: 'field-error', hidden: true })]),
  ]);
}

const STOPPED = {
  evaluations: 'the budget\'s evaluations', seconds: 'the budget\'s seconds', converged: 'converged', cancelled: 'cancelled',
};

export class TuneView {
  // els: {base, defaults, paramsBody, addParam, paramsError, paramsHint, objectiveBody,
  //       objectiveError, evaluations, seconds, seed, validation, robust, motorGain,
  //       latencySteps, run, cancel, progress, progressText, status, error, plotText,
  //       results, summary, summaryBody, rowsHead, rowsBody, patch, apply, robot, robotText,
  //       robotClear}, and per field its error box
  //       (`${name}Error`) for evaluations, seconds, seed, validation, motorGain, latencySteps, base.
  // scorecard: the ScorecardView (its scenarios, seeds, standard suite, figure table, patch);
  // plot: a ConvergencePlot; onApply(variantPatch) merges the tuned variant into the form (a
  // promise; its ApiError is shown in the panel).
  constructor(api, els, { scorecard, plot, onApply, onError }) {
    this.api = api;
    this.els = els;
    this.scorecard = scorecard;
    this.plot = plot;
    this.onApply = onApply;
    this.onError = onError;
    this.job = null;      // {id, state, done, total, best}
    this.trace = [];      // every trace entry so far
    this.result = null;   // the job's result, once done
    this.learned = new Map();  // base and scenarios -> the server's default parameters
    this.poller = new JobPoller(POLL_MS);
    this.rows = DOCUMENTED_PARAMETERS.map(parameterRow);
    this.objectiveBuilt = false;
    this.robot = null;    // the robot tuned for (its identified plant in the base), or null
    els.robotClear.addEventListener('click', () => { this.setRobot(null); els.base.focus(); });
    // Checked again: the defaults come back in place of the rows edited.
    els.defaults.addEventListener('change', () => {
      this.clearProblems();
      if (els.defaults.checked) this.showDefaults(); else this.renderParameters();
    });
    els.base.addEventListener('change', () => { this.clearProblems(); this.showDefaults(); });
    // The server's defaults depend on the scenarios too (the integral weights and the margin
    // only when every scenario with the base has them); the scenario boxes are in this fieldset.
    scorecard.els.source.addEventListener('change', () => this.showDefaults());
    els.addParam.addEventListener('click', () => {
      this.readRows();
      this.rows.push({ pointer: '', lo: '', hi: '', scale: 'log' });
      this.renderParameters();
      [...els.paramsBody.querySelectorAll('input[data-part=pointer]')].pop()?.focus();
    });
    els.paramsBody.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-remove]');
      if (!button) return;
      this.readRows();
      this.rows.splice(Number(button.dataset.remove), 1);
      this.renderParameters();
    });
    els.paramsBody.addEventListener('input', (event) => this.clearField(event.target));
    els.objectiveBody.addEventListener('input', (event) => this.clearField(event.target));
    for (const name of ['evaluations', 'seconds', 'seed', 'validation', 'motorGain', 'latencySteps']) {
      els[name].addEventListener('input', () => this.clearField(els[name]));
    }
    els.robust.addEventListener('change', () => this.syncRobust());
    els.run.addEventListener('click', () => this.start());
    els.cancel.addEventListener('click', () => this.cancel());
    els.apply.addEventListener('click', () => this.apply());
    this.syncRobust();
    this.renderParameters();
  }

  // The standard suite or the figure table came: the base's choices, the objective's rows.
  loaded() {
    const { base } = this.els;
    const standard = this.scorecard.standard;
    if (standard && base.options.length <= 1) {
      const typedOption = base.querySelector('option[value=typed]');
      base.replaceChildren(...standard.variants.map((v, i) => make('option', { value: String(i), textContent: v.name })));
      if (typedOption) base.append(typedOption);
      this.showDefaults();
    }
    if (this.scorecard.figures.length && !this.objectiveBuilt) {
      this.objectiveBuilt = true;
      this.renderObjective();
    }
  }

  // Tunes for a robot: the base gets {"plant": {"robot": id}}, so every scenario runs on the
  // robot's identified plant (the server puts it in place of the scenario's plant block); null
  // tunes on the scenarios' own plants again.
  setRobot(id) {
    const { robot, robotText } = this.els;
    this.robot = id === null || id === undefined ? null : String(id);
    robot.hidden = this.robot === null;
    robotText.textContent = this.robot === null ? ''
      : `Tunes for robot ${this.robot}: every scenario runs on its identified plant ("plant": {"robot": "${this.robot}"} in the base).`;
    this.clearProblems();
    this.showDefaults();
  }

  // ---- the document
  basePatch() {
    const { base } = this.els;
    let patch;
    if (base.value === 'typed') {
      patch = this.scorecard.checkPatch();
      if (patch === undefined) return undefined;
      patch = patch || {};
    } else {
      const variant = this.scorecard.standard?.variants[Number(base.value)];
      patch = variant ? structuredClone(variant.patch ?? {}) : {};
    }
    if (this.robot !== null) patch.plant = { robot: this.robot };
    return patch;
  }

  // What the server's defaults depend on: the base and the scenarios.
  defaultsKey() {
    const scenarios = this.scorecard.scenarios(() => {}) || [];
    return JSON.stringify([this.els.base.value === 'typed' ? this.scorecard.els.patch.value : this.els.base.value, scenarios.map((s) => s.name), this.robot]);
  }

  // The table shows the server's defaults for this base once a run told them, else the
  // documented ones.
  showDefaults() {
    const { defaults, paramsHint } = this.els;
    if (!defaults.checked) return;
    const known = this.learned.get(this.defaultsKey());
    this.rows = (known || DOCUMENTED_PARAMETERS).map(parameterRow);
    paramsHint.textContent = known
      ? 'The tuner\'s defaults for this base and these scenarios, as the server chose them.'
      : 'The tuner\'s documented defaults; the server adds lqr.integral.q (0.1–30, log) when the base integrates and the time-scaling margin (0.6–0.95, linear) when it scales time. A run shows the list it chose.';
    this.renderParameters();
  }

  readRows() {
    this.rows = [...this.els.paramsBody.querySelectorAll('tr[data-index]')].map((tr) => ({
      pointer: tr.querySelector('[data-part=pointer]').value,
      lo: tr.querySelector('[data-part=lo]').value,
      hi: tr.querySelector('[data-part=hi]').value,
      scale: tr.querySelector('[data-part=scale]').value,
    }));
  }

  renderParameters() {
    const { paramsBody, defaults, addParam, paramsHint } = this.els;
    const fixed = defaults.checked;
    if (!fixed) paramsHint.textContent = 'A JSON pointer into the config (several, comma-separated, take one value), its range and scale.';
    addParam.disabled = fixed;
    paramsBody.replaceChildren(...this.rows.flatMap((row, i) => {
      const id = (part) => `tune-p${i}-${part}`;
      const input = (part, label, props = {}) => make('input', {
        id: id(part), type: 'text', value: row[part], disabled: fixed, spellcheck: false,
        dataset: { part, index: String(i) }, 'aria-label': `${label} of parameter ${i + 1}`, 'aria-describedby': id('error'), ...props,
      });
      const scale = make('select', { id: id('scale'), disabled: fixed, dataset: { part: 'scale', index: String(i) }, 'aria-label': `Scale of parameter ${i + 1}`, 'aria-describedby': id('error') },
        ['log', 'linear'].map((s) => make('option', { value: s, textContent: s, selected: s === row.scale })));
      return [make('tr', { dataset: { index: String(i) } }, [
        make('td', {}, [input('pointer', 'Pointer', { className: 'mono' })]),
        make('td', {}, [input('lo', 'Lowest value', { inputMode: 'decimal', className: 'num-input' })]),
        make('td', {}, [input('hi', 'Highest value', { inputMode: 'decimal', className: 'num-input' })]),
        make('td', {}, [scale]),
        make('td', {}, [make('button', { type: 'button', textContent: '✕', title: 'Remove', disabled: fixed, dataset: { remove: String(i) }, 'aria-label': `Remove parameter ${i + 1}` })]),
      ]), errorRow(id('error'), 5)];
    }));
  }

  renderObjective() {
    const { objectiveBody } = this.els;
    const figures = this.scorecard.figures;
    objectiveBody.replaceChildren(...figures.flatMap((f) => {
      const weight = DOCUMENTED_OBJECTIVE.figures[f.name];
      const bound = DOCUMENTED_OBJECTIVE.constraints[f.name] || {};
      const kind = 'max' in bound ? 'max' : 'max_ratio' in bound ? 'max_ratio' : '';
      // An absolute bound is typed in the figure's unit as the tables show it.
      const shown = kind === 'max' ? String(bound.max * f.display_scale) : kind === 'max_ratio' ? String(bound.max_ratio) : '';
      const id = (part) => `tune-o-${f.name}-${part}`;
      return [make('tr', { dataset: { figure: f.name } }, [
        make('th', { scope: 'row', textContent: figureTitle(f) }),
        make('td', {}, [make('input', { id: id('weight'), type: 'text', inputMode: 'decimal', className: 'num-input', value: weight === undefined ? '' : String(weight), dataset: { part: 'weight' }, 'aria-label': `Weight of ${f.label}`, 'aria-describedby': id('error') })]),
        make('td', {}, [make('select', { id: id('kind'), dataset: { part: 'kind' }, 'aria-label': `Constraint on ${f.label}`, 'aria-describedby': id('error') }, [
          make('option', { value: '', textContent: 'none', selected: kind === '' }),
          make('option', { value: 'max', textContent: 'at most', selected: kind === 'max' }),
          make('option', { value: 'max_ratio', textContent: '≤ × base', selected: kind === 'max_ratio' }),
        ])]),
        make('td', {}, [make('input', { id: id('bound'), type: 'text', inputMode: 'decimal', className: 'num-input', value: shown, dataset: { part: 'bound' }, 'aria-label': `Bound on ${f.label}${f.unit ? ` [${f.unit}], or its ratio to the base's` : ', or its ratio to the base\'s'}`, 'aria-describedby': id('error') })]),
      ]), errorRow(id('error'), 4)];
    }));
  }

  // The objective the table describes: figures with a weight, constraints with a kind.
  readObjective() {
    const figures = {};
    const constraints = {};
    for (const tr of this.els.objectiveBody.querySelectorAll('tr[data-figure]')) {
      const name = tr.dataset.figure;
      const f = this.scorecard.figures.find((x) => x.name === name);
      const weight = typed(tr.querySelector('[data-part=weight]').value);
      if (weight !== null) figures[name] = weight;
      const kind = tr.querySelector('[data-part=kind]').value;
      const bound = typed(tr.querySelector('[data-part=bound]').value);
      if (kind === 'max') constraints[name] = { max: bound === null ? null : bound / f.display_scale };
      else if (kind === 'max_ratio') constraints[name] = { max_ratio: bound };
    }
    return { figures, constraints };
  }

  syncRobust() {
    const { robust, motorGain, latencySteps } = this.els;
    motorGain.disabled = !robust.checked;
    latencySteps.disabled = !robust.checked;
  }

  // The document the panel describes, or null (the fields marked) when it does not make one.
  build() {
    const { els } = this;
    const scenarios = this.scorecard.scenarios((message) => this.showError(message));
    const seeds = this.scorecard.seeds();
    const base = this.basePatch();
    const validation = parseSeedList(els.validation.value);
    if (!validation) this.fieldError(els.validation, els.validationError, 'whole numbers of 0 or more, e.g. 3, 4 (empty: the two after the largest seed)');
    if (!scenarios || !seeds || base === undefined || !validation) return null;
    let parameters = null;
    if (!els.defaults.checked) {
      this.readRows();
      parameters = this.rows.map(readParameter);
    }
    return tuneDocument({
      scenarios, seeds, base, parameters,
      objective: this.readObjective(),
      budget: { evaluations: typed(els.evaluations.value), seconds: typed(els.seconds.value) },
      seed: typed(els.seed.value),
      validationSeeds: validation,
      robust: els.robust.checked ? { motor_gain: typed(els.motorGain.value), latency_steps: typed(els.latencySteps.value) } : null,
    });
  }

  // ---- errors beside their fields
  fieldError(el, box, message) {
    el.setAttribute('aria-invalid', 'true');
    if (!box) return;
    box.textContent = box.textContent ? `${box.textContent}; ${message}` : message;
    box.hidden = false;
    const row = box.closest('tr.tune-error-row');
    if (row) row.hidden = false;
  }

  hideBox(box) {
    box.textContent = '';
    box.hidden = true;
    const row = box.closest('tr.tune-error-row');
    if (row) row.hidden = true;
  }

  clearField(el) {
    if (!el || !el.hasAttribute('aria-invalid')) return;
    el.removeAttribute('aria-invalid');
    const box = document.getElementById((el.getAttribute('aria-describedby') || '').split(' ').pop());
    if (box && box.classList.contains('field-error')) this.hideBox(box);
  }

  clearProblems() {
    const root = this.els.run.closest('section');
    for (const el of root.querySelectorAll('[aria-invalid]')) el.removeAttribute('aria-invalid');
    for (const box of root.querySelectorAll('.field-error')) this.hideBox(box);
    this.scorecard.clearFieldError(this.scorecard.els.seeds, this.scorecard.els.seedsError);
  }

  showError(message) {
    this.els.error.textContent = message;
    this.els.error.hidden = !message;
  }

  // The element a problem's pointer names and its error box, or null.
  fieldOf(target) {
    const { els } = this;
    const by = (id) => document.getElementById(id);
    switch (target?.field) {
      case 'parameter': {
        if (els.defaults.checked || target.index >= this.rows.length) return { el: els.defaults, box: els.paramsError };
        return { el: by(`tune-p${target.index}-${target.part}`), box: by(`tune-p${target.index}-error`) };
      }
      case 'parameters': return { el: els.defaults, box: els.paramsError };
      case 'weight':
      case 'bound': {
        const part = target.field === 'weight' ? 'weight' : 'bound';
        const el = by(`tune-o-${target.figure}-${part}`);
        return el ? { el, box: by(`tune-o-${target.figure}-error`) } : { el: els.objectiveBody, box: els.objectiveError };
      }
      case 'objective': return { el: els.objectiveBody, box: els.objectiveError };
      case 'evaluations': return { el: els.evaluations, box: els.evaluationsError };
      case 'seconds': return { el: els.seconds, box: els.secondsError };
      case 'seed': return { el: els.seed, box: els.seedError };
      case 'validation': return { el: els.validation, box: els.validationError };
      case 'motor_gain': return { el: els.motorGain, box: els.motorGainError };
      case 'latency_steps': return { el: els.latencySteps, box: els.latencyStepsError };
      case 'seeds': return { el: this.scorecard.els.seeds, box: this.scorecard.els.seedsError };
      case 'base': return { el: els.base, box: els.baseError };
      default: return null;
    }
  }

  showProblems(error) {
    this.showError(placeProblems(error, (pointer, text) => {
      const where = this.fieldOf(problemTarget(pointer));
      if (!where?.el) return false;
      this.fieldError(where.el, where.box, text);
      return true;
    }));
  }

  // Apply to form: the tuned variant handed to onApply, which has the server merge it; the
  // server's refusal is shown in the panel.
  async apply() {
    const { els } = this;
    if (!this.result) return;
    // A tune for a robot tunes the controller for its plant: the form keeps its own plant.
    const variant = structuredClone(this.result.best.variant_patch);
    if (this.doc?.base?.plant?.robot !== undefined) delete variant.plant;
    this.showError('');
    els.apply.disabled = true;
    try {
      await this.onApply(variant, this.result.best.patch);
    } catch (error) {
      if (error instanceof ApiError) this.showError(`Apply to form: ${error.status}: ${error.message}`);
      else this.onError(error);
    } finally {
      els.apply.disabled = !this.result;
    }
  }

  // ---- the job
  async start() {
    const { els } = this;
    this.clearProblems();
    this.showError('');
    const doc = this.build();
    if (!doc) return;
    const ticket = this.poller.begin();
    els.run.disabled = true;
    let job;
    try {
      job = await this.api.startTune(doc);
    } catch (error) {
      els.run.disabled = false;
      if (error instanceof ApiError && [400, 413, 422, 429].includes(error.status)) this.showProblems(error);
      else if (error instanceof ApiError) this.showError(`${error.status}: ${error.message}`);
      else this.onError(error);
      return;
    }
    this.doc = doc;
    this.key = this.defaultsKey();
    this.result = null;
    this.trace = [];
    this.plot.append([], { reset: true });
    this.renderResult();
    this.showJob(job);
    els.cancel.disabled = false;
    try {
      job = await this.poller.follow(ticket, job, (j) => this.api.tuneJob(j.id, this.trace.length), (j) => this.showJob(j));
      if (!job) return;
      if (job.state === 'done') {
        this.result = job.result;
        // What the server chose when left to its defaults: the table shows it from now on.
        if (!doc.parameters) {
          this.learned.set(this.key, job.result.parameters);
          this.showDefaults();
        }
        this.renderResult();
      }
    } catch (error) {
      // Gone while polled: cancelled (and so forgotten) from elsewhere.
      const current = this.poller.current(ticket);
      if (current && error instanceof ApiError && error.status === 404) this.els.status.textContent = 'The tune was cancelled elsewhere.';
      else if (current) this.showError(`${error.status ?? ''} ${error.message}`.trim());
    } finally {
      if (this.poller.current(ticket)) {
        els.run.disabled = false;
        els.cancel.disabled = true;
      }
    }
  }

  // A poll's answer: its new trace entries drawn, the progress and the status.
  showJob(job) {
    const { progress, progressText, status, plotText } = this.els;
    this.job = job;
    const fresh = job.trace.filter((e) => e.evaluation > this.trace.length);
    this.trace.push(...fresh);
    if (fresh.length) this.plot.append(fresh);
    const share = job.total > 0 ? Math.min(1, job.done / job.total) : 0;
    progress.max = 1;
    progress.value = job.state === 'done' ? 1 : share;
    progress.setAttribute('aria-valuetext', `${Math.round(100 * progress.value)} %`);
    progressText.textContent = `${job.done} of ${job.total} evaluations, ${Math.round(100 * share)} %`;
    const last = this.trace[this.trace.length - 1];
    plotText.textContent = last
      ? `Evaluation ${last.evaluation} (${last.stage}): score ${last.score.toPrecision(4)}${last.feasible ? '' : ', infeasible'}; the best so far ${last.best.toPrecision(4)}.`
      : 'No evaluation yet.';
    if (job.state === 'running') {
      status.textContent = job.done >= job.total ? 'Validating the best on the validation seeds…' : 'Tuning…';
    } else if (job.state === 'done') {
      const r = job.result;
      const robot = this.doc?.base?.plant?.robot;
      status.textContent = `Done: ${r.evaluations} ${r.evaluations === 1 ? 'evaluation' : 'evaluations'} in ${r.seconds.toFixed(1)} s (stopped: ${STOPPED[r.stopped] || r.stopped})${robot ? `, on robot ${robot}'s identified plant` : ''}.`;
    } else {
      status.textContent = `Cancelled after ${job.done} of ${job.total} evaluations.`;
    }
  }

  async cancel() {
    const job = this.job;
    if (!job || job.state !== 'running') return;
    this.els.cancel.disabled = true;
    await this.poller.cancel(job, (j) => this.api.cancelTune(j.id), (text) => this.showError(text));
    this.showJob({ ...job, trace: [], state: 'cancelled' });
    this.els.run.disabled = false;
  }

  // ---- the answer
  renderResult() {
    const { results, summaryBody, rowsHead, rowsBody, patch, apply } = this.els;
    const r = this.result;
    results.hidden = !r;
    apply.disabled = !r;
    if (!r) return;
    const figures = this.scorecard.figures;
    const rowFigures = ROW_FIGURE_NAMES.map((name) => figures.find((f) => f.name === name)).filter(Boolean);
    // The figures the objective and its constraints name, from the nominal plant's summary.
    const named = [...new Set([...Object.keys(this.doc.objective.figures), ...Object.keys(this.doc.objective.constraints)])]
      .map((name) => figures.find((f) => f.name === name)).filter(Boolean);
    const summaryHead = this.els.summary.querySelector('thead');
    summaryHead.replaceChildren(make('tr', {}, [
      make('th', { scope: 'col', textContent: 'seeds' }),
      make('th', { scope: 'col', textContent: 'variant' }),
      make('th', { scope: 'col', className: 'num', textContent: 'objective' }),
      make('th', { scope: 'col', textContent: 'feasible' }),
      ...named.map((f) => make('th', { scope: 'col', className: 'num', textContent: figureTitle(f) })),
    ]));
    const line = (seeds, label, scored, key) => make('tr', { dataset: { set: key } }, [
      make('th', { scope: 'row', textContent: seeds }),
      make('td', { textContent: label }),
      make('td', { className: 'num', dataset: { key: 'objective', value: String(scored.objective) } }, [scored.objective === null ? '–' : scored.objective.toPrecision(4)]),
      make('td', { textContent: scored.feasible ? 'yes' : `no (${scored.violation.toPrecision(3)} over)` }),
      ...named.map((f) => make('td', { className: 'num', dataset: { key: f.name, value: String(scored.summary[0]?.[f.name]) } }, [formatFigure(f, scored.summary[0]?.[f.name])])),
    ]);
    const searchSeeds = `search: ${this.doc.suite.seeds.join(', ')}`;
    const lines = [line(searchSeeds, 'base', r.base, 'search-base'), line(searchSeeds, 'tuned', r.best, 'search-best')];
    if (r.validation.best && r.validation.base) {
      const v = `validation: ${r.validation.seeds.join(', ')}`;
      lines.push(line(v, 'base', r.validation.base, 'validation-base'), line(v, 'tuned', r.validation.best, 'validation-best'));
    }
    summaryBody.replaceChildren(...lines);

    const col = (text, num = true) => make('th', { scope: 'col', className: num ? 'num' : '', textContent: text });
    rowsHead.replaceChildren(make('tr', {}, [col('scenario', false), col('plant', false), col('seed'), col('variant', false),
      ...rowFigures.map((f) => col(figureTitle(f))), col('waypoints'), col('stop', false)]));
    const rows = [];
    r.base.rows.forEach((b, i) => {
      for (const [label, row] of [['base', b], ['tuned', r.best.rows[i]]]) {
        if (!row) continue;
        rows.push(make('tr', { dataset: { variant: label, index: String(i) } }, [
          make('th', { scope: 'row', textContent: row.scenario }),
          make('td', { textContent: row.variant }),
          make('td', { className: 'num', textContent: String(row.seed) }),
          make('td', { textContent: label }),
          ...figureCells(rowFigures, row),
          ...endCells(row),
        ]));
      }
    });
    rowsBody.replaceChildren(...rows);
    patch.textContent = JSON.stringify(r.best.patch, null, 1).replace(/\n\s*/g, ' ');
  }
}
