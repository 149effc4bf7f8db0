// The server checks the form as it is edited (a batch run that changes nothing), so a bad field
// is marked before Plot path; a trajectory's reference path comes back with it and is drawn
// dashed on the main plot.

import { ApiError } from './api.js';

const PREVIEW_MAX_STEPS = 2400;  // about 1 MB of frames at most per check
const DELAY_MS = 300;

export class FormCheck {
  constructor(api, form, field) {
    this.api = api;
    this.form = form;
    this.field = field;
    this.timer = 0;
    this.seq = 0;
    this.answered = 0;     // the newest check whose answer has been taken in (or that failed)
    this.previewFor = '';  // the config the preview shows, as JSON
  }

  get pending() { return this.timer !== 0; }

  // No check waits or is under way: the marks, the preview and the main plot's fit are the
  // form's as it is now.
  get idle() { return this.timer === 0 && this.answered === this.seq; }

  soon() {
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.now(), DELAY_MS);
  }

  // True when the preview on the plot is the reference of `config`.
  shows(config) { return this.previewFor !== '' && this.previewFor === JSON.stringify(config); }

  clearPreview() {
    this.previewFor = '';
    this.field.setPreview(null);
  }

  async now() {
    clearTimeout(this.timer);
    this.timer = 0;
    const seq = ++this.seq;
    const { form, field } = this;
    const config = form.read();
    const steps = Number(config.duration) / Number(config.dt);
    const wantPath = config.mode === 'trajectory' && form.point() === null && steps <= PREVIEW_MAX_STEPS;
    try {
      const body = await this.api.simulate(config, { frames: wantPath });
      if (seq !== this.seq) return;
      form.clearErrors();
      const frames = wantPath ? body.frames : null;
      this.previewFor = frames ? JSON.stringify(config) : '';
      field.setPreview(frames ? { x: frames.map((f) => f.x_ref), y: frames.map((f) => f.y_ref) } : null);
    } catch (error) {
      if (seq !== this.seq) return;
      if (error instanceof ApiError && (error.status === 422 || error.status === 400)) {
        form.showErrors(error.problems, error.message, { focus: false });
      }
      this.clearPreview();
    } finally {
      this.answered = Math.max(this.answered, seq);
    }
  }
}
