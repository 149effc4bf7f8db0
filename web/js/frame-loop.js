// The dashboard's one animation-frame loop: incoming frames and summaries are only stored, and
// everything is redrawn here once per animation frame that something asked for.
//
// The time plots share a budget per animation frame: a further plot is drawn only while the
// frame has spent less than PLOT_BUDGET_MS, and a frame whose main plot alone took longer than
// HEAVY_FRAME_MS (a new view, a rebuilt history) leaves them to the next one. The plots left
// over go first in the next frame (each still redraws at 20 Hz or more), so one frame never
// carries all of them.

import { perf } from './perf.js';

const PLOT_BUDGET_MS = 1;
const HEAVY_FRAME_MS = 3;

export class FrameLoop {
  // parts: { run, field, plots: [time plot], timeline, fleetMap, readouts: () => void } (the
  // readouts are written after the plots of the Simulation view).
  constructor({ run, field, plots, timeline, fleetMap, readouts }) {
    this.run = run;
    this.field = field;
    this.plots = plots;
    this.timeline = timeline;
    this.fleetMap = fleetMap;
    this.readouts = readouts;
    this.view = 'sim';  // the view shown: only the Simulation view draws the run
    this.pending = false;
    this.nextPlot = 0;
    this.plotsDeferred = false;  // never twice in a row
    this.frame = () => this.draw();
  }

  // One animation frame, however often it is asked for before it comes.
  schedule() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(this.frame);
  }

  // Whether the view shown has drawn everything the page holds: no animation frame asked for
  // and, in the Simulation view, no time plot behind its frames (the budget leaves some to
  // later frames). Canvases and readouts read after this are those of the state now.
  drawn() {
    return !this.pending && (this.view !== 'sim' || !this.plots.some((p) => p.stale()));
  }

  draw() {
    this.pending = false;
    const t0 = performance.now();
    if (this.view !== 'sim') {
      this.fleetMap.draw();
      queueMicrotask(() => perf.frame(performance.now() - t0));
      return;
    }
    if (this.run.replay) this.timeline.step(t0);
    this.field.render();
    this.drawPlots(t0);
    this.readouts();
    queueMicrotask(() => perf.frame(performance.now() - t0));
    if (this.run.replay || this.plots.some((p) => p.stale())) this.schedule();
  }

  // The stale time plots, round-robin from the one left over last, within the frame's budget.
  drawPlots(t0) {
    const plots = this.plots;
    let drawn = 0;
    this.plotsDeferred = !this.plotsDeferred && performance.now() - t0 > HEAVY_FRAME_MS;
    for (let k = 0; k < plots.length && !this.plotsDeferred; k++) {
      const p = plots[this.nextPlot];
      if (p.stale()) {
        if (drawn > 0 && performance.now() - t0 > PLOT_BUDGET_MS) break;
        p.update();
        drawn += 1;
      }
      this.nextPlot = (this.nextPlot + 1) % plots.length;
    }
  }
}
