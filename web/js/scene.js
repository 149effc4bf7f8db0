// The main plot's scene: what of a config the field draws (mode, waypoints and tolerance, the
// point of a point trajectory, the robot and its initial pose), and which config that is.

// The robot drawn when the config names none: the report's [m].
const DEFAULT_ROBOT = { wheel_radius: 0.0325, half_track: 0.063 };

// The scene of `config`; `editable`: its waypoints can be added, moved and removed.
export function sceneFrom(config, editable) {
  const t = config.trajectory || {};
  const point = config.mode === 'trajectory' && t.x?.curve === '1' && t.y?.curve === '1'
    ? [Number(t.x.amplitude) || 0, Number(t.y.amplitude) || 0] : null;
  return {
    mode: config.mode,
    waypoints: config.mode === 'path' ? (config.path?.waypoints || []).map((p) => [...p]) : [],
    tolerance: Number(config.tolerance) || 0,
    point,
    robot: config.robot || DEFAULT_ROBOT,
    pose: {
      x: Number(config.initial_pose?.x) || 0,
      y: Number(config.initial_pose?.y) || 0,
      theta: Number(config.initial_pose?.theta) || 0,
    },
    editable,
  };
}

// The main plot shows the form while no run is shown, and the run's config while one is (a
// live run, or a recorded one); only the form's path is editable.
export function shownScene(controller, form) {
  const { run } = controller;
  const shown = (controller.running() || run.record) && run.config;
  const config = shown ? run.config : form.read();
  return sceneFrom(config, form.mode === 'path' && !shown);
}
