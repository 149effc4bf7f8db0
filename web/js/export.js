// Exports: the frames as CSV, the plots as one PNG, the config as JSON or a curl command.

import { COLUMNS } from './store.js';

export function download(name, data, type) {
  const blob = data instanceof Blob ? data : new Blob([data], { type });
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

// The frames the page holds, in the store's column order (used when the server's CSV cannot
// be had, e.g. the session was deleted).
export function storeCsv(store) {
  const lines = [COLUMNS.join(',')];
  for (let i = 0; i < store.length; i++) {
    lines.push(COLUMNS.map((name) => {
      const v = store.cols[name][i];
      return name === 'saturated' ? (v ? 'true' : 'false') : String(v);
    }).join(','));
  }
  return `${lines.join('\n')}\n`;
}

// One PNG: the main plot on the left, the time plots stacked on the right with their titles,
// and a caption. plots: [{canvas, title}].
export function plotsPng(mainCanvas, plots, caption) {
  const dpr = window.devicePixelRatio || 1;
  const pad = Math.round(10 * dpr);
  const head = Math.round(26 * dpr);
  const titleH = Math.round(18 * dpr);
  const rightW = Math.max(...plots.map((p) => p.canvas.width));
  const rightH = plots.reduce((h, p) => h + titleH + p.canvas.height + pad, -pad);
  const height = Math.max(mainCanvas.height, rightH);
  const out = document.createElement('canvas');
  out.width = mainCanvas.width + rightW + 3 * pad;
  out.height = height + head + 2 * pad;
  const ctx = out.getContext('2d');
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.fillStyle = '#1d2430';
  ctx.font = `${Math.round(13 * dpr)}px system-ui, sans-serif`;
  ctx.fillText(caption, pad, pad + Math.round(14 * dpr));
  ctx.drawImage(mainCanvas, pad, head + pad);
  let y = head + pad;
  ctx.font = `600 ${Math.round(12 * dpr)}px system-ui, sans-serif`;
  for (const p of plots) {
    ctx.fillText(p.title, mainCanvas.width + 2 * pad, y + Math.round(13 * dpr));
    y += titleH;
    ctx.drawImage(p.canvas, mainCanvas.width + 2 * pad, y);
    y += p.canvas.height + pad;
  }
  return new Promise((resolve) => out.toBlob(resolve, 'image/png'));
}

// A ready command that runs the config as a batch simulation over REST.
export function curlCommand(config, token, origin = window.location.origin) {
  const json = JSON.stringify(config);
  return [
    `curl -sS -X POST '${origin}/api/v1/simulate' \\`,
    `  -H 'Authorization: Bearer ${token || '$DDRIVE_TOKEN'}' \\`,
    "  -H 'Content-Type: application/json' \\",
    "  --data-binary @- <<'JSON'",
    json,
    'JSON',
  ].join('\n');
}

// Copies text to the clipboard; resolves false when the browser refuses.
export async function copyText(text) {
  try {
    await navigator.clipboard.writeText(text);
    return true;
  } catch {
    return false;
  }
}
