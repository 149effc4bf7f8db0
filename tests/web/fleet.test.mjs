// The fleet map and the alerts in Debian's chromium against the real ddrive-server, with
// robots of the test's own on the robot bridge (fakeRobot: real sockets, the line protocol).

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { dashboardFixture, rest, fakeRobot, screenshot } from './harness.mjs';

let server;
let browser;
let page;
let robotPort;
const { skip } = dashboardFixture({}, (f) => ({ server, browser, page } = f));

// A session moving along x in lane y (x = 0.1 t, y = lane) from (0, lane), so that the
// sessions of a test are apart on the map.
function laneConfig(lane, extra = {}) {
  return {
    duration: 120,
    initial_pose: { x: 0, y: lane, theta: 0 },
    trajectory: { x: { curve: 't', amplitude: 0.1, frequency: 1 }, y: { curve: '1', amplitude: lane, frequency: 1 }, point_speed: 0.3 },
    ...extra,
  };
}

async function session(config, { robot = null, start = true } = {}) {
  const created = await rest(server, 'POST', '/api/v1/sessions', config);
  assert.equal(created.status, 201, created.text);
  const { id } = created.json;
  if (robot) assert.equal((await rest(server, 'POST', `/api/v1/sessions/${id}/bind`, { robot })).status, 200);
  if (start) assert.equal((await rest(server, 'POST', `/api/v1/sessions/${id}/start`, { rate: 1 })).status, 200);
  return id;
}

async function robotConnected(id) {
  for (let i = 0; i < 200; i++) {
    const r = await rest(server, 'GET', `/api/v1/robots/${id}`);
    if (r.status === 200 && r.json.connected) return;
    await new Promise((resolve) => setTimeout(resolve, 25));
  }
  throw new Error(`${id} did not connect`);
}

async function showSessions() {
  await page.click('.view-tab[data-view=sessions]');
  await page.waitForSelector('#view-sessions:not([hidden]) #fleet-map');
}

// The colour drawn at the centre of a session's marker on the map, and where it is.
function markerPixel(id) {
  return page.evaluate((sid) => {
    const map = window.ddrive.fleetMap;
    const at = map.positionOf(sid);
    if (!at) return null;
    const d = map.dpr;
    const [r, g, b] = map.ctx.getImageData(Math.round(at[0] * d), Math.round(at[1] * d), 1, 1).data;
    return { at, rgb: [r, g, b] };
  }, id);
}

const sessionsAlive = [];
test.after(async () => {
  for (const id of sessionsAlive) await rest(server, 'DELETE', `/api/v1/sessions/${id}`).catch(() => {});
});

test('the map shows every running session, coloured by state, robots apart from simulated ones; hover, click and keys open one', { skip }, async () => {
  // The dashboard reads the fleet stream's lean map view (fleet_map messages), not the full one.
  assert.equal(await page.evaluate(() => window.ddrive.fleetView()), 'map');
  robotPort = await server.robotPort();
  const robot = fakeRobot(robotPort, 'fake-1');
  await robot.connected;
  await robotConnected('fake-1');
  const running = await session(laneConfig(1));
  const paused = await session(laneConfig(0));
  const onRobot = await session(laneConfig(-1), { robot: 'fake-1' });
  sessionsAlive.push(running, paused, onRobot);
  await page.waitForTimeout(300);
  assert.equal((await rest(server, 'POST', `/api/v1/sessions/${paused}/pause`)).status, 200);
  await showSessions();
  await page.waitForFunction((ids) => ids.every((id) => window.ddrive.fleetMap.positionOf(id)), [running, paused, onRobot]);
  await page.waitForFunction((id) => window.ddrive.fleetMap.entries.get(id)?.s.state === 'paused', paused);
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

  // Lanes apart on the map: y = 1 above y = 0 above y = -1 (the canvas's y grows down).
  const [a, b, c] = await Promise.all([running, paused, onRobot].map(markerPixel));
  assert.ok(a.at[1] < b.at[1] && b.at[1] < c.at[1], `lanes in order: ${a.at[1]}, ${b.at[1]}, ${c.at[1]}`);
  // A simulated robot is an outline (white inside), a real one filled in its state's colour:
  // running green #2e7d32 for the robot.
  assert.deepEqual(a.rgb, [255, 255, 255], 'a simulated marker is hollow');
  assert.deepEqual(b.rgb, [255, 255, 255], 'a simulated marker is hollow');
  assert.deepEqual(c.rgb, [0x2e, 0x7d, 0x32], 'the robot marker is filled in the running colour');
  // The paused one is drawn in the paused colour (#a86400), the running one in green.
  const ring = (id, colour) => page.evaluate(([sid, want]) => {
    const map = window.ddrive.fleetMap;
    const [x, y] = map.positionOf(sid);
    const d = map.dpr;
    const { data } = map.ctx.getImageData(Math.round((x - 10) * d), Math.round((y - 10) * d), Math.round(20 * d), Math.round(20 * d));
    let n = 0;
    for (let i = 0; i < data.length; i += 4) if (Math.abs(data[i] - want[0]) + Math.abs(data[i + 1] - want[1]) + Math.abs(data[i + 2] - want[2]) < 40) n += 1;
    return n;
  }, [id, colour]);
  assert.ok(await ring(paused, [0xa8, 0x64, 0x00]) > 10, 'the paused marker in amber');
  assert.ok(await ring(running, [0x2e, 0x7d, 0x32]) > 10, 'the running marker in green');
  assert.equal(await ring(paused, [0x2e, 0x7d, 0x32]), 0, 'no green around the paused one');
  await screenshot(page, 'fleet-map');

  // Hover: the figures of the paused session (they hold still), as the API has them.
  const box = await page.locator('#fleet-map').boundingBox();
  await page.mouse.move(box.x + b.at[0], box.y + b.at[1]);
  await page.waitForSelector('#fleet-tip:not([hidden])');
  const summary = (await rest(server, 'GET', `/api/v1/sessions/${paused}`)).json;
  const tip = await page.textContent('#fleet-tip');
  assert.ok(tip.includes(`session ${paused} · paused`), tip);
  assert.ok(tip.includes(`error ${summary.frame.error.toFixed(3)} m`), tip);
  assert.ok(tip.includes(`saturated ${(100 * summary.saturated_fraction).toFixed(0)} % of the run`), tip);
  assert.ok(tip.includes('simulated (ideal)'), tip);
  // The robot's link figures.
  await page.mouse.move(box.x + c.at[0], box.y + c.at[1]);
  await page.waitForFunction(() => document.querySelector('#fleet-tip').textContent.includes('robot fake-1'));
  await page.waitForFunction(() => /link connected · latency \d+\.\d ms · \d+ lines\/s/.test(document.querySelector('#fleet-tip').textContent));
  await screenshot(page, 'fleet-map-hover');

  // A click opens the session in the Simulation view (where its marker is now: it moves).
  const now = await markerPixel(running);
  await page.mouse.click(box.x + now.at[0], box.y + now.at[1]);
  await page.waitForFunction((id) => window.ddrive.run.id === id && !document.querySelector('#view-sim').hidden, running);

  // So do the arrow keys and Enter on the map.
  await showSessions();
  await page.focus('#fleet-map');
  for (let i = 0; i < 5 && (await page.evaluate(() => window.ddrive.fleetMap.hover)) !== onRobot; i++) await page.keyboard.press('ArrowRight');
  assert.equal(await page.evaluate(() => window.ddrive.fleetMap.hover), onRobot, 'the keys reach every robot');
  // The key picks at once; the figures are drawn on the next animation frame (until then the
  // tip shows the session the pointer last hovered, if any).
  await page.waitForFunction((id) => {
    const tip = document.querySelector('#fleet-tip');
    return !tip.hidden && tip.textContent.startsWith(`session ${id} · `);
  }, onRobot);
  await page.keyboard.press('Enter');
  await page.waitForFunction((id) => window.ddrive.run.id === id && !document.querySelector('#view-sim').hidden, onRobot);

  // The Robots view has the map and the alerts too.
  await page.click('.view-tab[data-view=robots]');
  await page.waitForSelector('#view-robots:not([hidden]) #fleet-map');
  await page.waitForFunction((id) => window.ddrive.fleetMap.positionOf(id) !== null, onRobot);
  for (const id of [running, paused, onRobot]) assert.equal((await rest(server, 'POST', `/api/v1/sessions/${id}/stop`)).status, 200);
  // Ended sessions leave the map unless asked for.
  await page.waitForFunction((ids) => ids.every((id) => window.ddrive.fleetMap.positionOf(id) === null), [running, paused, onRobot]);
  await page.check('#map-ended');
  await page.waitForFunction((ids) => ids.every((id) => window.ddrive.fleetMap.positionOf(id) !== null), [running, paused, onRobot]);
  await page.uncheck('#map-ended');
  robot.close();
  assert.deepEqual(browser.errors, []);
});

// Waits for the alert `key` and returns its item's {text, seq, kind}.
async function alertShown(key) {
  await page.waitForSelector(`#alerts li[data-key="${key}"]`, { timeout: 10000 });
  return page.$eval(`#alerts li[data-key="${key}"]`, (li) => ({ text: li.textContent, seq: Number(li.dataset.seq), kind: li.dataset.kind }));
}
const alertGone = (key) => page.waitForSelector(`#alerts li[data-key="${key}"]`, { state: 'detached', timeout: 10000 });

test('error and saturation above the thresholds the user sets raise alerts that clear with their cause', { skip }, async () => {
  await showSessions();
  await page.fill('#th-error', '0.001');
  await page.fill('#th-saturation', '10');
  // The default figure-8 asks up to about 1.4 m/s of a plant capped at 0.388 m/s.
  const capped = await session({ duration: 60, constraints: { enabled: true } });
  sessionsAlive.push(capped);
  const error = await alertShown(`error:${capped}`);
  assert.match(error.text, new RegExp(`Session ${capped}: error \\d\\.\\d{3} m, above 0\\.001 m`));
  const saturation = await alertShown(`saturation:${capped}`);
  assert.match(saturation.text, /% of the last 20 steps saturated, above 10 %/);
  assert.ok(await page.isVisible('#alert-pill'), 'the top bar counts the alerts');
  await screenshot(page, 'fleet-alerts');
  // A threshold above the figure clears its alert, at once.
  await page.fill('#th-error', '100');
  await alertGone(`error:${capped}`);
  // Ending the session ends the saturation.
  assert.equal((await rest(server, 'POST', `/api/v1/sessions/${capped}/stop`)).status, 200);
  await alertGone(`saturation:${capped}`);
  await page.fill('#th-error', '0.2');
  await page.fill('#th-saturation', '50');
  // The thresholds are kept for the next visit.
  assert.deepEqual(await page.evaluate(() => JSON.parse(localStorage.getItem('ddrive.alerts'))), { error: 0.2, saturation: 0.5, latency: 100, twin: 0.03 });
});

test('a fault raises its alert with the first fleet message that reports it; it clears when the session goes, the robot\'s link alert when it is back', { skip }, async () => {
  await showSessions();
  robotPort ??= await server.robotPort();
  const robot = fakeRobot(robotPort, 'fake-2');
  await robot.connected;
  await robotConnected('fake-2');
  await page.evaluate(() => window.ddrive.robots.refresh());
  const id = await session(laneConfig(2), { robot: 'fake-2' });
  sessionsAlive.push(id);
  await page.waitForFunction((sid) => window.ddrive.fleetMap.entries.get(sid)?.s.state === 'running', id);
  // Which fleet message first says the session faulted, and when the page had it.
  await page.evaluate((sid) => {
    const { alerts } = window.ddrive;
    const setSessions = alerts.setSessions.bind(alerts);
    alerts.setSessions = (list, seq) => {
      if (!window.firstFault && list.some((s) => s.id === sid && s.state === 'faulted')) window.firstFault = { seq, at: performance.timeOrigin + performance.now() };
      setSessions(list, seq);
    };
  }, id);
  const dropped = Date.now();
  robot.close();  // the link drops mid-run: the session faults
  const fault = await alertShown(`fault:${id}`);
  const first = await page.evaluate(() => window.firstFault);
  assert.equal(fault.seq, first.seq, 'shown with the first message that reports the fault');
  assert.equal(fault.text, `Session ${id} faulted on fake-2 Open session ${id} Show robot fake-2`);
  const since = await page.evaluate((key) => performance.timeOrigin + window.ddrive.alerts.current.get(key).since, `fault:${id}`);
  test.diagnostic?.(`alert ${Math.round(since - dropped)} ms after the link dropped`);
  console.log(`# fault alert ${Math.round(since - dropped)} ms after the link dropped (${Math.round(first.at - dropped)} ms to the fleet message)`);
  assert.equal((await rest(server, 'GET', `/api/v1/sessions/${id}`)).json.state, 'faulted');
  // The robot's link is lost too (the robot_disconnected event).
  const lost = await alertShown('link:fake-2');
  assert.match(lost.text, /^Robot fake-2: link lost/);
  await screenshot(page, 'fleet-fault-alert');
  // The robot alert links to the robot in the Robots view.
  await page.click('#alerts li[data-key="link:fake-2"] button[data-target=robot]');
  await page.waitForSelector('#view-robots:not([hidden])');
  await page.waitForSelector('#robots-body tr[data-kind=robot][data-id="fake-2"]');
  // Deleting the faulted session clears its alert; the robot coming back clears the other.
  assert.equal((await rest(server, 'DELETE', `/api/v1/sessions/${id}`)).status, 204);
  await alertGone(`fault:${id}`);
  assert.ok(await page.$('#alerts li[data-key="link:fake-2"]'), 'the robot is still away');
  const back = fakeRobot(robotPort, 'fake-2');
  await back.connected;
  await alertGone('link:fake-2');
  back.close();
  await alertShown('link:fake-2');
  assert.deepEqual(browser.errors, []);
});

test('a robot\'s command latency above the threshold raises an alert that clears when the acknowledgements come quick again', { skip }, async () => {
  await showSessions();
  robotPort ??= await server.robotPort();
  const robot = fakeRobot(robotPort, 'fake-3', { ackDelay: 300 });
  await robot.connected;
  await robotConnected('fake-3');
  const id = await session(laneConfig(-2), { robot: 'fake-3' });
  sessionsAlive.push(id);
  const latency = await alertShown('latency:fake-3');
  assert.match(latency.text, /^Robot fake-3: command latency \d+ ms, above 100 ms/);
  const link = (await rest(server, 'GET', `/api/v1/sessions/${id}`)).json.link;
  assert.ok(link.command_latency_ms > 100, `the server measures it too: ${link.command_latency_ms} ms`);
  robot.setAckDelay(0);
  await alertGone('latency:fake-3');
  assert.ok((await rest(server, 'GET', `/api/v1/sessions/${id}`)).json.link.command_latency_ms <= 100);
  // The software stop latched is an alert until it is released.
  assert.equal((await rest(server, 'POST', '/api/v1/estop', { engaged: true })).status, 200);
  const estop = await alertShown('estop');
  assert.match(estop.text, /^Software stop engaged/);
  assert.equal((await rest(server, 'POST', '/api/v1/estop', { engaged: false })).status, 200);
  await alertGone('estop');
  robot.close();
  assert.deepEqual(browser.errors, []);
});
