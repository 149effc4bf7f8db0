// Shared set-up for the browser tests: the real ddrive-server on a free loopback port, Debian's
// chromium through playwright-core, and small functions to read canvases and call the REST API.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';
import { before, after } from 'node:test';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repo = path.resolve(here, '..', '..');
export const webDir = path.join(repo, 'web');
export const artifacts = path.join(here, 'artifacts');
const require = createRequire(path.join(webDir, 'package.json'));
const { chromium } = require('playwright-core');

export const TOKEN = 'web-test-token-0123456789abcdef0123456789abcdef';
const SERVER_BIN = process.env.DDRIVE_SERVER_BIN || path.join(repo, 'build', 'release', 'server', 'ddrive-server');
// The emulated robot for startServer({ emulate }); the server finds it next to itself (in
// robot_emulator/) when this is not set.
const ROBOT_BIN = process.env.DDRIVE_ROBOT_BIN || '';
const CHROMIUM = process.env.DDRIVE_CHROMIUM || '/usr/bin/chromium';

export function requirements() {
  const missing = [];
  if (!fs.existsSync(SERVER_BIN)) missing.push(`ddrive-server (${SERVER_BIN}; set DDRIVE_SERVER_BIN)`);
  if (!fs.existsSync(CHROMIUM)) missing.push(`chromium (${CHROMIUM})`);
  return missing;
}

// Starts ddrive-server on port 0 and resolves {url, port, log(), robotPort(), stop()} once its
// startup line names the port. The robot bridge takes a free port too; `emulate: N` starts N
// emulated robots (emu-1..emu-N) that dial in to it. `web` serves another copy of the
// dashboard; `args` go to the server as they are.
export async function startServer({ emulate = 0, web = process.env.DDRIVE_WEB_DIR || webDir, args: extra = [] } = {}) {
  const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ddrive-web-data-'));
  const args = ['--bind', '127.0.0.1', '--port', '0', '--token', TOKEN, '--web', web, '--data-dir', dataDir,
    '--robot-port', '0', ...extra];
  if (emulate > 0) {
    args.push('--emulate', String(emulate));
    if (ROBOT_BIN) args.push('--emulator', ROBOT_BIN);
  }
  const child = spawn(SERVER_BIN, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  const port = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no startup line in 20 s:\n${log}`)), 20000);
    const onData = (chunk) => {
      log += chunk.toString();
      const m = log.match(/https?:\/\/(?:127\.0\.0\.1|localhost|\[::1\]):(\d+)/) || log.match(/\bport[ =:]+(\d+)/i);
      if (m && Number(m[1]) > 0) { clearTimeout(timer); resolve(Number(m[1])); }
    };
    child.stdout.on('data', onData);
    child.stderr.on('data', onData);
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`ddrive-server exited with ${code}:\n${log}`)); });
  });
  child.stdout.removeAllListeners('data');
  child.stderr.removeAllListeners('data');
  const keep = (chunk) => { log += chunk.toString(); };
  child.stdout.on('data', keep);
  child.stderr.on('data', keep);
  const url = `http://127.0.0.1:${port}`;
  return {
    url,
    port,
    pid: child.pid,
    log: () => log,
    // The robot bridge's port, from the line the server prints after its startup line.
    async robotPort() {
      for (let i = 0; i < 200; i++) {
        const m = log.match(/robot bridge on [\d.]+:(\d+)/);
        if (m) return Number(m[1]);
        await new Promise((r) => setTimeout(r, 25));
      }
      throw new Error(`no robot bridge line:\n${log}`);
    },
    async stop() {
      if (child.exitCode === null) {
        const exited = new Promise((resolve) => child.once('exit', resolve));
        child.kill('SIGTERM');
        const timer = setTimeout(() => child.kill('SIGKILL'), 5000);
        await exited;
        clearTimeout(timer);
      }
      fs.rmSync(dataDir, { recursive: true, force: true });
    },
  };
}

export async function launchBrowser(viewport = { width: 1366, height: 768 }) {
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ddrive-web-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: CHROMIUM,
    headless: true,
    viewport,
    acceptDownloads: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  const page = context.pages()[0] || await context.newPage();
  const errors = [];
  const requests = [];
  context.on('request', (request) => requests.push(request.url()));
  page.on('pageerror', (error) => errors.push(error.message));
  // Script errors only: the browser also logs each 4xx response, which some tests cause on purpose.
  page.on('console', (msg) => {
    if (msg.type() === 'error' && !msg.text().startsWith('Failed to load resource')) errors.push(msg.text());
  });
  return {
    context,
    page,
    errors,
    requests,
    async close() {
      await context.close();
      fs.rmSync(userDataDir, { recursive: true, force: true });
    },
  };
}

// REST from the test itself, with the token.
export async function rest(server, method, route, body, accept = 'application/json') {
  const response = await fetch(server.url + route, {
    method,
    headers: { Authorization: `Bearer ${TOKEN}`, Accept: accept, ...(body ? { 'Content-Type': 'application/json' } : {}) },
    body: body ? JSON.stringify(body) : undefined,
  });
  const text = await response.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: response.status, text, json, headers: response.headers };
}

// A signature of what a canvas shows: the count of pixels that are not background, of those
// in colour (curves and robots; grids, axes and labels are grey), in the robot's blue and in
// run B's magenta, and a hash.
export function canvasInk(page, selector) {
  return page.evaluate((sel) => {
    const canvas = typeof sel === 'string' ? document.querySelector(sel) : sel;
    const ctx = canvas.getContext('2d');
    const { data } = ctx.getImageData(0, 0, canvas.width, canvas.height);
    let ink = 0;
    let color = 0;
    let blue = 0;
    let magenta = 0;
    let hash = 0;
    for (let i = 0; i < data.length; i += 4) {
      const a = data[i + 3];
      const white = data[i] > 245 && data[i + 1] > 245 && data[i + 2] > 245;
      if (a > 0 && !white) ink += 1;
      const spread = Math.max(data[i], data[i + 1], data[i + 2]) - Math.min(data[i], data[i + 1], data[i + 2]);
      if (a > 128 && spread > 60) color += 1;
      // The robot's colour (#1f5fbf, its trail and body): blue well above red and green.
      if (a > 128 && data[i + 2] > data[i] + 60 && data[i + 2] > data[i + 1] + 30) blue += 1;
      // Run B's colour (#d81b9c, 216 27 156), which no blend of the other curves' colours
      // comes near.
      if (a > 128 && Math.abs(data[i] - 216) + Math.abs(data[i + 1] - 27) + Math.abs(data[i + 2] - 156) < 60) magenta += 1;
      hash = (hash * 31 + data[i] + 7 * data[i + 1] + 13 * data[i + 2] + a) | 0;
    }
    return { ink, color, blue, magenta, hash };
  }, selector);
}

// The four plots' canvases: the main plot and uPlot's for error, inputs and gain.
export const PLOTS = {
  main: '#field',
  error: '#plot-error canvas',
  input: '#plot-input canvas',
  gain: '#plot-gain canvas',
};

export async function inkAll(page) {
  const out = {};
  for (const [name, sel] of Object.entries(PLOTS)) out[name] = await canvasInk(page, sel);
  return out;
}

export async function openDashboard(page, server) {
  await page.goto(`${server.url}/?token=${TOKEN}`);
  await page.waitForSelector('#presets button');
  await page.waitForFunction(() => document.querySelectorAll('#f-x-curve option').length > 1);
}

// Plot path at `rate` (the rate select's value) and waits for the run it starts: a session other
// than the one shown before. Returns its id.
export async function plotRun(page, rate) {
  await page.selectOption('#rate', String(rate));
  const before = await page.evaluate(() => window.ddrive.run.id);
  await page.click('#plot-btn');
  await page.waitForFunction((id) => window.ddrive.run.id !== null && window.ddrive.run.id !== id, before);
  return page.evaluate(() => window.ddrive.run.id);
}

// A job's progress bar in the table row `rowSelector`, sampled every `every` ms until the row's
// state is done or failed, or `timeout` ms from `t0` have passed. Returns the bar's values, with
// the last state seen as `.state`.
export async function sampleJobBar(page, rowSelector, { t0 = Date.now(), timeout, every }) {
  const samples = [];
  for (;;) {
    const s = await page.evaluate((sel) => {
      const tr = document.querySelector(sel);
      return { value: tr.querySelector('progress').value, state: tr.dataset.state };
    }, rowSelector);
    samples.push(s.value);
    if (s.state === 'done' || s.state === 'failed' || Date.now() - t0 > timeout) { samples.state = s.state; break; }
    await page.waitForTimeout(every);
  }
  return samples;
}

// Checks exactly those checkboxes of #`box` whose labels are in `names`.
export async function checkOnly(page, box, names) {
  for (const el of await page.$$(`#${box} input[type=checkbox]`)) {
    const label = await el.evaluate((input) => input.labels[0].textContent);
    if ((await el.isChecked()) !== names.includes(label)) await el.click();
  }
}

// The figures the perf tests report of a sample of window.ddrivePerf (its stop()'s answer).
export function frameFigures(stats) {
  return {
    animation_frames: stats.frames,
    median_ms: +stats.median_ms.toFixed(3), p95_ms: +stats.p95_ms.toFixed(3), max_ms: +stats.max_ms.toFixed(3),
    median_messages_ms: +stats.median_messages_ms.toFixed(3), median_draw_ms: +stats.median_draw_ms.toFixed(3),
    long_tasks: stats.long_tasks, max_long_task_ms: +stats.max_long_task_ms.toFixed(1),
    // Frames over 50 ms and how much of each was script (the rest is style, layout, paint
    // and time the page did not get the CPU).
    long_animation_frames: stats.long_frames.length,
    max_script_in_long_frame_ms: +Math.max(0, ...stats.long_frames.map((f) => f.script)).toFixed(1),
  };
}

export function runState(page) { return page.evaluate(() => window.ddrive.run.state); }

export async function waitState(page, states, timeout = 60000) {
  await page.waitForFunction((s) => s.includes(window.ddrive.run.state), states, { timeout, polling: 50 });
}

// Waits until the page holds still and has drawn it: no check of the form waiting or under way
// (its answer moves the main plot's preview and fit) and nothing left to draw (no animation
// frame asked for, no time plot behind its frames: a frame's budget leaves some plots to the
// next ones, so two frames are not enough). Call it once the state to read is in the page
// (after waiting for that state): it does not know of a fetch the page has yet to answer. Not
// during a live run, whose frames keep coming.
export async function settled(page, timeout = 30000) {
  await page.waitForFunction(() => window.ddrive.check.idle && window.ddrive.drawn(), null, { timeout });
}

export async function screenshot(page, name) {
  fs.mkdirSync(artifacts, { recursive: true });
  const file = path.join(artifacts, `${name}.png`);
  await page.screenshot({ path: file });
  return file;
}

// Minimal CSV parsing (no quoted fields in frames).
export function parseCsv(text) {
  const lines = text.trim().split(/\r?\n/);
  const header = lines[0].split(',');
  return { header, rows: lines.slice(1).map((line) => line.split(',')) };
}

// The set-up most test files share: a server (with `emulate` emulated robots) and a browser on
// the dashboard, started before the file's tests and stopped after them. `ready` receives
// {server, browser, page} once they are up; the returned object holds `skip` (a reason, or
// false).
export function dashboardFixture({ emulate = 0, viewport } = {}, ready = () => {}) {
  const missing = requirements();
  const fixture = { skip: missing.length ? `missing ${missing.join(', ')}` : false, server: null, browser: null, page: null };
  before(async () => {
    if (fixture.skip) return;
    fixture.server = await startServer({ emulate });
    fixture.browser = await launchBrowser(viewport);
    fixture.page = fixture.browser.page;
    await openDashboard(fixture.page, fixture.server);
    ready(fixture);
  });
  after(async () => {
    await fixture.browser?.close();
    await fixture.server?.stop();
  });
  return fixture;
}

// A robot of the test's own on the robot bridge (api/robot-protocol.md): HELLO, then an ENC
// line every 20 ms with encoder ticks of wheels that follow the commands (the report's motors:
// slope 13, deadband 100), acknowledging the last CMD that arrived at least `ackDelay` ms ago
// (so the server measures that command latency). close() drops the link.
export function fakeRobot(port, id, { ackDelay = 0 } = {}) {
  const TICKS = 1440;
  let ackDelayMs = ackDelay;
  const socket = net.connect(port, '127.0.0.1');
  socket.setNoDelay(true);
  const pending = [];  // [arrived ms, seq, left, right]
  let applied = null;
  let buffer = '';
  const ticks = [0, 0];
  const t0 = Date.now();
  const speed = (n) => (Math.abs(n) <= 100 ? 0 : Math.sign(n) * (Math.abs(n) - 100) / 13);  // [rad/s]
  socket.on('data', (chunk) => {
    buffer += chunk.toString();
    let nl;
    while ((nl = buffer.indexOf('\n')) >= 0) {
      const line = buffer.slice(0, nl).trim();
      buffer = buffer.slice(nl + 1);
      const m = line.match(/^CMD (\d+) (-?\d+) (-?\d+)$/);
      if (m) pending.push([Date.now(), Number(m[1]), Number(m[2]), Number(m[3])]);
    }
  });
  socket.on('error', () => {});
  const connected = new Promise((resolve) => socket.once('connect', () => {
    socket.write(`HELLO ${id} ${TICKS}\n`);
    resolve();
  }));
  let last = Date.now();
  const timer = setInterval(() => {
    const now = Date.now();
    while (pending.length && now - pending[0][0] >= ackDelayMs) applied = pending.shift();
    const dt = (now - last) / 1000;
    last = now;
    if (applied) {
      ticks[0] += (speed(applied[2]) * dt * TICKS) / (2 * Math.PI);
      ticks[1] += (speed(applied[3]) * dt * TICKS) / (2 * Math.PI);
    }
    const seq = applied ? ` ${applied[1]}` : '';
    if (!socket.destroyed) socket.write(`ENC ${now - t0} ${Math.round(ticks[0])} ${Math.round(ticks[1])}${seq}\n`);
  }, 20);
  return {
    connected,
    setAckDelay(ms) { ackDelayMs = ms; },
    close() { clearInterval(timer); socket.destroy(); },
  };
}

// Runs axe-core (web/node_modules/axe-core) on the page: the WCAG 2.1 A and AA violations,
// each as "rule: target, ...".
export async function axeViolations(page) {
  const loaded = await page.evaluate(() => typeof window.axe !== 'undefined');
  if (!loaded) await page.addScriptTag({ path: path.join(webDir, 'node_modules', 'axe-core', 'axe.min.js') });
  const result = await page.evaluate(() => window.axe.run(document, {
    runOnly: { type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa'] },
  }));
  return result.violations.map((v) => `${v.id}: ${v.nodes.map((n) => n.target.join(' ')).join(', ')}`);
}
