// Script time per animation frame: the time spent handling stream messages since the last
// frame plus the time of the frame's redraw, and the long tasks the browser reports. Off until
// started (window.ddrivePerf.start()), so a normal session records nothing.

const state = {
  recording: false,
  pending: 0,     // script time since the last animation frame [ms]
  openedAt: 0,
  samples: [],    // per animation frame [ms]
  messages: [],   // of which handling stream messages
  draws: [],      // of which redrawing
  longTasks: [],  // durations [ms]
  longFrames: [], // long animation frames: {duration, script} [ms]
  observers: null,
};

export const perf = {
  begin() { if (state.recording) state.openedAt = performance.now(); },
  end() { if (state.recording) state.pending += performance.now() - state.openedAt; },

  // Called by the redraw with the time it took; closes the frame's sample.
  frame(drawMs) {
    if (!state.recording) return;
    state.samples.push(state.pending + drawMs);
    state.messages.push(state.pending);
    state.draws.push(drawMs);
    state.pending = 0;
  },

  start() {
    state.samples = [];
    state.messages = [];
    state.draws = [];
    state.longTasks = [];
    state.pending = 0;
    state.recording = true;
    state.longFrames = [];
    if (!state.observers && typeof PerformanceObserver !== 'undefined') {
      state.observers = [];
      const observe = (type, handle) => {
        try {
          const observer = new PerformanceObserver((list) => {
            if (state.recording) for (const entry of list.getEntries()) handle(entry);
          });
          observer.observe({ type, buffered: false });
          state.observers.push(observer);
        } catch { /* not supported by this browser */ }
      };
      observe('longtask', (entry) => state.longTasks.push(entry.duration));
      // Long animation frames say how much of a long frame was script, and whose.
      observe('long-animation-frame', (entry) => {
        const scripts = entry.scripts || [];
        state.longFrames.push({
          duration: entry.duration,
          script: scripts.reduce((sum, s) => sum + s.duration, 0),
          render: entry.renderStart ? entry.startTime + entry.duration - entry.renderStart : 0,
          top: scripts.map((s) => `${s.invoker || s.name} ${Math.round(s.duration)}ms`).slice(0, 3).join(', '),
        });
      });
    }
  },

  stop() {
    state.recording = false;
    const sorted = [...state.samples].sort((a, b) => a - b);
    const at = (q) => (sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))] : 0);
    const median = (list) => (list.length ? [...list].sort((a, b) => a - b)[Math.floor(list.length / 2)] : 0);
    return {
      frames: sorted.length,
      median_ms: at(0.5),
      p95_ms: at(0.95),
      max_ms: sorted.length ? sorted[sorted.length - 1] : 0,
      long_tasks: state.longTasks.length,
      max_long_task_ms: state.longTasks.length ? Math.max(...state.longTasks) : 0,
      median_messages_ms: median(state.messages),
      median_draw_ms: median(state.draws),
      long_frames: state.longFrames,
    };
  },
};

if (typeof window !== 'undefined') window.ddrivePerf = perf;
