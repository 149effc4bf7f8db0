// Accessibility and start-up in Debian's chromium against the real ddrive-server: axe-core's
// WCAG 2.1 A and AA rules on every view, with and without a run; every control reached and
// worked with the keyboard; a dashboard served without its npm packages says what to run.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {
  dashboardFixture, rest, axeViolations, waitState, startServer, launchBrowser, webDir, TOKEN, screenshot,
} from './harness.mjs';

let server;
let browser;
let page;
const { skip } = dashboardFixture({ emulate: 1 }, (f) => ({ server, browser, page } = f));

const VIEWS = ['sim', 'sessions', 'robots', 'history', 'scorecard'];

async function show(view) {
  await page.click(`.view-tab[data-view=${view}]`);
  await page.waitForSelector(`#view-${view}:not([hidden])`);
  if (view === 'robots') await page.waitForFunction(() => document.querySelector('#robots-body tr[data-kind=robot]'));
  if (view === 'history') await page.waitForFunction(() => !document.querySelector('#history-status').textContent.startsWith('Loading'));
  if (view === 'scorecard') await page.waitForSelector('#sc-scenarios input[type=checkbox]');
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
}

async function everyViewPassesAxe(label) {
  for (const view of VIEWS) {
    await show(view);
    assert.deepEqual(await axeViolations(page), [], `${label}: ${view} view`);
  }
}

test('axe-core finds no WCAG 2.1 A or AA violation on any view before a run', { skip }, async () => {
  await everyViewPassesAxe('no run');
});

// The controls of the view shown that the keyboard must reach: enabled, visible, and one
// per radio group or tab list (their arrow keys move within).
function controls() {
  return page.evaluate(() => {
    const out = [];
    const groups = new Set();
    for (const el of document.querySelectorAll('button, input, select, textarea, summary, canvas[tabindex], [tabindex="0"]')) {
      if (el.disabled || el.closest('[hidden]') || el.getClientRects().length === 0) continue;
      if (el.closest('details:not([open])') && el.tagName !== 'SUMMARY') continue;
      if (el.type === 'radio') { if (groups.has(el.name)) continue; groups.add(el.name); }
      if (el.getAttribute('role') === 'tab' && el.tabIndex < 0) continue;
      if (el.closest('dialog:not([open])')) continue;
      out.push(el.id || el.name || `${el.tagName}:${el.getAttribute('aria-label') || el.textContent.trim()}`);
    }
    return out;
  });
}

async function tabThrough(max) {
  const reached = new Set();
  await page.focus('.view-tab[aria-current=page]');
  for (let i = 0; i < max; i++) {
    await page.keyboard.press('Tab');
    reached.add(await page.evaluate(() => {
      const el = document.activeElement;
      return el.id || el.name || `${el.tagName}:${el.getAttribute('aria-label') || el.textContent.trim()}`;
    }));
  }
  return reached;
}

test('the keyboard reaches every control of every view, and works them', { skip }, async () => {
  // A session, a run in the history and an alert, so that every kind of control is there.
  const created = await rest(server, 'POST', '/api/v1/sessions', { duration: 2 });
  await rest(server, 'POST', `/api/v1/sessions/${created.json.id}/start`, { rate: 'max' });
  for (const view of VIEWS) {
    await show(view);
    const want = await controls();
    const reached = await tabThrough(want.length + 30);
    const missed = want.filter((name) => !reached.has(name));
    assert.deepEqual(missed, [], `${view}: Tab reaches every control`);
  }
  // Worked from the keyboard: a view tab, a run opened from the history, the timeline.
  await page.focus('.view-tab[data-view=history]');
  await page.keyboard.press('Enter');
  await page.waitForSelector('#view-history:not([hidden]) #history-body tr[data-id] button[data-action=open]');
  await page.focus('#history-body tr[data-id] button[data-action=open]');
  await page.keyboard.press('Enter');
  await page.waitForFunction(() => window.ddrive.run.record !== null && window.ddrive.store.length === 40);
  await page.focus('#scrub');
  await page.keyboard.press('Home');
  await page.waitForFunction(() => window.ddrive.run.cursor === 0);
  await page.keyboard.press('ArrowRight');
  await page.waitForFunction(() => window.ddrive.run.cursor === 1);
  // The readouts follow the cursor on the next animation frame's draw.
  await page.waitForFunction(() => document.getElementById('ro-error').textContent.startsWith('step 1, '));
  assert.match(await page.textContent('#ro-error'), /^step 1, t = 0\.05 s: error /);
  // The main plot's keys (+ zooms in: the view's scale grows).
  const s = await page.evaluate(() => window.ddrive.field.view.s);
  await page.focus('#field');
  await page.keyboard.press('+');
  assert.ok(await page.evaluate(() => window.ddrive.field.view.s) > s);
});

test('axe-core finds no violation with a run, run B, sessions, an alert and a calibration shown', { skip }, async () => {
  await show('sim');
  await page.click('#presets button[data-preset="sine_path"]');
  await page.selectOption('#rate', 'max');
  await page.click('#plot-btn');
  await waitState(page, ['finished', 'stopped']);
  await page.click('#ab-simulate');
  await page.waitForFunction(() => window.ddrive.overlay.active);
  await page.locator('#scrub').fill('10');
  // A running session above a low error threshold: an alert.
  const created = await rest(server, 'POST', '/api/v1/sessions', { duration: 60 });
  await rest(server, 'POST', `/api/v1/sessions/${created.json.id}/start`, { rate: 1 });
  await show('sessions');
  await page.fill('#th-error', '0.001');
  await page.waitForSelector(`#alerts li[data-key="error:${created.json.id}"]`);
  // A refused calibration shows its message row in the robots view.
  await show('robots');
  await page.click('.cal-options summary');
  await page.fill('#cal-settle', '0.01');
  await page.click('#robots-body button[data-action=calibrate]');
  await page.waitForSelector('#robots-body tr[data-kind=job][data-state=refused]');
  await everyViewPassesAxe('with a run');
  await show('sessions');
  await page.focus('#fleet-map');
  await page.keyboard.press('ArrowRight');
  await page.waitForSelector('#fleet-tip:not([hidden])');
  assert.deepEqual(await axeViolations(page), [], 'the map\'s figures shown');
  await page.fill('#th-error', '0.2');
  await rest(server, 'POST', `/api/v1/sessions/${created.json.id}/stop`);
  assert.deepEqual(browser.errors, []);
});

test('a dashboard served without its npm packages says so at start and on the page', { skip }, async () => {
  // The dashboard as a plain CMake build would serve it: the sources, no node_modules.
  const bare = fs.mkdtempSync(path.join(os.tmpdir(), 'ddrive-web-bare-'));
  for (const entry of ['index.html', 'css', 'js']) fs.cpSync(path.join(webDir, entry), path.join(bare, entry), { recursive: true });
  const plain = await startServer({ web: bare });
  const other = await launchBrowser();
  try {
    for (let i = 0; i < 100 && !/npm packages are missing/.test(plain.log()); i++) await new Promise((r) => setTimeout(r, 20));
    assert.match(plain.log(), /the dashboard's npm packages are missing \(node_modules\/uplot\/dist\/uPlot\.esm\.js in .*\): .*`npm ci`/);
    await other.page.goto(`${plain.url}/?token=${TOKEN}`);
    await other.page.waitForSelector('#boot-error:not([hidden])');
    const text = await other.page.textContent('#boot-error');
    assert.match(text, /npm packages are missing on the server \(web\/node_modules\)\. Run `npm ci` in the web\/ directory/);
    await screenshot(other.page, 'no-npm-packages');
    // With the packages, neither says a word.
    assert.doesNotMatch(server.log(), /npm packages are missing/);
    assert.equal(await page.isHidden('#boot-error'), true);
  } finally {
    await other.close();
    await plain.stop();
    fs.rmSync(bare, { recursive: true, force: true });
  }
});
