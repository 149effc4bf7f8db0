// Runs the live Foxglove connection's test (node's test runner) against ddrive-server, or
// exits 77 (skipped) when web/node_modules (npm ci in web/) or the server binary is missing.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const modules = path.resolve(here, '..', '..', '..', 'web', 'node_modules');
const SKIP = 77;

const needs = ['@foxglove/ws-protocol', 'ws'].map((name) => [
  path.join(modules, ...name.split('/'), 'package.json'), `${name} in web/node_modules (run npm ci in web/)`]);
if (process.env.DDRIVE_SERVER_BIN) needs.push([process.env.DDRIVE_SERVER_BIN, 'DDRIVE_SERVER_BIN']);
for (const [file, what] of needs) {
  if (!fs.existsSync(file)) {
    console.log(`skipped: no ${what}`);
    process.exit(SKIP);
  }
}

const result = spawnSync(process.execPath, ['--test', path.join(here, 'foxglove.test.mjs')], { stdio: 'inherit' });
process.exit(result.status ?? 1);
