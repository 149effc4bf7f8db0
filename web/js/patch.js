// JSON merge patches (RFC 7396): a tuned variant merged into the form's config, which keeps
// its own fields as typed (a robot's name for its plant). A scorecard row's config comes from
// the server (POST /api/v1/scorecard/run-config), which holds the motor-field rule.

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
