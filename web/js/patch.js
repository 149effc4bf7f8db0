// JSON merge patches (RFC 7396) and the config of one scorecard run, as the server makes it
// (api/src/scorecard.cc decode_suite and api/src/config_json.cc patch_config), so that a row
// of the scorecard opens the very run it scored through POST /api/v1/simulate.

const isObject = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);
const clone = (v) => JSON.parse(JSON.stringify(v));

// RFC 7396 section 2: an object patch merges member by member (null removes), anything else
// replaces the target. Returns a new value; neither argument is changed.
export function mergePatch(target, patch) {
  if (!isObject(patch)) return clone(patch);
  const out = isObject(target) ? clone(target) : {};
  for (const [key, value] of Object.entries(patch)) {
    if (value === null) delete out[key];
    else out[key] = mergePatch(out[key], value);
  }
  return out;
}

// A patch's motor slope or deadband replaces the base's per-wheel (and per-direction) ones it
// covers, rather than hiding behind them: as the server's clear_overridden_motor_fields.
function clearOverriddenMotorFields(baseMotor, patchMotor) {
  if (!isObject(baseMotor) || !isObject(patchMotor)) return;
  for (const key of ['slope', 'deadband']) {
    for (const side of ['left', 'right']) {
      const wheel = baseMotor[side];
      if (!isObject(wheel)) continue;
      const general = key in patchMotor;
      const perWheel = isObject(patchMotor[side]) && key in patchMotor[side];
      if (general) delete wheel[key];
      for (const way of ['forward', 'reverse']) {
        if ((general || perWheel) && isObject(wheel[way])) delete wheel[way][key];
      }
    }
  }
}

// A config with a variant's patch merged in (the server's patch_config).
export function patchConfig(config, patch) {
  const base = clone(config);
  if (isObject(patch?.constraints) && 'motor' in patch.constraints && isObject(base.constraints)) {
    clearOverriddenMotorFields(base.constraints.motor, patch.constraints.motor);
  }
  return mergePatch(base, patch ?? {});
}

// The config of the run (scenario i, variant j, seed s) of a suite as sent: the scenario's
// config, the variant's patch merged in, the seed at /plant/seed of a realistic scenario (the
// report's plants draw nothing at random).
export function suiteRunConfig(suite, scenario, variant, seed) {
  const patch = suite.variants?.[variant]?.patch ?? {};
  const config = patchConfig(suite.scenarios[scenario].config, patch);
  if (isObject(config.plant)) config.plant.seed = seed;
  return config;
}
