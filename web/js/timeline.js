// The timeline of a run that is over (a finished live run, a recorded or a simulated one):
// the slider scrubs it, Play replays it at 1x, 4x or max from the cursor, and the cursor
// (run.cursor, a frame index; null follows the run's end) is what the main plot, the time
// plots and the readouts show.

// Times real time; "max" plays a minute of run in just over a second.
export const REPLAY_RATES = { 1: 1, 4: 4, max: 50 };

export class Timeline {
  // els: {scrub, play, rate}; onCursor(index | null) after every move.
  constructor(store, run, els, { onCursor }) {
    this.store = store;
    this.run = run;
    this.els = els;
    this.onCursor = onCursor;
    els.play.addEventListener('click', () => (run.replay ? this.pause() : this.play()));
    els.scrub.addEventListener('input', () => {
      this.pause();
      const i = Number(els.scrub.value);
      this.setCursor(i >= store.length - 1 ? null : i);
    });
    els.rate.addEventListener('change', () => {
      // A replay going on takes the new rate from where it is.
      if (run.replay) this.play();
    });
  }

  setCursor(index) {
    this.run.cursor = index;
    this.onCursor(index);
  }

  // The cursor at time t [s] (a click on a time plot); the end lets go of it.
  seek(t) {
    if (!this.store.length) return;
    const i = this.store.indexAt(t);
    this.pause();
    this.setCursor(i >= this.store.length - 1 ? null : Math.max(0, i));
  }

  play() {
    const store = this.store;
    if (!store.length) return;
    const at = this.run.cursor;
    // From the cursor, or from the start when there is none (the whole run is shown).
    const from = at === null || at >= store.length - 1 ? 0 : at;
    this.run.replay = { start: performance.now(), t0: store.value('t', from), rate: REPLAY_RATES[this.els.rate.value] || 1 };
    this.els.play.textContent = 'Pause';
    this.setCursor(from);
  }

  // Stops where it is: the cursor stays.
  pause() {
    if (!this.run.replay) return;
    this.run.replay = null;
    this.els.play.textContent = 'Play';
  }

  // Ends a replay and lets go of the cursor (a new run, a reset).
  stop() {
    this.pause();
    if (this.run.cursor !== null) this.setCursor(null);
  }

  // One animation frame of a replay; at the end the cursor lets go.
  step(now) {
    const r = this.run.replay;
    if (!r) return;
    const store = this.store;
    const t = r.t0 + ((now - r.start) / 1000) * r.rate;
    if (!store.length || t >= store.value('t', store.length - 1)) { this.stop(); return; }
    const i = store.indexAt(t);
    if (i !== this.run.cursor) this.setCursor(i);
  }
}
