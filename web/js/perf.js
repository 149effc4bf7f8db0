// Script time per animation frame: the time spent handling stream messages since the last
// frame plus the time of the frame's redraw, and the long tasks the browser reports. Off until
// started (window.ddrivePerf.start()), so a normal session records nothing.

const state = {
  recording: false,
  pending: 0,     // script time since the last animation frame [ms]
  openedAt: 0,
  samples: [],    // per animation frame [ms]
  longTasks: [],  // durations [ms]
  observer: null,
};

export const perf = {
  begin() { if (state.recording) state.openedAt = performance.now(); },
  end() { if (state.recording) state.pending += performance.now() - state.openedAt; },

  // Called by the redraw with the time it took; closes the frame's sample.
  frame(drawMs) {
    if (!state.recording) return;
    state.samples.push(state.pending + drawMs);
    state.pending = 0;
  },

  start() {
    state.samples = [];
    state.longTasks = [];
    state.pending = 0;
    state.recording = true;
    if (!state.observer && typeof PerformanceObserver !== 'undefined') {
      try {
        state.observer = new PerformanceObserver((list) => {
          if (!state.recording) return;
          for (const entry of list.getEntries()) state.longTasks.push(entry.duration);
        });
        state.observer.observe({ type: 'longtask', buffered: false });
      } catch { state.observer = null; }
    }
  },

  stop() {
    state.recording = false;
    const sorted = [...state.samples].sort((a, b) => a - b);
    const at = (q) => (sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))] : 0);
    return {
      frames: sorted.length,
      median_ms: at(0.5),
      p95_ms: at(0.95),
      max_ms: sorted.length ? sorted[sorted.length - 1] : 0,
      long_tasks: state.longTasks.length,
      max_long_task_ms: state.longTasks.length ? Math.max(...state.longTasks) : 0,
    };
  },
};

window.ddrivePerf = perf;
