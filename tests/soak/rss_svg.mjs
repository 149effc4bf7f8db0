// RSS over time as a small SVG: one line per server start, the kills marked, the warm-up shaded.

const W = 640;
const H = 240;
const M = { left: 48, right: 12, top: 16, bottom: 32 };

// samples: [{t [s], epoch, mib}]; kills, starts: [s]; warmup [s].
export function drawRss(samples, kills, warmup, starts) {
  if (!samples.length) return `<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${H}"><text x="10" y="20">no samples</text></svg>\n`;
  const tMax = Math.max(...samples.map((s) => s.t));
  const yMax = Math.max(...samples.map((s) => s.mib)) * 1.1;
  const x = (t) => M.left + (t / tMax) * (W - M.left - M.right);
  const y = (v) => H - M.bottom - (v / yMax) * (H - M.top - M.bottom);
  const parts = [];
  parts.push(`<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${H}" font-family="sans-serif" font-size="11">`);
  parts.push(`<rect width="${W}" height="${H}" fill="white"/>`);
  for (const s of starts) {
    parts.push(`<rect x="${x(s).toFixed(1)}" y="${M.top}" width="${(x(Math.min(tMax, s + warmup)) - x(s)).toFixed(1)}" height="${H - M.top - M.bottom}" fill="#eee"/>`);
  }
  for (let i = 0; i <= 4; ++i) {
    const v = (yMax * i) / 4;
    parts.push(`<line x1="${M.left}" x2="${W - M.right}" y1="${y(v).toFixed(1)}" y2="${y(v).toFixed(1)}" stroke="#ddd"/>`);
    parts.push(`<text x="${M.left - 4}" y="${(y(v) + 4).toFixed(1)}" text-anchor="end">${v.toFixed(0)}</text>`);
  }
  for (let i = 0; i <= 5; ++i) {
    const t = (tMax * i) / 5;
    parts.push(`<text x="${x(t).toFixed(1)}" y="${H - M.bottom + 14}" text-anchor="middle">${t.toFixed(0)}</text>`);
  }
  parts.push(`<text x="${W / 2}" y="${H - 4}" text-anchor="middle">time [s] (grey: warm-up after each start; red: server killed)</text>`);
  parts.push(`<text x="12" y="${H / 2}" transform="rotate(-90 12 ${H / 2})" text-anchor="middle">RSS [MiB]</text>`);
  for (const k of kills) {
    parts.push(`<line x1="${x(k).toFixed(1)}" x2="${x(k).toFixed(1)}" y1="${M.top}" y2="${H - M.bottom}" stroke="#c00" stroke-dasharray="3 3"/>`);
  }
  const epochs = [...new Set(samples.map((s) => s.epoch))];
  for (const e of epochs) {
    const points = samples.filter((s) => s.epoch === e).map((s) => `${x(s.t).toFixed(1)},${y(s.mib).toFixed(1)}`);
    parts.push(`<polyline fill="none" stroke="#1f5fbf" stroke-width="1.5" points="${points.join(' ')}"/>`);
  }
  parts.push('</svg>');
  return `${parts.join('\n')}\n`;
}
