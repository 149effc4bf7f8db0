// WebSocket clients: one session's stream (config, history, then a frame per step) and the
// fleet stream (every session's summary). Both reconnect with backoff; a session stream
// rebuilds the run from the history the server sends on every connect, and fills any gap in
// the steps (frames the server dropped for a slow reader) from REST.

import { perf } from './perf.js';
import { summarize, summarizeColumns } from './fleet.js';

const BACKOFF_MS = [250, 500, 1000, 2000, 4000];

class ReconnectingSocket {
  constructor(url, { onOpen, onMessage, onStatus }) {
    this.url = url;
    this.onOpen = onOpen;
    this.onMessage = onMessage;
    this.onStatus = onStatus;
    this.attempt = 0;
    this.closed = false;
    this.timer = 0;
    this.connect();
  }

  connect() {
    this.onStatus(this.attempt === 0 ? 'connecting' : 'reconnecting');
    const ws = new WebSocket(typeof this.url === 'function' ? this.url() : this.url);
    this.ws = ws;
    ws.onopen = () => {
      this.attempt = 0;
      this.onStatus('live');
      this.onOpen?.();
    };
    ws.onmessage = (event) => {
      perf.begin();
      try {
        this.onMessage(JSON.parse(event.data));
      } catch (error) {
        console.error('stream message', error);
      } finally {
        perf.end();
      }
    };
    ws.onclose = (event) => {
      if (this.ws !== ws) return;
      if (this.closed || event.code === 1000 || event.code === 4404 || event.code === 1008) {
        this.onStatus('closed', event);
        return;
      }
      const delay = BACKOFF_MS[Math.min(this.attempt, BACKOFF_MS.length - 1)];
      this.attempt += 1;
      this.onStatus('reconnecting', event);
      this.timer = setTimeout(() => this.connect(), delay);
    };
  }

  send(message) {
    if (this.ws?.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(message));
  }

  // Drops the connection as a network failure would (reconnects).
  drop() { this.ws?.close(4000, 'dropped'); }

  close() {
    this.closed = true;
    clearTimeout(this.timer);
    this.ws?.close(1000, 'bye');
  }
}

// Decodes a session stream message (api/openapi.yaml, x-websocket-envelopes) into
// {history, config?, frames?, state?, step?, metrics?, error?}: `hello` (the session, its
// config and the frames it keeps in memory), `frame`, `state`, `config`, `deleted` and `error`.
export function decodeSessionMessage(msg) {
  const out = { type: msg?.type, history: false };
  switch (out.type) {
    case 'hello':
      out.history = true;
      out.config = msg.config;
      out.frames = msg.frames;
      out.state = msg.session.state;
      out.step = msg.session.step;
      break;
    case 'frame':
      out.frames = [msg.frame];
      break;
    case 'state':
      out.state = msg.state;
      out.step = msg.step;
      if (msg.metrics) out.metrics = msg.metrics;
      break;
    case 'config':
      out.config = msg.config;
      break;
    case 'deleted':
      out.state = 'deleted';
      break;
    case 'error':
      out.error = msg;
      break;
    default:
      break;
  }
  return out;
}

export class SessionStream {
  // handlers: onReset(config), onFrames(frames), onState(state, info), onStatus(status)
  constructor(api, id, handlers) {
    this.api = api;
    this.id = id;
    this.handlers = handlers;
    this.expected = null;  // the next step to store, null before the history
    this.pending = [];     // frames held back while a gap is fetched
    this.filling = false;
    this.deferred = [];    // state changes held back until a fill completes
    this.generation = 0;
    this.fresh = true;
    this.socket = new ReconnectingSocket(
      () => api.wsUrl(`/api/v1/sessions/${encodeURIComponent(id)}/stream`),
      {
        onOpen: () => {
          this.fresh = true;
          this.pending = [];
          this.deferred = [];
          this.filling = false;
          this.generation += 1;  // a fill still in flight belongs to the old connection
        },
        onMessage: (msg) => this.handle(msg),
        onStatus: (status, event) => handlers.onStatus?.(status, event),
      },
    );
  }

  handle(msg) {
    const m = decodeSessionMessage(msg);
    if (m.history) {
      // A hello (after every connect, and after a reset): the run starts over from it. It
      // holds the frames the session keeps in memory; those before its first (a run longer
      // than the server's --history-window) are a gap, fetched from the record like any other.
      this.fresh = false;
      this.expected = 0;
      this.handlers.onReset?.(m.config);
    } else if (this.fresh) {
      return;  // nothing before the hello
    } else if (m.config) {
      this.handlers.onConfig?.(m.config);
    }
    if (m.frames?.length) this.accept(m.frames);
    if (m.state) this.deliverState(m);
    if (m.error) this.handlers.onError?.(m.error);
  }

  // A state message says how many frames the session has recorded: frames before that step
  // that never arrived were dropped (after the last frame nothing else would reveal the gap),
  // so they are fetched before the state is passed on.
  deliverState(m) {
    const deliver = () => this.handlers.onState?.(m.state, m);
    if (this.filling) { this.deferred.push(() => this.deliverState(m)); return; }
    const from = this.expected ?? 0;
    if (Number.isInteger(m.step) && m.step > from) {
      this.fill(from, m.step, []);
      this.deferred.push(deliver);
    } else {
      deliver();
    }
  }

  accept(frames) {
    if (this.filling) { this.pending.push(...frames); return; }
    let start = 0;
    for (let i = 0; i < frames.length; i++) {
      const step = frames[i].step;
      if (this.expected !== null && step < this.expected) { // a duplicate
        this.flush(frames, start, i);
        start = i + 1;
      } else if (this.expected !== null && step > this.expected) { // a gap
        this.flush(frames, start, i);
        this.fill(this.expected, step, frames.slice(i));
        return;
      } else {
        this.expected = step + 1;
      }
    }
    this.flush(frames, start, frames.length);
  }

  flush(frames, from, to) {
    if (to > from) this.handlers.onFrames(from === 0 && to === frames.length ? frames : frames.slice(from, to));
  }

  async fill(from, to, rest) {
    this.filling = true;
    this.pending = rest;
    const generation = this.generation;
    let got = [];
    try {
      const missing = await this.api.frames(this.id, { from, to });
      got = missing.filter((f) => f.step >= from && f.step < to);
    } catch (error) {
      console.error('gap fill', error);
    }
    if (generation !== this.generation) return;
    if (got.length) this.handlers.onFrames(got);
    this.expected = Math.max(this.expected ?? 0, to);
    this.filling = false;
    const queued = this.pending;
    this.pending = [];
    if (queued.length) this.accept(queued);
    if (!this.filling) {
      const deferred = this.deferred;
      this.deferred = [];
      for (const run of deferred) run();
    }
  }

  send(message) { this.socket.send(message); }
  drop() { this.socket.drop(); }
  close() { this.socket.close(); }
}

// The fleet stream: the fleet's summary on connect and at 5 Hz, and the events "state",
// "created", "deleted", "estop" and "event" (robots connecting and leaving, calibration
// progress). `view` picks the summary's form (api/openapi.yaml, fleet_stream): "map" (the
// default) is {"type": "fleet_map", "sessions": {field: [...]}, "estop"}, the figures the
// map, the alerts and the table show, column by column, about an eighth of the bytes of "full",
// {"type": "fleet", "sessions": [SessionSummary...], "estop"}. Either way onFleet gets the
// sessions as fleet.js summarize() reads them. `seq` counts the messages, so a view can say
// which message showed it something first.
export class FleetStream {
  constructor(api, { view = 'map', onFleet, onState, onCreated, onDeleted, onEstop, onEvent, onStatus }) {
    this.seq = 0;
    this.view = view;
    const path = view === 'full' ? '/api/v1/stream' : `/api/v1/stream?view=${encodeURIComponent(view)}`;
    this.socket = new ReconnectingSocket(() => api.wsUrl(path), {
      onMessage: (msg) => {
        this.seq += 1;
        switch (msg.type) {
          case 'fleet_map': onFleet?.(summarizeColumns(msg.sessions), msg.estop, this.seq); break;
          case 'fleet': onFleet?.(msg.sessions.map(summarize), msg.estop, this.seq); break;
          case 'state': onState?.(msg, this.seq); break;
          case 'created': onCreated?.(msg.session, this.seq); break;
          case 'deleted': onDeleted?.(msg.id, this.seq); break;
          case 'estop': onEstop?.(msg.engaged, this.seq); break;
          case 'event': onEvent?.(msg, this.seq); break;
          default: break;
        }
      },
      onStatus: (status) => onStatus?.(status),
    });
  }

  close() { this.socket.close(); }
}
