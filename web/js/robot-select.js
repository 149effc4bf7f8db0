// The tracking form's robot choice (#f-robot) and what it sets: the run button's label, and the
// rate, since a robot runs in real time (the server refuses other rates for it).

const $ = (id) => document.getElementById(id);

// The choice's options: "Simulated" and the connected robots nothing drives (the one chosen
// stays listed while it drives the run shown, `runId`).
export function syncRobotSelect(robotsView, runId) {
  const select = $('f-robot');
  const chosen = select.value;
  const ids = robotsView.available().map((r) => String(r.id));
  if (chosen && !ids.includes(chosen) && robotsView.robots.has(chosen)) ids.push(chosen);
  const want = ['', ...ids.sort()];
  const have = [...select.options].map((o) => o.value);
  if (want.join('\n') !== have.join('\n')) {
    select.replaceChildren(...want.map((id) => {
      const option = document.createElement('option');
      option.value = id;
      option.textContent = id || 'Simulated';
      return option;
    }));
    select.value = want.includes(chosen) ? chosen : '';
    if (select.value !== chosen) select.dispatchEvent(new Event('change'));
  }
  for (const option of select.options) {
    const r = robotsView.robots.get(option.value);
    option.disabled = !!r && (!r.connected || (!!r.driver && r.session !== runId));
  }
}

// The choice's events: the robot list is fetched when the choice is about to be made, not
// polled; choosing a robot sets the rate to 1x and disables the others.
export function wireRobotSelect(robotsView) {
  const select = $('f-robot');
  select.addEventListener('focus', () => robotsView.refresh());
  select.addEventListener('pointerdown', () => robotsView.refresh());
  select.addEventListener('change', () => {
    const robot = select.value;
    $('plot-btn').textContent = robot ? `Plot path on ${robot}` : 'Plot path';
    const rate = $('rate');
    if (robot) rate.value = '1';
    for (const option of rate.options) option.disabled = !!robot && option.value !== '1';
    rate.title = robot ? 'A robot runs in real time: 1×' : '';
  });
}
