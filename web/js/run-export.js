// The run shown, exported: its frames as CSV, its MCAP from the server, one PNG of the plots,
// and a text (the config as JSON or as a curl command) copied.

import { download, storeCsv, plotsPng, copyText } from './export.js';

const $ = (id) => document.getElementById(id);

// What the plots' legend says of each input view.
const INPUT_TITLES = {
  unicycle: 'Inputs: V [m/s], ω [rad/s]',
  wheels: 'Inputs: ω_L, ω_R [rad/s]',
  commands: 'Inputs: wheel commands [counts], ±255 limits',
};

export class RunExport {
  // parts: { api, run, store, plots: { error, input, gain } }; hooks: { onError(error), onDone() }
  // (onDone after the MCAP button's download, to set the buttons again).
  constructor({ api, run, store, plots }, { onError, onDone }) {
    Object.assign(this, { api, run, store, plots, onError, onDone });
  }

  // The server's CSV of a session (the page's frames when that fails, or for a recorded run).
  async csv() {
    const { run } = this;
    let text;
    if (run.id !== null) {
      try { text = await this.api.framesCsv(run.id); } catch { /* the page's frames below */ }
    }
    download(`ddrive-${run.record?.label ? 'simulated' : run.record ? `run-${run.record.id}` : `session-${run.id}`}.csv`, text ?? storeCsv(this.store), 'text/csv');
  }

  // MCAP comes from the server: a session's, or a stored run's.
  async mcap() {
    const { run } = this;
    const button = $('mcap-btn');
    button.disabled = true;
    try {
      const stored = run.id === null && run.record && !run.record.label;
      const blob = stored ? await this.api.runMcap(run.record.id) : await this.api.sessionMcap(run.id);
      download(`ddrive-${stored ? `run-${run.record.id}` : `session-${run.id}`}.mcap`, blob);
    } catch (error) {
      this.onError(error);
    } finally {
      this.onDone();
    }
  }

  // The main plot and the three time plots in one PNG, with a caption naming the run.
  async png() {
    const { run, plots } = this;
    const name = run.record?.label ? 'simulated' : run.record ? `run ${run.record.id}` : run.id ? `session ${run.id}` : '';
    const caption = name ? `ddrive ${name} (${run.config?.mode}), t = ${$('m-t').textContent}` : 'ddrive';
    const blob = await plotsPng($('field'), [
      { canvas: plots.error.canvas(), title: 'Error: distance to the desired position [m]' },
      { canvas: plots.input.canvas(), title: `${INPUT_TITLES[plots.input.view]} (${plots.input.seriesLabels().join(', ')})` },
      { canvas: plots.gain.canvas(), title: `Gain ${plots.gain.seriesLabels().join(', ')}` },
    ], caption);
    download(`ddrive-${name ? name.replace(' ', '-') : 'plots'}.png`, blob, 'image/png');
  }
}

// `text` to the clipboard, the button saying so; where the clipboard is refused, a dialog with
// the text selected.
export async function copy(button, text) {
  const label = button.textContent;
  if (await copyText(text)) {
    button.textContent = 'Copied';
    setTimeout(() => { button.textContent = label; }, 1500);
  } else {
    $('copy-text').value = text;
    $('copy-dialog').showModal();
    $('copy-text').select();
  }
}
