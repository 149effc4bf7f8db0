// Lints api/openapi.yaml with Redocly's recommended rules (api/redocly.yaml), or exits 77
// (skipped) when web/node_modules lacks the linter (npm ci in web/) or node is older than it
// needs. Fails on any error and on any warning not explained in api/.redocly.lint-ignore.yaml.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..', '..');
const cli = path.join(repo, 'web', 'node_modules', '@redocly', 'cli', 'bin', 'cli.js');
const SKIP = 77;

if (!fs.existsSync(cli)) {
  console.log('skipped: no @redocly/cli in web/node_modules (run npm ci in web/)');
  process.exit(SKIP);
}
// The linter's own floor (its package.json engines): 20.19 on node 20, 22.12 from 22 on.
const [major, minor] = process.versions.node.split('.').map(Number);
if (major < 20 || (major === 20 && minor < 19) || major === 21 || (major === 22 && minor < 12)) {
  console.log(`skipped: @redocly/cli needs node >= 20.19 (or >= 22.12), this is ${process.versions.node}`);
  process.exit(SKIP);
}

const result = spawnSync(process.execPath,
  [cli, 'lint', 'api/openapi.yaml', '--config', 'api/redocly.yaml', '--format', 'json'],
  { cwd: repo, encoding: 'utf8', env: { ...process.env, REDOCLY_TELEMETRY: 'off', REDOCLY_SUPPRESS_UPDATE_NOTICE: 'true' } });
let report;
try {
  report = JSON.parse(result.stdout);
} catch {
  console.log(result.stdout, result.stderr);
  console.log(`the linter exited with ${result.status} without a report`);
  process.exit(1);
}
for (const problem of report.problems) {
  const where = (problem.location || []).map((l) => l.pointer).join(', ');
  console.log(`${problem.severity} ${problem.ruleId}: ${problem.message} (${where})`);
}
const { errors, warnings, ignored } = report.totals;
console.log(`api/openapi.yaml: ${errors} errors, ${warnings} warnings, ${ignored} ignored with a reason ` +
  `(api/.redocly.lint-ignore.yaml); @redocly/cli ${report.version}, recommended rules`);
process.exit(errors + warnings === 0 && result.status === 0 ? 0 : 1);
