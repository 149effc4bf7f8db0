// Runs the API's contract test (node's test runner) against ddrive-server, or exits 77
// (skipped) when what it needs is not installed: web/node_modules (npm ci in web/), socat
// (its serial device), or the server and emulated robot binaries.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const modules = path.resolve(here, '..', '..', '..', 'web', 'node_modules');
const SKIP = 77;

const needs = [
  ...['ajv', 'ajv-formats', 'yaml', 'ws'].map((name) => [path.join(modules, name, 'package.json'), `${name} in web/node_modules (run npm ci in web/)`]),
  ['/usr/bin/socat', 'socat (apt-get install socat)'],
];
for (const name of ['DDRIVE_SERVER_BIN', 'DDRIVE_ROBOT_BIN']) {
  if (process.env[name]) needs.push([process.env[name], name]);
}
for (const [file, what] of needs) {
  if (!fs.existsSync(file)) {
    console.log(`skipped: no ${what}`);
    process.exit(SKIP);
  }
}

const result = spawnSync(process.execPath, ['--test', path.join(here, 'contract.test.mjs')], { stdio: 'inherit' });
process.exit(result.status ?? 1);
