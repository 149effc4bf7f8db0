// Run B, drawn over the run shown (A) on the main plot and every time plot in its own colour,
// shifted by a time offset the user sets: a recorded run from the history, or the form's
// config run again through POST /api/v1/simulate ("this config with a change").

import { LatestClaim } from './claims.js';
import { FrameStore } from './store.js';

export class Overlay {
  // els: {label, offset, clear, table, metrics}; onChange(overlay | null) after every change.
  constructor(els, { onChange }) {
    this.els = els;
    this.onChange = onChange;
    this.store = new FrameStore();
    this.offset = 0;       // [s] B is drawn at t + offset
    this.metrics = null;
    this.config = null;
    this.label = '';
    this.version = 0;      // bumps on every change of B's frames
    this.requests = new LatestClaim();  // requests for B (see claim())
    els.offset.addEventListener('input', () => {
      const v = Number(els.offset.value);
      const ok = els.offset.value.trim() !== '' && Number.isFinite(v) && Math.abs(v) <= 3600;
      els.offset.toggleAttribute('aria-invalid', !ok);
      if (!ok) return;
      this.offset = v;
      this.changed();
    });
    els.clear.addEventListener('click', () => this.clear());
  }

  get active() { return this.store.length > 0; }

  // A request for B (a recorded run, the form simulated): returns whether it still holds, i.e.
  // no other request for B and no Clear B came since; an answer to one that no longer holds
  // is dropped.
  claim() {
    return this.requests.claim();
  }

  // B from frames (the server's objects), their metrics, the config that made them.
  load(frames, metrics, config, label) {
    this.store.reset();
    for (const f of frames) this.store.push(f);
    this.metrics = metrics;
    this.config = config;
    this.label = label;
    this.version += 1;
    this.changed();
  }

  clear() {
    this.requests.drop();  // a B still on its way is not wanted either
    if (!this.active) return;
    this.store.reset();
    this.metrics = null;
    this.config = null;
    this.label = '';
    this.version += 1;
    this.changed();
  }

  changed() {
    const { label, clear, offset, table, metrics } = this.els;
    label.textContent = this.active ? `B: ${this.label} (${this.store.length} steps)` : 'B: none';
    clear.disabled = !this.active;
    offset.disabled = !this.active;
    table.hidden = !this.active;
    metrics.hidden = this.active;
    this.onChange(this.active ? this : null);
  }
}
