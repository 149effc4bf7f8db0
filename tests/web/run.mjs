// Runs the dashboard's browser tests (node's test runner), or exits 77 (skipped) when what they
// need is not installed: web/node_modules (npm ci in web/), chromium, or the server binary.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const web = path.resolve(here, '..', '..', 'web');
const SKIP = 77;

const needs = [
  [path.join(web, 'node_modules', 'playwright-core', 'package.json'), 'web/node_modules (run npm ci in web/)'],
  [path.join(web, 'node_modules', 'uplot', 'dist', 'uPlot.esm.js'), 'uPlot (run npm ci in web/)'],
  [process.env.DDRIVE_CHROMIUM || '/usr/bin/chromium', 'chromium (apt-get install chromium)'],
];
if (process.env.DDRIVE_SERVER_BIN) needs.push([process.env.DDRIVE_SERVER_BIN, 'ddrive-server']);
for (const [file, what] of needs) {
  if (!fs.existsSync(file)) {
    console.log(`skipped: no ${what}`);
    process.exit(SKIP);
  }
}

// One file at a time (each starts its own server and browser), on any Node from 18 on.
const files = fs.readdirSync(here).filter((f) => f.endsWith('.test.mjs')).sort();
let status = 0;
for (const file of files) {
  const result = spawnSync(process.execPath, ['--test', path.join(here, file)], { stdio: 'inherit', cwd: web });
  if (result.status !== 0) status = result.status ?? 1;
}
process.exit(status);
