// The feasibility banner of the form: while a trajectory is edited with the constraints on,
// whether the robot can follow it (POST /api/v1/feasibility, debounced): the wheel, the speed
// it needs and when, the motors' limit and how much too fast; with one click on "time scaling:
// auto" when it is too fast.

const DELAY_MS = 300;

const WHEEL = { left: 'left', right: 'right' };

// The banner's sentence for a Feasibility answer and the config's time scaling mode.
export function feasibilityText(f, mode = 'none') {
  const wheel = WHEEL[f.worst_wheel] || String(f.worst_wheel);
  const need = `the ${wheel} wheel needs ${Math.abs(f.worst_demand).toFixed(1)} rad/s at t = ${Number(f.worst_t).toFixed(1)} s; `
    + `the motors do ${Math.abs(f.worst_limit).toFixed(1)}`;
  const scaled = mode && mode !== 'none';
  if (!scaled) {
    if (f.peak_ratio <= 1) return `The robot can follow it: the wheels ask for at most ${Math.round(100 * f.peak_ratio)} % of their limit.`;
    return `The robot cannot follow it: ${need}: ${f.peak_ratio.toFixed(1)}× too fast.`;
  }
  if (f.scaled_peak_ratio <= 1) {
    return `With time scaling (${mode}) the robot can follow it: the wheels ask for at most `
      + `${Math.round(100 * f.scaled_peak_ratio)} % of their limit (unscaled, ${need}: ${f.peak_ratio.toFixed(1)}× too fast).`;
  }
  return `Even with time scaling (${mode}) the wheels ask for ${f.scaled_peak_ratio.toFixed(1)}× their limit (unscaled, ${need}).`;
}

export class FeasibilityBanner {
  // els: {box, text, fix}; fix() sets the time scaling to auto.
  constructor(api, form, els, { fix }) {
    this.api = api;
    this.form = form;
    this.els = els;
    this.timer = 0;
    this.seq = 0;
    this.last = null;  // the last answer shown, for the tests and the console
    els.fix.addEventListener('click', () => fix());
  }

  // A trajectory with the constraints on is checked; anything else hides the banner.
  soon() {
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.now(), DELAY_MS);
  }

  hide() {
    this.seq += 1;
    this.last = null;
    this.els.box.hidden = true;
  }

  async now() {
    clearTimeout(this.timer);
    this.timer = 0;
    const config = this.form.read();
    if (config.mode !== 'trajectory' || !config.constraints?.enabled) { this.hide(); return; }
    const seq = ++this.seq;
    let answer;
    try {
      answer = await this.api.feasibility(config);
    } catch {
      // A config the server refuses: the form check marks its fields; nothing to say here.
      if (seq === this.seq) this.hide();
      return;
    }
    if (seq !== this.seq) return;
    const mode = config.trajectory?.time_scaling?.mode || 'none';
    const { box, text, fix } = this.els;
    this.last = answer;
    const ok = (mode === 'none' ? answer.peak_ratio : answer.scaled_peak_ratio) <= 1;
    box.dataset.state = ok ? 'ok' : 'bad';
    text.textContent = feasibilityText(answer, mode);
    fix.hidden = ok || mode === 'auto';
    box.hidden = false;
  }
}
