// What needs a supervisor's attention, from the fleet stream and the robot list: a session
// faulted, its error, its saturation or its robot's twin_error (the twin diverges: the robot
// did what its model says it should not, a wheel slipping or stalled, the robot lifted or
// blocked) above a threshold the user sets, a robot's link lost
// or its command latency high, the software stop latched. Each alert links to its session or
// robot and goes away when its cause does; the list is worked out again from the state on
// every fleet message, so nothing has to be cleared by hand.

import { TERMINAL } from './fleet.js';

const KEY = 'ddrive.alerts';
export const DEFAULT_THRESHOLDS = { error: 0.2, saturation: 0.5, latency: 100, twin: 0.03 };  // [m], share, [ms], [m]

const fmt = (v, digits) => (Number.isFinite(v) ? v.toFixed(digits) : '–');

// The alerts for the fleet now. sessions: summaries (fleet.js summarize); robots: Map id ->
// {connected, seen (connected while this page watched), driven, latency}; estop: bool.
// Returns [{key, kind, text, session?, robot?}] in a stable order.
export function alertsFor(sessions, robots, estop, t) {
  const out = [];
  if (estop) out.push({ key: 'estop', kind: 'estop', text: 'Software stop engaged: nothing starts until it is released' });
  const linked = new Set();
  for (const s of sessions) {
    if (s.state === 'faulted') {
      out.push({ key: `fault:${s.id}`, kind: 'fault', session: s.id, robot: s.robot ?? undefined, text: `Session ${s.id} faulted${s.robot ? ` on ${s.robot}` : ''}` });
      continue;
    }
    if (TERMINAL.has(s.state)) continue;
    const live = s.state === 'running' || s.state === 'paused';
    if (live && Number.isFinite(s.error) && s.error > t.error) {
      out.push({ key: `error:${s.id}`, kind: 'error', session: s.id, text: `Session ${s.id}: error ${fmt(s.error, 3)} m, above ${fmt(t.error, 3)} m` });
    }
    if (live && Number.isFinite(s.twinError) && s.twinError > t.twin) {
      out.push({ key: `twin:${s.id}`, kind: 'twin', session: s.id, robot: s.robot ?? undefined, text: `Session ${s.id}: twin diverges${s.robot ? ` on ${s.robot}` : ''}, twin_error ${fmt(s.twinError, 3)} m, above ${fmt(t.twin, 3)} m` });
    }
    if (s.state === 'running' && Number.isFinite(s.recent) && s.recent > t.saturation) {
      out.push({ key: `saturation:${s.id}`, kind: 'saturation', session: s.id, text: `Session ${s.id}: ${fmt(100 * s.recent, 0)} % of the last 20 steps saturated, above ${fmt(100 * t.saturation, 0)} %` });
    }
    if (s.robot && s.link) {
      linked.add(s.robot);
      if (!s.link.connected) {
        out.push({ key: `link:${s.robot}`, kind: 'link', robot: s.robot, session: s.id, text: `Robot ${s.robot}: link lost while session ${s.id} drives it` });
      } else if (s.state === 'running' && Number.isFinite(s.link.command_latency_ms) && s.link.command_latency_ms > t.latency) {
        out.push({ key: `latency:${s.robot}`, kind: 'latency', robot: s.robot, session: s.id, text: `Robot ${s.robot}: command latency ${fmt(s.link.command_latency_ms, 0)} ms, above ${fmt(t.latency, 0)} ms` });
      }
    }
  }
  for (const [id, r] of robots) {
    if (linked.has(id)) continue;  // said above, with its session
    if (!r.connected && r.seen) out.push({ key: `link:${id}`, kind: 'link', robot: id, text: `Robot ${id}: link lost` });
    else if (r.connected && r.driven && Number.isFinite(r.latency) && r.latency > t.latency) {
      out.push({ key: `latency:${id}`, kind: 'latency', robot: id, text: `Robot ${id}: command latency ${fmt(r.latency, 0)} ms, above ${fmt(t.latency, 0)} ms` });
    }
  }
  return out;
}

export class Alerts {
  // els: {list, none, count, pill, error, saturation, latency, twin}; onOpenSession(id),
  // onShowRobot(id), onShowEstop(), onChange(alerted session ids).
  constructor(els, { onOpenSession, onShowRobot, onShowEstop, onChange }) {
    this.els = els;
    this.onOpenSession = onOpenSession;
    this.onShowRobot = onShowRobot;
    this.onShowEstop = onShowEstop;
    this.onChange = onChange;
    this.sessions = [];
    this.robots = new Map();
    this.estop = false;
    this.current = new Map();  // key -> {alert, since: ms, seq: the fleet message that raised it}
    this.seq = 0;
    this.thresholds = { ...DEFAULT_THRESHOLDS, ...this.load() };
    els.error.value = String(this.thresholds.error);
    els.saturation.value = String(100 * this.thresholds.saturation);
    els.latency.value = String(this.thresholds.latency);
    els.twin.value = String(this.thresholds.twin);
    for (const [name, input, scale] of [['error', els.error, 1], ['saturation', els.saturation, 0.01], ['latency', els.latency, 1], ['twin', els.twin, 1]]) {
      input.addEventListener('input', () => {
        const v = Number(input.value);
        const ok = input.value.trim() !== '' && Number.isFinite(v) && v >= 0;
        input.toggleAttribute('aria-invalid', !ok);
        if (!ok) return;
        this.thresholds[name] = v * scale;
        this.save();
        this.update();
      });
    }
    els.list.addEventListener('click', (event) => {
      const button = event.target.closest('button[data-key]');
      const held = button && this.current.get(button.dataset.key);
      if (!held) return;
      const a = held.alert;
      if (a.kind === 'estop') this.onShowEstop();
      else if (button.dataset.target === 'robot') this.onShowRobot(a.robot);
      else this.onOpenSession(a.session);
    });
  }

  load() {
    try { return JSON.parse(localStorage.getItem(KEY) || '{}'); } catch { return {}; }
  }

  save() { localStorage.setItem(KEY, JSON.stringify(this.thresholds)); }

  // Inputs: the sessions (summaries), the robots as the list or the events say, the latch.
  setSessions(list, seq) { this.sessions = list; this.update(seq); }
  setEstop(engaged, seq) { this.estop = engaged; this.update(seq); }
  // robots: [{id, connected, driver, link: {command_latency_ms}}] from GET /api/v1/robots.
  setRobots(list, seq) {
    const next = new Map();
    for (const r of list) {
      const id = String(r.id);
      const was = this.robots.get(id);
      next.set(id, {
        connected: !!r.connected,
        seen: !!r.connected || !!was?.seen,
        driven: !!r.driver,
        latency: r.link?.command_latency_ms ?? null,
      });
    }
    this.robots = next;
    this.update(seq);
  }
  robotEvent(id, connected, seq) {
    const r = this.robots.get(id) || { connected: false, seen: false, driven: false, latency: null };
    r.connected = connected;
    r.seen = r.seen || connected;
    this.robots.set(id, r);
    this.update(seq);
  }

  update(seq = this.seq) {
    this.seq = seq;
    const now = performance.now();
    const list = alertsFor(this.sessions, this.robots, this.estop, this.thresholds);
    const next = new Map();
    for (const a of list) {
      const held = this.current.get(a.key);
      next.set(a.key, { alert: a, since: held ? held.since : now, seq: held ? held.seq : seq });
    }
    const changed = next.size !== this.current.size || [...next.keys()].some((k) => !this.current.has(k))
      || list.some((a) => this.current.get(a.key)?.alert.text !== a.text);
    this.current = next;
    if (changed) this.render();
  }

  alertedSessions() {
    return new Set([...this.current.values()].map((h) => h.alert.session).filter(Boolean));
  }

  render() {
    const { list, none, count, pill } = this.els;
    const n = this.current.size;
    count.textContent = n ? `(${n})` : '';
    pill.hidden = n === 0;
    pill.textContent = `${n} alert${n === 1 ? '' : 's'}`;
    none.hidden = n > 0;
    // Items are kept by key, so a button keeps its focus while its alert stays.
    const existing = new Map([...list.children].map((li) => [li.dataset.key, li]));
    const items = [...this.current.values()].map(({ alert, seq }) => {
      let li = existing.get(alert.key);
      existing.delete(alert.key);
      if (!li) {
        li = document.createElement('li');
        li.dataset.key = alert.key;
        li.dataset.kind = alert.kind;
        li.dataset.seq = String(seq);
        const text = document.createElement('span');
        text.className = 'alert-text';
        li.append(text);
        const targets = alert.kind === 'estop' ? [['estop', 'Show']]
          : [...(alert.session ? [['session', `Open session ${alert.session}`]] : []),
            ...(alert.robot ? [['robot', `Show robot ${alert.robot}`]] : [])];
        for (const [target, label] of targets) {
          const b = document.createElement('button');
          b.type = 'button';
          b.className = 'link-button';
          b.dataset.key = alert.key;
          b.dataset.target = target;
          b.textContent = label;
          li.append(' ', b);
        }
      }
      if (li.firstChild.textContent !== alert.text) li.firstChild.textContent = alert.text;
      return li;
    });
    for (const li of existing.values()) li.remove();
    items.forEach((li, i) => { if (list.children[i] !== li) list.insertBefore(li, list.children[i] || null); });
    this.onChange?.(this.alertedSessions());
  }
}
