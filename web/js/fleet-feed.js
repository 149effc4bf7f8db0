// The fleet stream's fan-out: every message of /api/v1/stream/fleet to the views that show a
// part of it (the sessions table, the fleet map, the alerts, the software stop, the robots).

import { FleetStream } from './stream.js';

// The fleet stream's lean map view; ?fleet_view=full in the page's URL takes the full
// summaries instead (the benchmark's peer, tests/web/fleet-perf.test.mjs).
const FLEET_VIEW = new URLSearchParams(window.location.search).get('fleet_view') === 'full' ? 'full' : 'map';

// views: { sessionsView, fleetMap, alerts, softwareStop, robotsView }. Returns the open stream.
export function openFleetFeed(api, { sessionsView, fleetMap, alerts, softwareStop, robotsView }) {
  const sessionsChanged = (seq) => alerts.setSessions([...sessionsView.sessions.values()], seq);
  return new FleetStream(api, {
    view: FLEET_VIEW,
    onFleet: (summaries, estop, seq) => {
      sessionsView.setAll(summaries);
      fleetMap.update(summaries);
      alerts.setSessions(summaries, seq);
      softwareStop.set(estop);
      alerts.setEstop(estop, seq);
    },
    onState: (event, seq) => {
      sessionsView.state(event);
      fleetMap.state(event);
      sessionsChanged(seq);
    },
    onCreated: (summary, seq) => {
      sessionsView.created(summary);
      sessionsChanged(seq);
    },
    onDeleted: (id, seq) => {
      sessionsView.deleted(id);
      fleetMap.deleted(id);
      sessionsChanged(seq);
    },
    onEstop: (engaged, seq) => { softwareStop.set(engaged); alerts.setEstop(engaged, seq); },
    // Robots connecting or leaving, and calibration progress.
    onEvent: (event, seq) => {
      robotsView.event(event);
      if (event.event === 'robot_connected' || event.event === 'robot_disconnected') {
        alerts.robotEvent(String(event.robot), event.event === 'robot_connected', seq);
      }
    },
  });
}
