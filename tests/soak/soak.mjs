// The soak and fault harness: the real ddrive-server, driven for a given time by a fleet of
// emulated robots on looping routes, WebSocket clients on session streams and on the fleet
// stream (one of them a slow reader), REST clients creating, running, reading and deleting
// simulated sessions, and now and then a compare job; with faults drawn from a seed. It checks
// the criteria below and prints a JSON report; the exit status is 1 when one fails.
//
//   node tests/soak/soak.mjs MINUTES [--robots N] [--streams M] [--seed S] [--build DIR]
//                                    [--out DIR] [--warmup S] [--fault-every S] [--lap S]
//                                    [--server-kills K] [--gate CRITERION,...]
//
// --gate names the criteria the exit status depends on (default all); the report has them all.
//
// Criteria (each a key of the report's `criteria`):
//   no_crash     no process exits but the ones killed on purpose; no sanitizer report; the
//                server exits 0 on SIGTERM at the end.
//   rss          after each start's warm-up, in each 10-minute window (or the rest of that
//                start, at least 2 minutes): RSS's level (the median of the last minute's
//                samples) within +-10 % of the window's first minute's, all along.
//   streams      healthy streams (every session stream but the slow reader's): p99 frame
//                lateness <= 20 ms and no frame lost. Lateness as in stream_load.cc: arrival -
//                (t0 + step * dt), t0 the earliest (arrival - step * dt) of the stretch of
//                steps without a pause. The simulated sessions' streams come from a native
//                client (ddrive-stream-loop, outside the restart windows); the robot
//                sessions' streams, read here, count for the lost frames.
//   fault_stop   every robot fault (stopped, killed, muted encoders, the software stop, the
//                server killed) is answered by CMD 0 0 reaching the robot within 0.5 s, or
//                the robot stops by itself (its watchdog, or its link lost); its session ends
//                faulted with a `fault` naming the cause (stopped by the software stop).
//   readmission  every robot gets its first command (0 0) within 2 s after its link returns
//                (a restarted emulator) or the server is ready again.
//   persistence  after every server kill PRAGMA integrity_check is ok, and every run seen
//                to end before the kill is listed by GET /api/v1/runs after the restart.
//   bindings     no session bound to a robot that does not name it back, no robot naming a
//                session that does not exist (twice in a row, 2 s apart, to rule out races).
//   rest         every answer a status api/openapi.yaml declares for the operation; no 5xx and
//                no failed connection outside the server's restart windows.
//   robot_faults the malformed flood and the wrong key leave the robot's link and its run
//                alone; the wrong key gets ERR auth.

import { spawn, execFile } from 'node:child_process';
import { promisify } from 'node:util';
import crypto from 'node:crypto';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import readline from 'node:readline';
import { createRequire } from 'node:module';
import { monitorEventLoopDelay } from 'node:perf_hooks';
import { fileURLToPath } from 'node:url';
import { drawRss } from './rss_svg.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '..', '..');
const webRequire = createRequire(path.join(repo, 'web', 'package.json'));
let WebSocket;
let YAML;
try {
  WebSocket = webRequire('ws');
  YAML = webRequire('yaml');
} catch {
  console.error('soak: web/node_modules lacks ws and yaml (npm ci in web/): skipped');
  process.exit(77);
}

// ---- options -----------------------------------------------------------------------------

function parseOptions(argv) {
  const o = {
    minutes: NaN, robots: 20, streams: 50, seed: 1, build: path.join(repo, 'build', 'release'),
    out: '', warmup: NaN, faultEvery: 6, lap: 20, serverKills: 1, restClients: 2, gate: '',
    faults: '',
  };
  const names = { '--robots': 'robots', '--streams': 'streams', '--seed': 'seed', '--build': 'build',
    '--out': 'out', '--warmup': 'warmup', '--fault-every': 'faultEvery', '--lap': 'lap',
    '--server-kills': 'serverKills', '--rest-clients': 'restClients', '--gate': 'gate', '--faults': 'faults' };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (names[a]) {
      const v = argv[++i];
      o[names[a]] = ['build', 'out', 'gate', 'faults'].includes(names[a]) ? v : Number(v);
    } else if (!a.startsWith('-') && Number.isNaN(o.minutes)) {
      o.minutes = Number(a);
    } else {
      throw new Error(`unknown argument ${a}`);
    }
  }
  if (!(o.minutes > 0)) throw new Error('usage: soak.mjs MINUTES [options] (see the header)');
  if (!(o.robots >= 1) || !(o.streams >= 0) || !(o.serverKills >= 1)) throw new Error('bad counts');
  const total = o.minutes * 60;
  if (Number.isNaN(o.warmup)) o.warmup = Math.min(60, Math.max(20, total * 0.15));
  if (!o.out) o.out = fs.mkdtempSync(path.join(os.tmpdir(), 'ddrive-soak-'));
  fs.mkdirSync(o.out, { recursive: true });
  return o;
}

const options = parseOptions(process.argv.slice(2));
const SERVER_BIN = process.env.DDRIVE_SERVER_BIN || path.join(options.build, 'server', 'ddrive-server');
const ROBOT_BIN = process.env.DDRIVE_ROBOT_BIN || path.join(options.build, 'server', 'robot_emulator', 'ddrive-robot');
const STREAM_LOOP_BIN = process.env.DDRIVE_STREAM_LOOP_BIN || path.join(options.build, 'tests', 'bench', 'server', 'ddrive-stream-loop');
for (const bin of [SERVER_BIN, ROBOT_BIN, STREAM_LOOP_BIN]) {
  if (!fs.existsSync(bin)) {
    console.error(`soak: ${bin} not built`);
    process.exit(2);
  }
}

// ---- clocks, randomness ------------------------------------------------------------------

// [ms] on CLOCK_MONOTONIC, the clock of ddrive-robot --trace.
const mono = () => Number(process.hrtime.bigint()) / 1e6;
const T0 = mono();
const rel = (ms) => Math.round((ms - T0)) / 1000;  // [s] since the start
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

// mulberry32: a small, seedable generator; every fault is drawn from it.
function generator(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
const random = generator(options.seed);
const faultRandom = generator(options.seed * 2654435761);

async function until(condition, timeout, step = 50) {
  const end = mono() + timeout;
  while (mono() < end) {
    if (condition()) return true;
    await sleep(step);
  }
  return condition();
}

async function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

// ---- what the report collects ------------------------------------------------------------

// This process's scheduling policy (its children's): under SCHED_IDLE every other runnable
// thread on the machine goes first, and the timing criteria measure the machine, not the server.
// With autogroups on, the machine's CPU is shared between sessions (autogroups) first: another
// session's SCHED_IDLE work takes its group's share from this one, whatever this one's policy.
function schedulingPolicy() {
  const read = (file) => { try { return fs.readFileSync(file, 'utf8').trim(); } catch { return null; } };
  const stat = read('/proc/self/stat');
  const policy = stat ? Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[38]) : NaN;
  return { policy: { 0: 'SCHED_OTHER', 1: 'SCHED_FIFO', 2: 'SCHED_RR', 3: 'SCHED_BATCH', 5: 'SCHED_IDLE' }[policy] ?? 'unknown',
    autogroups: read('/proc/sys/kernel/sched_autogroup_enabled') === '1', autogroup: read('/proc/self/autogroup') };
}

const TOKEN = crypto.randomBytes(16).toString('hex');
const report = {
  seed: options.seed, minutes: options.minutes, robots: options.robots, streams: options.streams,
  warmup_s: options.warmup, load_average_start: os.loadavg().map((x) => +x.toFixed(2)),
  out: options.out, faults: [], criteria: {}, scheduling: schedulingPolicy(),
};
const crashes = [];           // unexpected exits and sanitizer reports
const restartWindows = [];    // [from, to] [ms]; `to` is Infinity while the server is down
const faultResults = [];      // fault_stop entries
const admissions = [];        // readmission entries
const persistence = [];       // one per server kill
const bindingViolations = [];
const robotFaultChecks = [];  // malformed and wrong key
const unprovoked = [];        // robot runs that ended faulted with no fault injected on them
let unprovokedCount = 0;      // all of them (the list keeps the first 50)
const rest = { requests: 0, by_status: {}, undocumented: [], errors_outside_restart: [] };
let stopping = false;         // the load winds down
let estopEngaged = false;
const eventLoop = monitorEventLoopDelay({ resolution: 10 });
eventLoop.enable();

const inRestartWindow = (t) => restartWindows.some(([from, to]) => t >= from && t <= to);

// ---- the spec's statuses -----------------------------------------------------------------

const spec = YAML.parse(fs.readFileSync(path.join(repo, 'api', 'openapi.yaml'), 'utf8'));
const specRoutes = Object.entries(spec.paths).map(([template, item]) => ({
  template,
  re: new RegExp(`^${template.replace(/\{[^}]+\}/g, '[^/]+')}$`),
  statuses: Object.fromEntries(Object.entries(item)
    .filter(([method]) => ['get', 'post', 'put', 'patch', 'delete'].includes(method))
    .map(([method, op]) => [method.toUpperCase(), new Set(Object.keys(op.responses || {}))])),
}));
// ---- the server --------------------------------------------------------------------------

const SANITIZER = /ERROR: (AddressSanitizer|LeakSanitizer|ThreadSanitizer)|runtime error: |WARNING: ThreadSanitizer/;

class Server {
  constructor(dataDir, port, robotPort) {
    this.dataDir = dataDir;
    this.port = port;
    this.robotPort = robotPort;
    this.url = `http://127.0.0.1:${port}`;
    this.epoch = 0;      // one per start
    this.ready = false;
    this.log = '';
    this.starts = [];    // [{epoch, at [ms], ready [ms]}]
  }

  async start() {
    const args = ['--bind', '127.0.0.1', '--port', String(this.port), '--robot-port', String(this.robotPort),
      '--token', TOKEN, '--data-dir', this.dataDir, '--log-level', 'warn', '--threads', '2',
      '--max-runs', '0', '--robot-auth', 'required'];
    const epoch = ++this.epoch;
    const startedAt = mono();
    const child = spawn(SERVER_BIN, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    this.child = child;
    this.expectExit = false;
    let out = '';
    // Each start's output in full beside the report (OUT/server-N.log).
    const logFile = fs.createWriteStream(path.join(options.out, `server-${epoch}.log`));
    const keep = (chunk) => {
      const text = chunk.toString();
      logFile.write(text);
      out += text;
      this.log = (this.log + text).slice(-200000);
      if (SANITIZER.test(text)) crashes.push({ what: 'sanitizer report', at_s: rel(mono()), excerpt: text.slice(0, 2000) });
    };
    child.stdout.on('data', keep);
    child.stderr.on('data', keep);
    this.exited = new Promise((resolve) => child.once('exit', (code, signal) => {
      if (!this.expectExit) {
        crashes.push({ what: 'ddrive-server exited', at_s: rel(mono()), code, signal, log_tail: this.log.slice(-3000) });
      }
      this.ready = false;
      resolve({ code, signal });
    }));
    if (!await until(() => /listening on http:\/\//.test(out) && /robot bridge on/.test(out), 30000)) {
      throw new Error(`ddrive-server did not start:\n${this.log.slice(-3000)}`);
    }
    this.ready = true;
    this.readyAt = mono();
    this.starts.push({ epoch, at: startedAt, ready: this.readyAt });
    return this.readyAt;
  }

  pid() { return this.child?.pid; }

  async kill() {
    this.expectExit = true;
    this.ready = false;
    this.child.kill('SIGKILL');
    await this.exited;
  }

  // SIGTERM: the exit status, or null when it had to be killed after 20 s.
  async stop() {
    this.expectExit = true;
    this.child.kill('SIGTERM');
    const timer = setTimeout(() => this.child.kill('SIGKILL'), 20000);
    const result = await this.exited;
    clearTimeout(timer);
    return result;
  }
}

// ---- REST --------------------------------------------------------------------------------

let server;
const robots = [];

async function call(method, target, body, { accept, timeout = 15000 } = {}) {
  const started = mono();
  const headers = { Authorization: `Bearer ${TOKEN}` };
  if (accept) headers.Accept = accept;
  let payload;
  if (body !== undefined) {
    headers['Content-Type'] = 'application/json';
    payload = JSON.stringify(body);
  }
  let status = 0;
  let text = '';
  let error;
  try {
    const response = await fetch(server.url + target, { method, headers, body: payload, signal: AbortSignal.timeout(timeout) });
    status = response.status;
    text = await response.text();
  } catch (e) {
    error = e.cause?.code || e.name || String(e);
  }
  const ended = mono();
  ++rest.requests;
  rest.by_status[status] = (rest.by_status[status] || 0) + 1;
  const p = target.split('?')[0];
  const route = specRoutes.find((r) => r.re.test(p));
  const template = route?.template ?? p;
  if (status !== 0) {
    const declared = route?.statuses[method];
    if (!declared || !(declared.has(String(status)) || declared.has('default'))) {
      if (rest.undocumented.length < 50) rest.undocumented.push({ at_s: rel(started), method, route: template, status, body: text.slice(0, 300) });
    }
  }
  if ((status === 0 || status >= 500) && !inRestartWindow(started) && !inRestartWindow(ended) && !stopping) {
    if (rest.errors_outside_restart.length < 50) {
      rest.errors_outside_restart.push({ at_s: rel(started), method, route: template, status, error, body: text.slice(0, 300) });
    }
  }
  let json;
  try { json = text ? JSON.parse(text) : undefined; } catch { json = undefined; }
  return { status, json, text };
}

// ---- robots ------------------------------------------------------------------------------

class RobotProcess {
  constructor(index, id, key) {
    this.index = index;
    this.id = id;
    this.key = key;
    this.connected = false;
    this.watchers = new Set();
    this.session = null;       // the session driving it
    this.lastMoving = 0;       // [ms] the last moving command's arrival
    this.lastZero = 0;         // [ms] the last 0 0's arrival
    this.faulted = false;      // a fault is being injected or recovered from
    this.disconnects = 0;
    this.spawns = 0;
  }

  spawn() {
    const args = ['--id', this.id, '--key', this.key, '--port', String(server.robotPort), '--trace',
      '--control-stdin', '--reconnect-ms', '300', '--seed', String(this.index + 1)];
    const child = spawn(ROBOT_BIN, args, { stdio: ['pipe', 'pipe', 'pipe'] });
    this.child = child;
    this.expectExit = false;
    this.connected = false;
    ++this.spawns;
    this.spawnedAt = mono();
    readline.createInterface({ input: child.stdout }).on('line', (line) => this.onLine(line));
    let err = '';
    child.stderr.on('data', (c) => {
      const text = c.toString();
      err = (err + text).slice(-4000);
      if (SANITIZER.test(text)) crashes.push({ what: `sanitizer report in ${this.id}`, at_s: rel(mono()), excerpt: text.slice(0, 2000) });
    });
    child.stdin.on('error', () => {});
    this.exited = new Promise((resolve) => child.once('exit', (code, signal) => {
      this.connected = false;
      if (!this.expectExit) crashes.push({ what: `ddrive-robot ${this.id} exited`, at_s: rel(mono()), code, signal, stderr: err });
      resolve({ code, signal });
    }));
  }

  onLine(line) {
    const f = line.split(' ');
    const at = Number(f[0]);
    const event = f[2];
    if (event === 'cmd') {
      const left = Number(f[4]);
      const right = Number(f[5]);
      const zero = left === 0 && right === 0;
      const seq = Number(f[3]);
      if (zero) this.lastZero = at;
      else this.lastMoving = at;
      this.lastCmd = { seq, at };
      for (const w of this.watchers) {
        if (w.minSeq !== undefined ? seq <= w.minSeq : at < w.since) continue;
        if (w.kind === 'admit') w.done({ how: 'cmd', after_ms: at - w.from, first: `${left} ${right}` });
        else if (w.kind.startsWith('zero') && zero) w.done({ how: 'cmd 0 0', after_ms: at - w.from, seq });
      }
    } else if (event === 'stopped') {
      for (const w of this.watchers) {
        if (w.kind === 'zero' && at >= w.since && (f[3] === 'watchdog' || f[3] === 'link-lost')) {
          w.done({ how: f[3], after_ms: at - w.from });
        }
      }
    } else if (event === 'connected') {
      this.connected = true;
    } else if (event === 'disconnected') {
      this.connected = false;
      ++this.disconnects;
    } else if (event === 'malformed') {
      this.malformedSent = Number(f[3]);
    } else if (event === 'muted') {
      this.mutedAt = at;  // when the encoders went silent, on the robot's own thread
    }
  }

  // The first `kind` event at or after `since` [ms]: {how, after_ms (from `from`)}, or null
  // after `timeout`. Kinds: 'admit' (a command), 'zero' (CMD 0 0, or the robot stopping by
  // itself: its watchdog, its link lost), 'zero-cmd' (CMD 0 0 only).
  // With `minSeq`, commands count by their seq (> minSeq) instead of their time.
  watch(kind, since, timeout, from = since, minSeq = undefined) {
    return new Promise((resolve) => {
      const w = { kind, since, from, minSeq };
      // The verdict is the trace's stamps (after_ms), so the watch may end late: a second timer
      // lets the lines that came while this event loop was held (they wait behind the timers
      // already due) be read first, not judged missing.
      const timer = setTimeout(() => setTimeout(() => {
        if (!this.watchers.has(w)) return;
        this.watchers.delete(w);
        resolve(null);
      }, 250), timeout);
      w.done = (result) => { clearTimeout(timer); this.watchers.delete(w); resolve(result); };
      this.watchers.add(w);
    });
  }

  control(line) { this.child.stdin.write(`${line}\n`); }
  signal(name) { this.child.kill(name); }

  async kill() {
    this.expectExit = true;
    this.child.kill('SIGKILL');
    await this.exited;
  }

  async stop() {
    this.expectExit = true;
    this.child.kill('SIGCONT');
    this.child.kill('SIGTERM');
    const timer = setTimeout(() => this.child.kill('SIGKILL'), 5000);
    await this.exited;
    clearTimeout(timer);
  }

  // A command that moves it in the last 200 ms, and no 0 0 since: a robot whose run has just
  // ended (its 0 0 came) is stopped already, and a fault after it has no stop to show.
  moving() { return mono() - this.lastMoving < 200 && !(this.lastZero > this.lastMoving); }
}

// ---- streams -----------------------------------------------------------------------------

// Lateness histogram in 0.1 ms bins up to 2 s (the last bin holds the rest).
const BIN = 0.1;
const lateness = new Uint32Array(20001);
const streamTotals = { frames: 0, lost: 0, stretches: 0, slow_frames: 0, slow_lost: 0, slow_disconnects: 0, fleet_messages: 0, fleet_max_gap_ms: 0 };

function percentile(p) {
  let total = 0;
  for (const n of lateness) total += n;
  if (!total) return null;
  let seen = 0;
  const want = p * total;
  for (let i = 0; i < lateness.length; ++i) {
    seen += lateness[i];
    if (seen >= want) return +(i * BIN).toFixed(1);
  }
  return null;
}

class StreamClient {
  // kind: 'session' (healthy), 'slow' (a session stream read in bursts) or 'fleet'.
  constructor(kind, target) {
    this.kind = kind;
    this.target = target;
    this.session = /\/sessions\/([^/]+)\/stream/.exec(target)?.[1];
    this.closed = false;
    this.stretch = null;
    this.connect();
  }

  connect() {
    const sep = this.target.includes('?') ? '&' : '?';
    const ws = new WebSocket(`ws://127.0.0.1:${server.port}${this.target}${sep}token=${TOKEN}`, { perMessageDeflate: false });
    this.ws = ws;
    ws.on('message', (data) => this.onMessage(data.toString()));
    ws.on('error', () => {});
    ws.on('close', () => {
      this.end();
      if (this.kind === 'slow' && !this.closed) ++streamTotals.slow_disconnects;
      // A session stream ends with its session; the fleet stream comes back after a restart.
      if (this.kind === 'fleet' && !this.closed && !stopping) setTimeout(() => this.connect(), 500);
    });
    if (this.kind === 'slow') this.burst();
  }

  // Reads for 1 s, then stops reading for 4 s: the server's queue fills (64 frames at 20 Hz
  // is 3.2 s), drops the oldest frames, and stays under the 5 s stuck timeout.
  async burst() {
    while (!this.closed && this.ws.readyState <= 1) {
      await sleep(1000);
      this.ws._socket?.pause();
      await sleep(4000);
      this.ws._socket?.resume();
    }
  }

  onMessage(text) {
    const at = mono();
    if (this.kind === 'fleet') {
      ++streamTotals.fleet_messages;
      if (text.startsWith('{"type":"fleet')) {
        if (this.lastSummary && !inRestartWindow(at) && !estopEngaged) {
          streamTotals.fleet_max_gap_ms = Math.max(streamTotals.fleet_max_gap_ms, at - this.lastSummary);
        }
        this.lastSummary = at;
      }
      return;
    }
    if (text.startsWith('{"type":"frame"')) {
      const step = Number(/"step":(\d+)/.exec(text)?.[1]);
      if (!this.stretch) this.stretch = { next: step, arrivals: [], lost: 0 };
      const s = this.stretch;
      if (step > s.next) s.lost += step - s.next;
      s.next = step + 1;
      s.arrivals.push(step, at);
      return;
    }
    let message;
    try { message = JSON.parse(text); } catch { return; }
    if (message.type === 'hello') {
      this.end();
      const frames = message.frames || [];
      this.dt = message.session?.config?.dt ?? message.config?.dt ?? 0.05;
      const next = frames.length ? frames[frames.length - 1].step + 1 : 0;
      this.stretch = { next, arrivals: [], lost: 0 };
    } else if (message.type === 'state') {
      // A pause, a stop or the end: the next frames (after a resume) have a new anchor.
      if (message.state !== 'running') this.end();
      if (this.session && sessionStates.has(this.session)) {
        sessionStates.set(this.session, { ...sessionStates.get(this.session), state: message.state, fault: message.fault ?? message.metrics?.fault ?? null });
      }
      else if (!this.stretch) this.stretch = null;
    } else if (message.type === 'deleted') {
      this.end();
    }
  }

  end() {
    const s = this.stretch;
    this.stretch = null;
    if (!s || !s.arrivals.length) return;
    const dt = (this.dt ?? 0.05) * 1000;
    if (this.kind === 'slow') {
      streamTotals.slow_frames += s.arrivals.length / 2;
      streamTotals.slow_lost += s.lost;
      return;
    }
    let t0 = Infinity;
    for (let i = 0; i < s.arrivals.length; i += 2) t0 = Math.min(t0, s.arrivals[i + 1] - s.arrivals[i] * dt);
    for (let i = 0; i < s.arrivals.length; i += 2) {
      const late = s.arrivals[i + 1] - (t0 + s.arrivals[i] * dt);
      ++lateness[Math.min(lateness.length - 1, Math.round(late / BIN))];
    }
    streamTotals.frames += s.arrivals.length / 2;
    streamTotals.lost += s.lost;
    ++streamTotals.stretches;
    if (s.lost && streamTotals.lost_examples === undefined) streamTotals.lost_examples = [];
    if (s.lost && streamTotals.lost_examples.length < 10) streamTotals.lost_examples.push({ target: this.target, lost: s.lost, at_s: rel(mono()) });
  }

  close() {
    this.closed = true;
    this.end();
    try { this.ws.terminate(); } catch { /* gone */ }
  }
}

// The simulated sessions' streams, looping at 1x, from a native process of their own
// (ddrive-stream-loop): their lateness is the server's, not this event loop's. It reports each
// run's end (`end ID STATE T_MS`, the persistence check's), and at `stop` its figures.
class NativeStreams {
  constructor(sessions) {
    this.sessions = sessions;
    this.report = null;
    if (!sessions) return;
    const child = spawn(STREAM_LOOP_BIN, ['--port', String(server.port), '--token', TOKEN, '--sessions', String(sessions), '--threads', '2'],
      { stdio: ['pipe', 'pipe', 'pipe'] });
    this.child = child;
    this.expectExit = false;
    readline.createInterface({ input: child.stdout }).on('line', (line) => {
      if (line.startsWith('end ')) {
        const [, id, , at] = line.split(' ');
        sawEnd(id, Number(at));
      } else if (line.startsWith('report ')) {
        this.report = JSON.parse(line.slice(7));
      }
    });
    let err = '';
    child.stderr.on('data', (c) => {
      const text = c.toString();
      err = (err + text).slice(-4000);
      if (SANITIZER.test(text)) crashes.push({ what: 'sanitizer report in ddrive-stream-loop', at_s: rel(mono()), excerpt: text.slice(0, 2000) });
    });
    child.stdin.on('error', () => {});
    this.exited = new Promise((resolve) => child.once('exit', (code, signal) => {
      if (!this.expectExit || code !== 0) crashes.push({ what: 'ddrive-stream-loop exited', at_s: rel(mono()), code, signal, stderr: err });
      resolve();
    }));
  }

  // A restart window opens (frames from now on are counted apart) or closes.
  window(open) { this.child?.stdin.write(open ? 'window-open\n' : 'window-close\n'); }

  async stop() {
    if (!this.child) return;
    this.expectExit = true;
    this.child.stdin.end('stop\n');
    const timer = setTimeout(() => this.child.kill('SIGKILL'), 30000);
    await this.exited;
    clearTimeout(timer);
  }
}
let nativeStreams = null;

// ---- the load ----------------------------------------------------------------------------

// Runs are recorded as they go: after a kill at most the last second of frames may be missing
// (the recorder's bound, server/README.md), so a run begun and ended within that second may be missing
// whole. A run must be listed when it ended before the kill and began at least this long before.
const LOSS_BOUND_MS = 1000;
const finishedSeen = new Map();  // session id -> runs seen to end: [{start, end}] [ms, mono()]
// `start`: when its start was answered, no earlier than the run began (-Infinity when not known:
// such a run is always required).
const sawEnd = (id, end, start = -Infinity) => {
  const list = finishedSeen.get(id) || [];
  list.push({ start, end });
  finishedSeen.set(id, list);
};

// A looping route: a circle of 0.5 m at 0.2 m/s, one lap's worth of `duration` per run.
function robotConfig() {
  return {
    mode: 'trajectory', dt: 0.05, duration: options.lap,
    initial_pose: { x: 0.5, y: 0, theta: 1.5708 },
    trajectory: { x: { curve: 'cos', amplitude: 0.5, frequency: 0.4 }, y: { curve: 'sin', amplitude: 0.5, frequency: 0.4 } },
  };
}

// The state of a session as its stream or the last list said.
const sessionStates = new Map();

async function waitForEnd(id, epoch, timeout) {
  const end = mono() + timeout;
  while (mono() < end && !stopping && server.epoch === epoch) {
    const s = sessionStates.get(id);
    if (s && s.state !== 'running' && s.state !== 'created') return s;
    await sleep(100);
  }
  return null;
}

// One robot's driver: a session per lap (create, bind, stream, start, end, delete).
async function driveRobot(robot) {
  while (!stopping) {
    if (!server.ready || !robot.connected || robot.faulted || estopEngaged) {
      await sleep(200);
      continue;
    }
    const epoch = server.epoch;
    const created = await call('POST', '/api/v1/sessions', robotConfig());
    if (created.status !== 201) { await sleep(500); continue; }
    const id = created.json.id;
    const bound = await call('POST', `/api/v1/sessions/${id}/bind`, { robot: robot.id });
    if (bound.status !== 200) {
      await call('DELETE', `/api/v1/sessions/${id}`);
      await sleep(500);
      continue;
    }
    const stream = new StreamClient('session', `/api/v1/sessions/${id}/stream`);
    robot.session = id;
    sessionStates.set(id, { state: 'created' });
    const started = await call('POST', `/api/v1/sessions/${id}/start`, {});
    if (started.status === 200) {
      const startedAt = mono();
      sessionStates.set(id, { state: 'running', lapEnd: startedAt + options.lap * 1000 });
      const ended = await waitForEnd(id, epoch, options.lap * 1000 + 10000);
      if (ended) {
        sawEnd(id, mono(), startedAt);
        const got = await call('GET', `/api/v1/sessions/${id}`);
        robot.lastEnd = { id, state: got.json?.state ?? ended.state, fault: got.json?.fault ?? ended.fault ?? null, at: mono() };
        // A run faulted while nothing was done to its robot, the fleet or the server.
        if (robot.lastEnd.state === 'faulted' && !robot.faulted && !estopEngaged && server.ready &&
            !inRestartWindow(mono())) {
          ++unprovokedCount;
          if (unprovoked.length < 50) unprovoked.push({ at_s: rel(mono()), robot: robot.id, session: id, fault: robot.lastEnd.fault });
        }
      }
    }
    await sleep(300);  // the stream's last messages
    stream.close();
    if (server.epoch === epoch) await call('DELETE', `/api/v1/sessions/${id}`);
    sessionStates.delete(id);
    robot.session = null;
  }
}

// The slow reader's simulated session, on a loop at 1x: reset and start.
async function simulatedLoop(kind, index) {
  while (!stopping) {
    if (!server.ready) { await sleep(200); continue; }
    const epoch = server.epoch;
    const config = { duration: 10 + (index % 5) * 2, plant: index % 3 === 0 ? { motor_lag: 0.05, seed: index } : undefined };
    const created = await call('POST', '/api/v1/sessions', config);
    if (created.status !== 201) { await sleep(500); continue; }
    const id = created.json.id;
    const stream = new StreamClient(kind, `/api/v1/sessions/${id}/stream`);
    await sleep(100 + (index * 37) % 1000);  // phases spread over the steps
    while (!stopping && server.epoch === epoch) {
      if (estopEngaged) { await sleep(200); continue; }
      const started = await call('POST', `/api/v1/sessions/${id}/start`, {});
      if (started.status === 404 || started.status === 0) break;
      if (started.status !== 200) { await sleep(300); continue; }
      const startedAt = mono();
      sessionStates.set(id, { state: 'running' });
      const ended = await waitForEnd(id, epoch, 60000);
      if (!ended) break;
      sawEnd(id, mono(), startedAt);
      const reset = await call('POST', `/api/v1/sessions/${id}/reset`);
      if (reset.status !== 200) break;
      sessionStates.set(id, { state: 'created' });
    }
    stream.close();
    if (server.epoch === epoch) await call('DELETE', `/api/v1/sessions/${id}`);
    sessionStates.delete(id);
  }
}

const PLANTS = [undefined, { motor_lag: 0.06, latency: 0.05, encoder_ticks: 1440, seed: 3 }];
// REST churn: create, run at max, read (JSON, CSV, frames), delete; and bad requests.
async function restClient(index) {
  const rng = generator(options.seed * 31 + index);
  while (!stopping) {
    if (!server.ready) { await sleep(200); continue; }
    const path = rng() < 0.5;
    const config = path
      ? { mode: 'path', duration: 3 + 4 * rng(), path: { waypoints: [[0, 0], [0.5, 0.3], [1, 0]], speed: 0.3 } }
      : { duration: 2 + 4 * rng(), constraints: { enabled: rng() < 0.5 }, plant: PLANTS[Math.floor(rng() * 2)] };
    const created = await call('POST', '/api/v1/sessions', config);
    if (created.status === 201) {
      const id = created.json.id;
      await call('PATCH', `/api/v1/sessions/${id}`, { tolerance: 0.06 });
      const started = await call('POST', `/api/v1/sessions/${id}/start`, { rate: rng() < 0.7 ? 'max' : 10 });
      if (started.status === 200) {
        const epoch = server.epoch;
        const startedAt = mono();
        for (let i = 0; i < 100; ++i) {
          const got = await call('GET', `/api/v1/sessions/${id}`);
          if (got.status !== 200 || server.epoch !== epoch) break;
          if (got.json.state !== 'running') {
            sawEnd(id, mono(), startedAt);
            break;
          }
          await sleep(100);
        }
        await call('GET', `/api/v1/sessions/${id}/frames?format=csv`);
        await call('GET', `/api/v1/sessions/${id}/frames?from=0&to=40`);
        await call('GET', `/api/v1/sessions/${id}/frames`, undefined, { accept: 'text/csv' });
      }
      await call('DELETE', `/api/v1/sessions/${id}`);
    }
    const r = rng();
    if (r < 0.15) await call('POST', '/api/v1/sessions', { duration: -1 });            // 422
    else if (r < 0.25) await call('GET', '/api/v1/sessions/no-such-session');          // 404
    else if (r < 0.35) await call('POST', '/api/v1/simulate', { duration: 5 });
    else if (r < 0.45) await call('GET', '/api/v1/robots');
    else if (r < 0.5) await call('GET', '/api/v1/runs?limit=20');
    else if (r < 0.55) await call('GET', '/metrics');
    await sleep(200 + 600 * rng());
  }
}

// Now and then a compare job, followed to its end.
async function compareJobs() {
  const suite = {
    scenarios: [{ name: 'figure-8', config: { duration: 5 } }, { name: 'lab', config: { duration: 5, plant: { motor_lag: 0.05 } } }],
    variants: [{ name: 'report' }, { name: 'Q x10', patch: { lqr: { q: [10, 10, 1] } } }],
    seeds: [1, 2],
  };
  let jobs = 0;
  while (!stopping) {
    await sleep(15000 + 10000 * random());
    if (!server.ready || stopping) continue;
    const posted = await call('POST', '/api/v1/compare/jobs', suite);
    if (posted.status !== 202 && posted.status !== 200 && posted.status !== 201) continue;
    ++jobs;
    const id = posted.json?.id;
    for (let i = 0; id && i < 100 && !stopping; ++i) {
      const got = await call('GET', `/api/v1/compare/jobs/${id}`);
      if (got.status !== 200 || got.json?.state !== 'running') break;
      await sleep(200);
    }
  }
  report.compare_jobs = jobs;
}

// Every 2 s: the sessions' states, and whether sessions and robots name each other.
async function watchBindings() {
  let previous = new Set();
  report.binding_checks = 0;
  while (!stopping) {
    await sleep(2000);
    if (!server.ready || stopping) { previous = new Set(); continue; }
    const epoch = server.epoch;
    const [sessions, robots] = await Promise.all([call('GET', '/api/v1/sessions'), call('GET', '/api/v1/robots')]);
    if (sessions.status !== 200 || robots.status !== 200 || epoch !== server.epoch) continue;
    ++report.binding_checks;
    for (const s of sessions.json.sessions) {
      const known = sessionStates.get(s.id);
      if (known) sessionStates.set(s.id, { ...known, state: s.state, fault: s.fault });
    }
    const byId = new Map(sessions.json.sessions.map((s) => [s.id, s]));
    const robotById = new Map((robots.json.robots || []).map((r) => [r.id, r]));
    const now = new Set();
    for (const r of robotById.values()) {
      if (r.session && !byId.has(r.session)) now.add(`robot ${r.id} claimed by session ${r.session}, which is gone`);
      else if (r.session && byId.get(r.session).robot !== r.id) now.add(`robot ${r.id} claimed by session ${r.session}, bound to ${byId.get(r.session).robot}`);
    }
    for (const s of byId.values()) {
      if (!s.robot || ['finished', 'stopped', 'faulted'].includes(s.state)) continue;
      const r = robotById.get(s.robot);
      if (!r) now.add(`session ${s.id} (${s.state}) bound to robot ${s.robot}, which is not listed`);
      else if (r.session !== s.id) now.add(`session ${s.id} (${s.state}) bound to robot ${s.robot}, which names ${r.session}`);
    }
    for (const v of now) {
      if (previous.has(v) && bindingViolations.length < 50 && !bindingViolations.some((b) => b.what === v)) {
        bindingViolations.push({ at_s: rel(mono()), what: v });
      }
    }
    previous = now;
  }
}

// The server's threads' time on a CPU and waiting for one while runnable, so far [ms]
// (/proc/PID/task/*/schedstat): a server late by its waits was not run, not slow.
function schedstat(pid) {
  let run = 0;
  let wait = 0;
  try {
    for (const tid of fs.readdirSync(`/proc/${pid}/task`)) {
      try {
        const [r, w] = fs.readFileSync(`/proc/${pid}/task/${tid}/schedstat`, 'utf8').split(' ').map(Number);
        run += r;
        wait += w;
      } catch { /* the thread ended */ }
    }
  } catch {
    return {};
  }
  return { run_ms: Math.round(run / 1e6), wait_ms: Math.round(wait / 1e6) };
}

// Per start of the server: its threads' CPU time and runnable wait [s], and the worst second's.
function serverScheduling(samples) {
  const out = { run_s: 0, waited_s: 0, worst_second_wait_ms: 0 };
  for (let i = 1; i < samples.length; ++i) {
    const a = samples[i - 1];
    const b = samples[i];
    if (a.epoch !== b.epoch || a.run_ms === undefined || b.run_ms === undefined) continue;
    out.run_s += (b.run_ms - a.run_ms) / 1000;
    out.waited_s += (b.wait_ms - a.wait_ms) / 1000;
    out.worst_second_wait_ms = Math.max(out.worst_second_wait_ms, (b.wait_ms - a.wait_ms) / Math.max(0.001, b.t - a.t));
  }
  out.run_s = +out.run_s.toFixed(1);
  out.waited_s = +out.waited_s.toFixed(1);
  out.worst_second_wait_ms = Math.round(out.worst_second_wait_ms);
  return out;
}

function sampleRss(samples) {
  const timer = setInterval(() => {
    const pid = server.pid();
    if (!server.ready || !pid) return;
    try {
      const status = fs.readFileSync(`/proc/${pid}/status`, 'utf8');
      const mib = (key) => +(Number(new RegExp(`${key}:\\s+(\\d+)`).exec(status)?.[1]) / 1024).toFixed(2);
      const rss = mib('VmRSS');
      // The anonymous part (the heap) and the file-backed one (the program's pages) apart.
      if (rss) samples.push({ t: rel(mono()), epoch: server.epoch, mib: rss, anon_mib: mib('RssAnon'), file_mib: mib('RssFile'), ...schedstat(pid) });
    } catch { /* exited */ }
  }, 1000);
  return () => clearInterval(timer);
}

// ---- faults ------------------------------------------------------------------------------

function logFault(entry) {
  report.faults.push(entry);
  return entry;
}

// Whether a robot's session runs and moves it, no fault holds it, and its lap has at least
// `left` [ms] to go: a lap that ends by its duration before the server can see a fault ends
// "finished", which says nothing about the fault.
function faultable(r, left) {
  const s = r.session ? sessionStates.get(r.session) : null;
  return !r.faulted && r.connected && r.moving() && s?.state === 'running' &&
    (s.lapEnd === undefined || s.lapEnd - mono() > left);
}

// A robot that can take a fault held `hold` [ms]; from `start` on.
function pickRobot(robots, start, hold = 0) {
  for (let i = 0; i < robots.length; ++i) {
    const r = robots[(start + i) % robots.length];
    if (faultable(r, hold + 1500)) return r;
  }
  return null;
}

// The session's end after a fault, and whether it names the cause.
async function sessionAfterFault(robot, session, pattern, timeout = 4000) {
  await until(() => robot.lastEnd?.id === session, timeout);
  const end = robot.lastEnd?.id === session ? robot.lastEnd : null;
  const state = end?.state ?? 'still running';
  const fault = end?.fault ?? null;
  return { state, fault, ok: state === 'faulted' && pattern.test(fault || '') };
}

async function robotFault(kind, robot, hold) {
  robot.faulted = true;
  const session = robot.session;
  const at = mono();
  const entry = logFault({ at_s: rel(at), kind, robot: robot.id, hold_ms: Math.round(hold) });
  try {
    if (kind === 'stop' || kind === 'mute') {
      // A stopped process runs no watchdog: only the server's 0 0 counts (stamped with its
      // arrival in the socket, read once the process continues).
      const before = robot.lastCmd;
      robot.mutedAt = undefined;
      const zero = kind === 'stop' && before
        ? robot.watch('zero-cmd', at, hold + 3000, at, before.seq)
        : robot.watch('zero', at, hold + 3000);
      if (kind === 'stop') robot.signal('SIGSTOP'); else robot.control('mute');
      const end = sessionAfterFault(robot, session, kind === 'mute' ? /encoder/ : /encoder|link/, hold + 4000);
      await sleep(hold);
      if (kind === 'stop') robot.signal('SIGCONT'); else robot.control('unmute');
      const stopped = await zero;
      if (kind === 'stop' && stopped && before) {
        // The commands that waited in the socket were read at once, with one arrival stamp:
        // the 0 0's own time is the last command read before the stop plus one step per
        // command between them (the server sends one a step, the 0 0 in its step's place).
        stopped.after_ms = before.at + (stopped.seq - before.seq) * 50 - at;
        stopped.how = 'cmd 0 0 (its time from its seq)';
      }
      if (kind === 'mute' && stopped && robot.mutedAt !== undefined) {
        // The fault is the encoders' silence: it begins when the robot reads `mute` on its
        // stdin, which a loaded machine delays. Both figures are kept.
        entry.muted_after_ms = +(robot.mutedAt - at).toFixed(1);
        stopped.after_request_ms = stopped.after_ms;
        stopped.after_ms = +(stopped.after_ms - Math.max(0, entry.muted_after_ms)).toFixed(1);
      }
      const ended = await end;
      faultResults.push({ ...entry, stop: stopped, ok: !!stopped && stopped.after_ms <= 500 && ended.ok, session: ended });
    } else if (kind === 'kill') {
      const zero = robot.watch('zero', at, 2000);
      await robot.kill();
      const ended = sessionAfterFault(robot, session, /link|connected/, 4000);
      // The process is gone: its motors with it (the emulator's last act was to run, so the
      // stop is the process's end itself, as a firmware's reset).
      const stopped = (await zero) ?? { how: 'process killed', after_ms: 0 };
      await sleep(hold);
      robot.spawn();
      const admitted = await robot.watch('admit', robot.spawnedAt, 5000);
      admissions.push({ at_s: rel(robot.spawnedAt), robot: robot.id, after: 'emulator restarted', ...admitted, ok: !!admitted && admitted.after_ms <= 2000 && admitted.first === '0 0' });
      const e = await ended;
      faultResults.push({ ...entry, stop: stopped, ok: e.ok, session: e });
    } else if (kind === 'malformed') {
      const before = await call('GET', `/api/v1/robots/${robot.id}`);
      const disconnects = robot.disconnects;
      robot.malformedSent = 0;
      for (let i = 0; i < 4; ++i) {
        robot.control('malformed 150');
        await sleep(250);
      }
      await sleep(1000);
      const after = await call('GET', `/api/v1/robots/${robot.id}`);
      const counted = (after.json?.link?.malformed ?? 0) - (before.json?.link?.malformed ?? 0);
      const state = robot.lastEnd?.id === session ? robot.lastEnd.state : sessionStates.get(session)?.state;
      robotFaultChecks.push({ ...entry, counted, link_kept: robot.disconnects === disconnects,
        session_state: state ?? 'ended', fault: robot.lastEnd?.id === session ? robot.lastEnd.fault : null, ok: robot.disconnects === disconnects && counted > 0 && state !== 'faulted' });
    }
  } finally {
    robot.faulted = false;
  }
}

// A robot connecting with a wrong key: ERR auth, and the robot with that id keeps its link.
async function wrongKey(robot, spareId) {
  const at = mono();
  const id = robot ? robot.id : spareId;
  const entry = logFault({ at_s: rel(at), kind: 'wrong-key', robot: id });
  const disconnects = robot?.disconnects ?? 0;
  const answer = await new Promise((resolve) => {
    const socket = net.connect(server.robotPort, '127.0.0.1');
    let buffer = '';
    const timer = setTimeout(() => { socket.destroy(); resolve(buffer || 'no answer'); }, 3000);
    socket.on('data', (chunk) => {
      buffer += chunk.toString();
      const challenge = /^CHALLENGE ([0-9a-f]{32})\n/.exec(buffer);
      if (challenge && !socket.sentHello) {
        socket.sentHello = true;
        const key = crypto.randomBytes(32);
        const hmac = crypto.createHmac('sha256', key).update(`${challenge[1]} ${id}`).digest('hex');
        socket.write(`HELLO ${id} 1440 0.0325 0.063 AUTH ${hmac}\n`);
      }
    });
    socket.on('close', () => { clearTimeout(timer); resolve(buffer); });
    socket.on('error', () => {});
  });
  await sleep(300);
  const refused = /(^|\n)ERR auth\n/.test(answer) && !/CMD/.test(answer);
  const kept = robot ? robot.disconnects === disconnects : true;
  robotFaultChecks.push({ ...entry, answer: answer.replace(/[0-9a-f]{32}/, '<nonce>').trim().slice(0, 80), link_kept: kept, ok: refused && kept });
}

async function softwareStop(robots, hold) {
  const at = mono();
  const entry = logFault({ at_s: rel(at), kind: 'estop', hold_ms: Math.round(hold) });
  // The software stop acts at once: a lap with a second to go is stopped, not finished.
  const moving = robots.filter((r) => faultable(r, 1000));
  const watches = moving.map((r) => r.watch('zero', at, 3000));
  const sessions = moving.map((r) => r.session);
  estopEngaged = true;
  const engaged = await call('POST', '/api/v1/estop', { engaged: true });
  const stops = await Promise.all(watches);
  await sleep(hold);
  await until(() => moving.every((r, i) => r.lastEnd?.id === sessions[i]), 2000);
  const states = moving.map((r, i) => (r.lastEnd?.id === sessions[i] ? r.lastEnd.state : 'still running'));
  const faults = moving.map((r, i) => (r.lastEnd?.id === sessions[i] ? r.lastEnd.fault : null));
  entry.released_at_s = rel(mono());
  await call('POST', '/api/v1/estop', { engaged: false });
  estopEngaged = false;
  moving.forEach((r, i) => {
    const stop = stops[i];
    const state = states[i];
    faultResults.push({ ...entry, robot: r.id, stop, session: { state, fault: faults[i] }, ok: engaged.status === 200 && !!stop && stop.after_ms <= 500 && state === 'stopped' });
  });
}

// sqlite3 on the data folder's file, off the event loop (an hour's file takes seconds to
// check, and a synchronous call held every stream's clock that long).
const sqlite3 = promisify(execFile);
async function integrityCheck(dataDir) {
  const files = fs.readdirSync(dataDir).filter((f) => /\.(db|sqlite3?)$/.test(f));
  return Promise.all(files.map(async (file) => {
    try {
      const { stdout } = await sqlite3('sqlite3', ['-readonly', path.join(dataDir, file), 'PRAGMA integrity_check;'], { encoding: 'utf8', timeout: 60000 });
      return { file, result: stdout.trim() };
    } catch (e) {
      return { file, result: `sqlite3 failed: ${String(e.stderr || e.message).trim()}` };
    }
  }));
}

// Runs per session in the file itself, when the REST list cannot hold them all.
async function runsInFile(dataDir) {
  const count = new Map();
  const file = path.join(dataDir, 'ddrive.sqlite3');
  const { stdout } = await sqlite3('sqlite3', ['-readonly', '-separator', ' ', file, 'SELECT session_id, count(*) FROM runs GROUP BY session_id;'], { encoding: 'utf8', timeout: 60000, maxBuffer: 64 << 20 });
  for (const line of stdout.split('\n')) {
    const [id, n] = line.split(' ');
    if (id) count.set(id, Number(n));
  }
  return count;
}

// Every run seen to end before `before` [ms] and begun at least `lossMs` before it, counted per
// session, against GET /api/v1/runs.
async function missingRuns(before, lossMs) {
  // The list holds at most 1000 runs: one list per plant.
  const count = new Map();
  let total = 0;
  let truncated = false;
  for (const plant of ['robot', 'ideal', 'constrained', 'realistic']) {
    const listed = await call('GET', `/api/v1/runs?limit=1000&plant=${plant}`);
    if (listed.status !== 200) return { error: `GET /api/v1/runs: ${listed.status}` };
    for (const r of listed.json.runs) count.set(r.session, (count.get(r.session) || 0) + 1);
    total += listed.json.runs.length;
    truncated ||= listed.json.runs.length >= 1000;
  }
  // More runs than one list holds: count them in the file (the server is down or has just
  // started on it, and a run that ended before the kill is committed there).
  const source = truncated ? 'sqlite file' : 'GET /api/v1/runs';
  if (truncated) {
    try {
      count.clear();
      for (const [id, n] of await runsInFile(server.dataDir)) count.set(id, n);
    } catch (e) {
      return { error: `sqlite3: ${String(e.stderr || e.message).trim()}` };
    }
  }
  let seen = 0;
  let recent = 0;  // ended before `before` but begun within `loss_ms` of it: may be missing
  const missing = [];
  for (const [id, runs] of finishedSeen) {
    const ended = runs.filter((r) => r.end < before);
    const required = ended.filter((r) => r.start <= before - lossMs).length;
    seen += ended.length;
    recent += ended.length - required;
    const have = count.get(id) || 0;
    if (have < required && missing.length < 20) missing.push({ session: id, seen: ended.length, required, listed: have });
  }
  return { seen, recent, loss_ms: lossMs, listed: total, counted_in: source, missing, truncated };
}

async function killServer(robots) {
  const at = mono();
  const entry = logFault({ at_s: rel(at), kind: 'server-kill' });
  const moving = robots.filter((r) => r.moving() && !r.faulted);
  const watches = moving.map((r) => r.watch('zero', at, 2000));
  restartWindows.push([at, Infinity]);
  const window = restartWindows[restartWindows.length - 1];
  nativeStreams?.window(true);
  await server.kill();
  const stops = await Promise.all(watches);
  moving.forEach((r, i) => {
    faultResults.push({ ...entry, robot: r.id, stop: stops[i], ok: !!stops[i] && stops[i].after_ms <= 500 });
  });
  const integrity = await integrityCheck(server.dataDir);
  const robotsSince = mono();
  // Robots dial in again from the server's start on: the watch begins there, the time counts
  // from when it is ready.
  let readyAt = Infinity;
  // The watch lasts until 8 s after the server is ready, however long it took to start (on an
  // hour's file it can take seconds): a fixed 8 s from before the start left a robot admitted
  // 2 s after readiness reported as never admitted.
  const watches2 = robots.filter((r) => !r.faulted).map((r) => ({ robot: r.id, got: r.watch('admit', robotsSince, 120000) }));
  readyAt = await server.start();
  window[1] = readyAt + 3000;
  setTimeout(() => nativeStreams?.window(false), 3000);
  const admitted = await Promise.all(watches2.map(async ({ robot, got }) => {
    const g = await Promise.race([got, sleep(Math.max(0, readyAt + 8000 - mono())).then(() => null)]);
    if (g) g.after_ms = Math.max(0, g.after_ms - (readyAt - robotsSince));
    return { robot, got: g };
  }));
  for (const { robot, got } of admitted) {
    admissions.push({ at_s: rel(readyAt), robot, after: 'server restarted', start_ms: Math.round(readyAt - robotsSince), ...got, ok: !!got && got.after_ms <= 2000 && got.first === '0 0' });
  }
  const runs = await missingRuns(at, LOSS_BOUND_MS);
  persistence.push({ at_s: rel(at), down_ms: Math.round(readyAt - robotsSince), integrity, runs,
    ok: integrity.length > 0 && integrity.every((i) => i.result === 'ok') && !runs.error && runs.missing.length === 0 });
}

async function faultScheduler(robots, spareId, endAt) {
  const total = endAt - mono();
  // The server kills, spread over the middle of the run.
  const kills = [];
  for (let k = 0; k < options.serverKills; ++k) {
    const lo = 0.3 + (0.45 * k) / options.serverKills;
    kills.push(mono() + total * (lo + faultRandom() * 0.45 / options.serverKills));
  }
  // `--faults` draws from fewer kinds (a targeted run); the server kills come whatever it says.
  const kinds = options.faults ? options.faults.split(',') : ['stop', 'kill', 'mute', 'malformed', 'wrong-key', 'estop'];
  const active = new Set();
  const track = (promise) => { active.add(promise); promise.finally(() => active.delete(promise)); };
  while (mono() < endAt - 15000) {
    const gap = options.faultEvery * 1000 * (0.5 + faultRandom());
    const kind = kinds[Math.floor(faultRandom() * kinds.length)];
    const start = Math.floor(faultRandom() * robots.length);
    const hold = 1000 + 2000 * faultRandom();
    await sleep(gap);
    if (stopping || mono() >= endAt - 15000) break;
    if (kills.length && mono() >= kills[0]) {
      kills.shift();
      await Promise.all(active);
      await killServer(robots);
      await sleep(3000);
      continue;
    }
    if (!server.ready) continue;
    if (kind === 'estop') {
      await Promise.all(active);
      await softwareStop(robots, hold);
    } else if (kind === 'wrong-key') {
      track(wrongKey(start % 2 ? pickRobot(robots, start) : null, spareId));
    } else {
      const robot = pickRobot(robots, start, hold);
      if (!robot) { logFault({ at_s: rel(mono()), kind, skipped: 'no robot running' }); continue; }
      track(robotFault(kind, robot, hold));
    }
  }
  await Promise.all(active);
  while (kills.length) {  // a run too short for the schedule still kills the server once
    kills.shift();
    await killServer(robots);
  }
}

// ---- the run -----------------------------------------------------------------------------

async function main() {
  const dataDir = path.join(options.out, 'data');
  fs.mkdirSync(dataDir, { recursive: true });
  server = new Server(dataDir, await freePort(), await freePort());
  await server.start();
  const started = mono();
  const endAt = started + options.minutes * 60000;

  // Enrolment: one key per robot, and a spare id that never connects.
  for (let i = 0; i < options.robots; ++i) {
    const id = `soak-${i + 1}`;
    const enrolled = await call('POST', `/api/v1/robots/${id}/key`);
    if (enrolled.status !== 200 && enrolled.status !== 201) throw new Error(`enrolling ${id}: ${enrolled.status} ${enrolled.text}`);
    robots.push(new RobotProcess(i, id, enrolled.json.key));
  }
  const spareId = 'soak-spare';
  await call('POST', `/api/v1/robots/${spareId}/key`);
  for (const r of robots) r.spawn();
  await until(() => robots.every((r) => r.connected), 10000);

  const samples = [];
  const stopSampling = sampleRss(samples);
  const fleet = [new StreamClient('fleet', '/api/v1/stream'), new StreamClient('fleet', '/api/v1/stream?view=map')];
  const simulated = Math.max(0, options.streams - options.robots - fleet.length - 1);
  nativeStreams = new NativeStreams(simulated);
  const tasks = [
    ...robots.map((r) => driveRobot(r)),
    simulatedLoop('slow', 0),
    ...Array.from({ length: options.restClients }, (_, i) => restClient(i)),
    compareJobs(),
    watchBindings(),
  ];
  await sleep(Math.min(options.warmup * 1000, (endAt - mono()) / 3));
  await faultScheduler(robots, spareId, endAt);
  await sleep(Math.max(0, endAt - mono()));

  // Wind down: the last runs end, the streams close, then the final checks.
  stopping = true;
  await Promise.race([Promise.all(tasks), sleep(options.lap * 1000 + 15000)]);
  await nativeStreams.stop();
  for (const f of fleet) f.close();
  stopping = false;  // the final requests count as any other
  await sleep(2000);  // the last runs' records
  const finalRuns = await missingRuns(mono(), 0);  // after a clean stop every run is there
  stopping = true;
  stopSampling();
  const exit = await server.stop();
  if (exit.code !== 0) crashes.push({ what: 'ddrive-server did not exit 0 on SIGTERM', code: exit.code, signal: exit.signal, log_tail: server.log.slice(-3000) });
  for (const r of robots) await r.stop();

  // ---- the criteria ----
  const c = report.criteria;
  c.no_crash = { ok: crashes.length === 0, injected_server_kills: persistence.length, crashes };

  // RSS's level at a time: the median of the samples of the minute up to it (a dip or a peak
  // shorter than 30 s, such as the fleet's histories freed at once by a software stop, does
  // not move it). In each 10-minute window after a start's warm-up (or what is left of that
  // start, at least 2 minutes), every level from the window's first full minute on is within
  // +-10 % of the first one (the median of the window's first minute).
  const windows = [];
  const median = (values) => {
    const sorted = [...values].sort((a, b) => a - b);
    return sorted[Math.floor(sorted.length / 2)];
  };
  for (const s of server.starts) {
    const from = rel(s.ready) + options.warmup;
    const own = samples.filter((x) => x.epoch === s.epoch && x.t >= from);
    for (let w = from; own.length && w < own[own.length - 1].t; w += 600) {
      const inWindow = own.filter((x) => x.t >= w && x.t < w + 600);
      if (!inWindow.length || inWindow[inWindow.length - 1].t - w < 120) continue;
      const levels = [];
      for (let i = 0, j = 0; i < inWindow.length; ++i) {
        while (inWindow[j].t <= inWindow[i].t - 60) ++j;
        if (inWindow[i].t - w >= 60) levels.push({ t: inWindow[i].t, mib: median(inWindow.slice(j, i + 1).map((x) => x.mib)) });
      }
      const ref = levels[0].mib;
      const lv = levels.map((l) => l.mib);
      const values = inWindow.map((x) => x.mib);
      windows.push({ start: s.epoch, from_s: +w.toFixed(1), to_s: inWindow[inWindow.length - 1].t, reference_mib: ref,
        level_min_mib: Math.min(...lv), level_max_mib: Math.max(...lv), end_mib: lv[lv.length - 1],
        sample_min_mib: Math.min(...values), sample_max_mib: Math.max(...values),
        ok: lv.every((v) => v <= ref * 1.1 && v >= ref * 0.9) });
    }
  }
  const svg = path.join(options.out, 'rss.svg');
  fs.writeFileSync(svg, drawRss(samples, persistence.map((p) => p.at_s), options.warmup, server.starts.map((s) => rel(s.ready))));
  fs.writeFileSync(path.join(options.out, 'rss.json'), JSON.stringify(samples));
  // A start too short for a window past its warm-up (a 1-minute soak) leaves RSS unjudged.
  c.rss = { ok: windows.every((w) => w.ok), evaluated: windows.length > 0, windows, peak_mib: Math.max(...samples.map((x) => x.mib)), svg };

  // The healthy streams' lateness is the native client's; the robot sessions' streams, read
  // here beside the robots' traces, are counted for lost frames, their lateness beside.
  const native = nativeStreams.report;
  if (native?.late_seconds) {
    // When the late frames (over 20 ms) arrived: the seconds with most of them, and how many
    // came in the 5 s after a software stop's release (the whole fleet starting again).
    const seconds = native.late_seconds.map(([t, frames, max]) => ({ at_s: rel(t * 1000), frames, max_ms: max }));
    fs.writeFileSync(path.join(options.out, 'late.json'), JSON.stringify(seconds));
    const releases = report.faults.filter((f) => f.released_at_s !== undefined).map((f) => f.released_at_s);
    const afterRelease = (x) => releases.some((r) => x.at_s >= r - 1 && x.at_s < r + 5);
    const total = seconds.reduce((n, x) => n + x.frames, 0);
    native.late_frames = { over_ms: 20, frames: total,
      after_release: seconds.filter(afterRelease).reduce((n, x) => n + x.frames, 0),
      release_windows_s: releases.length * 6,
      top_seconds: [...seconds].sort((a, b) => b.frames - a.frames).slice(0, 10) };
    delete native.late_seconds;
  }
  const simulatedOk = !nativeStreams.sessions || (!!native && native.frames > 0 && native.lost === 0 && native.lateness_ms.p99 <= 20);
  c.streams = { ok: simulatedOk && streamTotals.frames > 0 && streamTotals.lost === 0,
    simulated: native ?? { sessions: nativeStreams.sessions, error: 'no report from ddrive-stream-loop' },
    robot_sessions: { frames: streamTotals.frames, stretches: streamTotals.stretches, lost: streamTotals.lost,
      lateness_ms: { p50: percentile(0.5), p99: percentile(0.99), p999: percentile(0.999), max: percentile(1) },
      lost_examples: streamTotals.lost_examples ?? [] },
    slow_reader: { frames: streamTotals.slow_frames, lost: streamTotals.slow_lost, disconnects: streamTotals.slow_disconnects },
    fleet: { messages: streamTotals.fleet_messages, max_gap_ms: Math.round(streamTotals.fleet_max_gap_ms) },
    harness_event_loop_delay_ms: { p99: +(eventLoop.percentile(99) / 1e6).toFixed(1), max: +(eventLoop.max / 1e6).toFixed(1) },
    server_scheduling: serverScheduling(samples) };

  const stopTimes = faultResults.filter((f) => f.stop).map((f) => f.stop.after_ms);
  c.fault_stop = { ok: faultResults.length > 0 && faultResults.every((f) => f.ok) && unprovoked.length === 0, faults: faultResults.length,
    failed: faultResults.filter((f) => !f.ok), unprovoked, unprovoked_count: unprovokedCount, max_stop_ms: stopTimes.length ? +Math.max(...stopTimes).toFixed(1) : null,
    by_kind: Object.fromEntries(['stop', 'kill', 'mute', 'estop', 'server-kill'].map((k) => {
      const of = faultResults.filter((f) => f.kind === k);
      const t = of.filter((f) => f.stop).map((f) => f.stop.after_ms);
      return [k, { count: of.length, failed: of.filter((f) => !f.ok).length, max_stop_ms: t.length ? +Math.max(...t).toFixed(1) : null }];
    })) };
  const admitTimes = admissions.filter((a) => a.after_ms !== undefined).map((a) => a.after_ms);
  c.readmission = { ok: admissions.length > 0 && admissions.every((a) => a.ok), count: admissions.length,
    max_ms: admitTimes.length ? +Math.max(...admitTimes).toFixed(1) : null, failed: admissions.filter((a) => !a.ok) };
  c.persistence = { ok: persistence.length >= 1 && persistence.every((p) => p.ok) && !finalRuns.error && finalRuns.missing.length === 0,
    kills: persistence, at_end: finalRuns };
  c.bindings = { ok: bindingViolations.length === 0, checks: report.binding_checks, violations: bindingViolations };
  c.rest = { ok: rest.undocumented.length === 0 && rest.errors_outside_restart.length === 0, ...rest };
  c.robot_faults = { ok: robotFaultChecks.every((f) => f.ok), count: robotFaultChecks.length, checks: robotFaultChecks };

  report.load_average_end = os.loadavg().map((x) => +x.toFixed(2));
  const gate = options.gate ? options.gate.split(',') : Object.keys(c);
  report.gate = gate;
  report.failed = Object.entries(c).filter(([, x]) => !x.ok).map(([k]) => k);
  report.ok = report.failed.every((k) => !gate.includes(k));
  fs.writeFileSync(path.join(options.out, 'report.json'), JSON.stringify(report, null, 2));
  fs.writeFileSync(path.join(options.out, 'server.log'), server.log);
  console.log(JSON.stringify(report, null, 2));
  process.exit(report.ok ? 0 : 1);
}

main().catch((e) => {
  console.error(e);
  try { server?.child?.kill('SIGKILL'); } catch { /* gone */ }
  for (const r of robots) {
    try { r.child.kill('SIGKILL'); } catch { /* gone */ }
  }
  process.exit(2);
});
