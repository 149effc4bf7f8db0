// Runs the MCAP files' reference-reader test (node's test runner), or exits 77 (skipped) when
// what it needs is not installed: web/node_modules (npm ci in web/) or the binaries.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const modules = path.resolve(here, '..', '..', '..', 'web', 'node_modules');
const SKIP = 77;

const needs = ['@mcap/core', '@mcap/support', '@foxglove/crc', 'ws'].map((name) => [
  path.join(modules, ...name.split('/'), 'package.json'), `${name} in web/node_modules (run npm ci in web/)`]);
for (const name of ['DDRIVE_SERVER_BIN', 'DDRIVE_SIM_BIN']) {
  if (process.env[name]) needs.push([process.env[name], name]);
}
for (const [file, what] of needs) {
  if (!fs.existsSync(file)) {
    console.log(`skipped: no ${what}`);
    process.exit(SKIP);
  }
}

const result = spawnSync(process.execPath, ['--test', path.join(here, 'mcap.test.mjs')], { stdio: 'inherit' });
process.exit(result.status ?? 1);
