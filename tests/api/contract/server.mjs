// The real processes and sockets the contract test talks to: ddrive-server (with an emulated
// robot), a robot written by hand over TCP, a serial device from socat, HTTP and WebSocket.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { repo } from './spec.mjs';

const require = createRequire(path.join(repo, 'web', 'package.json'));
const WebSocket = require('ws');

export const TOKEN = 'contract-test-token-0123456789abcdef';
export const SERVER_BIN = process.env.DDRIVE_SERVER_BIN || path.join(repo, 'build', 'release', 'server', 'ddrive-server');
export const ROBOT_BIN = process.env.DDRIVE_ROBOT_BIN || '';

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

// Polls `condition` (async) every 20 ms until it returns a truthy value or `timeout` [ms] passes.
export async function eventually(condition, timeout = 10000, what = 'a condition') {
  const end = Date.now() + timeout;
  for (;;) {
    const value = await condition();
    if (value) return value;
    if (Date.now() > end) throw new Error(`timed out after ${timeout} ms waiting for ${what}`);
    await sleep(20);
  }
}

// A child process whose output is kept, and which is stopped with SIGTERM (SIGKILL after 5 s).
class Child {
  constructor(file, args) {
    this.log = '';
    this.process = spawn(file, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    const keep = (chunk) => { this.log = (this.log + chunk.toString()).slice(-20000); };
    this.process.stdout.on('data', keep);
    this.process.stderr.on('data', keep);
    this.exited = new Promise((resolve) => this.process.once('exit', resolve));
  }

  async waitFor(pattern, timeout = 20000) {
    return eventually(() => this.log.match(pattern), timeout, `${pattern} in the output of ${this.process.spawnfile}:\n${this.log}`);
  }

  async stop() {
    if (this.process.exitCode !== null || this.process.signalCode !== null) return;
    this.process.kill('SIGTERM');
    const timer = setTimeout(() => this.process.kill('SIGKILL'), 5000);
    await this.exited;
    clearTimeout(timer);
  }
}

// ddrive-server on free loopback ports with its own data directory; `args` are extra flags.
export async function startServer(args = []) {
  const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ddrive-contract-'));
  const all = ['--bind', '127.0.0.1', '--port', '0', '--robot-port', '0', '--token', TOKEN,
    '--data-dir', dataDir, '--log-level', 'warn', '--threads', '2', ...args];
  if (ROBOT_BIN && args.includes('--emulate')) all.push('--emulator', ROBOT_BIN);
  const child = new Child(SERVER_BIN, all);
  const listening = await child.waitFor(/listening on http:\/\/127\.0\.0\.1:(\d+)/);
  const bridge = await child.waitFor(/robot bridge on 127\.0\.0\.1:(\d+)/);
  const port = Number(listening[1]);
  return {
    url: `http://127.0.0.1:${port}`,
    port,
    robotPort: Number(bridge[1]),
    child,
    async stop() {
      await child.stop();
      fs.rmSync(dataDir, { recursive: true, force: true });
    },
  };
}

// A pair of pseudo-terminals joined by socat: the server opens `device`, nothing talks on the
// other end. Stopping socat removes the device, so the server's next open fails.
export async function startSerialPair() {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ddrive-contract-tty-'));
  const device = path.join(dir, 'bridge');
  const child = new Child('/usr/bin/socat', [`pty,raw,echo=0,link=${device}`, `pty,raw,echo=0,link=${path.join(dir, 'robot')}`]);
  await eventually(() => fs.existsSync(device), 5000, `socat's ${device}`);
  return {
    device,
    async stop() {
      await child.stop();
      fs.rmSync(dir, { recursive: true, force: true });
    },
  };
}

// One HTTP request: {status, headers, text, json}. `body` is sent as JSON unless a string.
export async function request(server, method, target, { body, headers = {}, token = true } = {}) {
  const all = { ...headers };
  if (token) all.Authorization = `Bearer ${TOKEN}`;
  let payload;
  if (body !== undefined) {
    payload = typeof body === 'string' ? body : JSON.stringify(body);
    if (!Object.keys(all).some((h) => h.toLowerCase() === 'content-type')) all['Content-Type'] = 'application/json';
  }
  // A Host header of our own needs a raw request: fetch() sets Host itself.
  if (Object.keys(all).some((h) => h.toLowerCase() === 'host')) return rawRequest(server, method, target, all, payload);
  const response = await fetch(server.url + target, { method, headers: all, body: payload });
  const text = await response.text();
  return { status: response.status, headers: response.headers, text, json: parseJson(text) };
}

function parseJson(text) {
  try { return JSON.parse(text); } catch { return undefined; }
}

// HTTP/1.1 over a plain socket, for the requests fetch() will not make (another Host).
function rawRequest(server, method, target, headers, payload) {
  return new Promise((resolve, reject) => {
    const socket = net.connect(server.port, '127.0.0.1');
    let raw = '';
    socket.on('data', (chunk) => { raw += chunk.toString('latin1'); });
    socket.on('error', reject);
    socket.on('end', () => {
      const split = raw.indexOf('\r\n\r\n');
      const head = raw.slice(0, split).split('\r\n');
      const text = raw.slice(split + 4);
      const map = new Headers();
      for (const line of head.slice(1)) {
        const colon = line.indexOf(':');
        map.append(line.slice(0, colon).trim(), line.slice(colon + 1).trim());
      }
      resolve({ status: Number(head[0].split(' ')[1]), headers: map, text, json: parseJson(text) });
    });
    const lines = [`${method} ${target} HTTP/1.1`, 'Connection: close'];
    for (const [name, value] of Object.entries(headers)) lines.push(`${name}: ${value}`);
    if (payload !== undefined) lines.push(`Content-Length: ${Buffer.byteLength(payload)}`);
    socket.end(`${lines.join('\r\n')}\r\n\r\n${payload ?? ''}`);
  });
}

// A WebSocket client whose messages are parsed, checked by `onMessage` and queued.
export class Stream {
  static open(server, target, { token = true, origin, onMessage = () => {} } = {}) {
    const url = `ws://127.0.0.1:${server.port}${target}`;
    const headers = token ? { Authorization: `Bearer ${TOKEN}` } : {};
    const socket = new WebSocket(url, { headers, origin, handshakeTimeout: 10000 });
    return new Promise((resolve, reject) => {
      socket.once('open', () => resolve(new Stream(socket, onMessage)));
      // A refused upgrade: the HTTP response the server sent instead.
      socket.once('unexpected-response', (req, response) => {
        let text = '';
        response.on('data', (chunk) => { text += chunk; });
        response.on('end', () => {
          const map = new Headers();
          for (const [name, value] of Object.entries(response.headers)) map.append(name, String(value));
          resolve({ refused: true, status: response.statusCode, headers: map, text, json: parseJson(text) });
        });
      });
      socket.once('error', reject);
    });
  }

  constructor(socket, onMessage) {
    this.socket = socket;
    this.queue = [];
    this.waiters = [];
    this.closed = new Promise((resolve) => socket.once('close', (code) => resolve(code)));
    socket.on('message', (data) => {
      const message = JSON.parse(data.toString());
      onMessage(message);
      this.queue.push(message);
      this.waiters.splice(0).forEach((wake) => wake());
    });
  }

  send(message) { this.socket.send(typeof message === 'string' ? message : JSON.stringify(message)); }

  // The next queued message for which `match` holds (earlier ones are dropped).
  async next(match, timeout = 10000, what = 'a message') {
    const end = Date.now() + timeout;
    for (;;) {
      while (this.queue.length) {
        const message = this.queue.shift();
        if (match(message)) return message;
      }
      const left = end - Date.now();
      if (left <= 0) throw new Error(`timed out after ${timeout} ms waiting for ${what}`);
      await new Promise((resolve) => {
        const timer = setTimeout(resolve, left);
        this.waiters.push(() => { clearTimeout(timer); resolve(); });
      });
    }
  }

  async close() {
    if (this.socket.readyState === WebSocket.OPEN) this.socket.close(1000);
    await this.closed;
  }
}

// A robot written by hand (api/robot-protocol.md): HELLO, then it reads the server's CMD lines
// and sends nothing, so a session driving it faults for want of encoder data.
export class RawRobot {
  static async connect(server, id) {
    const socket = net.connect(server.robotPort, '127.0.0.1');
    await new Promise((resolve, reject) => { socket.once('connect', resolve); socket.once('error', reject); });
    socket.setNoDelay(true);
    const robot = new RawRobot(socket);
    socket.write(`HELLO ${id} 1440 0.0325 0.063\n`);
    await robot.line(/^CMD \d+ 0 0$/);  // the greeting every connection gets first
    return robot;
  }

  constructor(socket) {
    this.socket = socket;
    this.partial = '';
    this.lines = [];
    this.closed = new Promise((resolve) => socket.once('close', resolve));
    socket.on('data', (chunk) => {
      const parts = (this.partial + chunk.toString()).split('\n');
      this.partial = parts.pop();
      this.lines.push(...parts);
    });
  }

  // The next line from the server that matches `pattern` (earlier ones are dropped).
  async line(pattern, timeout = 5000) {
    return eventually(() => {
      while (this.lines.length) {
        const line = this.lines.shift();
        if (pattern.test(line)) return line;
      }
      return null;
    }, timeout, `a line ${pattern} from the server`);
  }

  async close() {
    this.socket.end();
    this.socket.destroy();
    await this.closed;
  }
}
