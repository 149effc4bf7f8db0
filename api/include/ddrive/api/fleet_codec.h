// The fleet stream's periodic summary in its two views (api/openapi.yaml, FleetMessage and
// FleetMapMessage). The full view is every session's summary with its latest frame; the map
// view is what a map of the fleet, its alerts and its table show of each session, one array
// per field, with the figures rounded to what a supervisor reads: about a sixth of the bytes.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "ddrive/api/registry.h"

namespace ddrive::api {

enum class FleetView { kFull, kMap };

// The view a fleet stream client asks for with `view` in its query string: absent or "full",
// or "map".
// @throws ApiError 422 for any other value.
FleetView fleet_view_from_query(std::string_view query);

// Appends {"type":"fleet","sessions":[SessionSummary...],"estop":bool}, the sessions in order.
void append_fleet_message(std::string& out, const std::vector<SessionSnapshot>& sessions,
                          bool estop);

// Appends {"type":"fleet_map","estop":bool,"sessions":{"id":[...],"state":[...],"mode":[...],
// "plant":[...],"robot":[...],"step":[...],"stop_reason":[...],"t":[...],"x":[...],"y":[...],
// "theta":[...],"error":[...],"saturated_fraction":[...],"saturated_recent":[...],
// "link":[...]}}: entry i of every array is sessions[i]. t, x, y, theta and error are those of
// the latest frame (SessionSnapshot::latest), null before the first: t to 1 ms [s], x, y and
// error to 0.1 mm [m], theta to 1e-4 [rad]; the saturated shares to 1e-4; a link's command
// latency to 0.01 [ms] and its line rate to 0.1 [lines/s].
void append_fleet_map_message(std::string& out, const std::vector<SessionSnapshot>& sessions,
                              bool estop);

// Appends `value` with at most `decimals` (0..9) digits after the point, trailing zeros and a
// trailing point dropped (1.5000 -> 1.5, 2.0000 -> 2, -0.00001 -> 0). A non-finite value is
// written as 0, as the frame codec does (frames never hold one).
void append_rounded(std::string& out, double value, int decimals);

}  // namespace ddrive::api
