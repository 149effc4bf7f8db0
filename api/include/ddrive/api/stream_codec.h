// The WebSocket messages of the session and fleet streams (api/openapi.yaml, the
// x-websocket section), one function per kind, each appending one compact JSON message to
// `out`. The server composes none itself: a message's shape lives here and in the spec only.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "ddrive/api/frame_codec.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/registry.h"

namespace ddrive::api {

// {"type":"hello","session":Summary,"config":Config|null,"frames":[Frame...]}: a session
// stream's first message, the run so far. `frames` is any range of Frame.
template <class Frames>
void append_hello_message(std::string& out, const SessionSnapshot& session, const Frames& frames);

// {"type":"frame","frame":Frame}
void append_frame_message(std::string& out, const Frame& frame);
// The Frame object inside a message append_frame_message() wrote.
std::string_view frame_in_message(std::string_view frame_message);

// {"type":"config","config":Config}, from the config's encoded JSON.
void append_config_message(std::string& out, std::string_view config_json);

// {"type":"state","id","state","rate","step","stop_reason","fault"[,"metrics"]}
void append_state_message(std::string& out, const SessionSnapshot& session);

// {"type":"created","session":Summary}
void append_created_message(std::string& out, const SessionSnapshot& session);

// {"type":"deleted","id":ID}
void append_deleted_message(std::string& out, std::string_view id);

// {"type":"estop","engaged":bool}
void append_estop_message(std::string& out, bool engaged);

// {"type":"event","event":NAME, ...fields}: `fields` an object (anything else is ignored).
void append_event_message(std::string& out, std::string_view event, const nlohmann::json& fields);

// {"type":"error","title","status","detail"[,"pointer","errors"]}: the problem document's
// fields in a message envelope, for a client message the server refuses.
void append_error_message(std::string& out, const Problem& problem);

// The fleet stream's periodic summary in its two views (FleetMessage and FleetMapMessage).
// The full view is every session's summary with its latest frame; the map view is what a map
// of the fleet, its alerts and its table show of each session, one array per field, with the
// figures rounded to what a supervisor reads: about an eighth of the bytes.
enum class FleetView { kFull, kMap };

// The view a fleet stream client asks for with `view` in its query string: absent or "full",
// or "map".
// @throws ApiError 422 for any other value.
FleetView fleet_view_from_query(std::string_view query);

// The fleet tick a summary was made at: the server makes one every 200 ms from its start, tick
// k at the start's time plus k * 200 ms, so a client measures a summary's lateness against its
// own tick's time, and a gap in the numbers is summaries it was not sent (dropped, oldest
// first, for a client that did not read them in time).
struct FleetTick {
  std::uint64_t number = 0;  // ticks since the server started, 0 before the first
  std::int64_t time = 0;     // [ms since the Unix epoch] the tick's scheduled time
};

// Appends {"type":"fleet","tick":N,"tick_time":T,"sessions":[SessionSummary...],"estop":bool},
// the sessions in order.
void append_fleet_message(std::string& out, const std::vector<SessionSnapshot>& sessions,
                          bool estop, const FleetTick& tick);

// Appends {"type":"fleet_map","tick":N,"tick_time":T,"estop":bool,"sessions":{"id":[...],
// "state":[...],"mode":[...],"plant":[...],"robot":[...],"step":[...],"stop_reason":[...],
// "t":[...],"x":[...],"y":[...],"theta":[...],"error":[...],"twin_error":[...],
// "saturated_fraction":[...],"saturated_recent":[...],"link":[...]}}: entry i of every array is
// sessions[i]. t, x, y, theta and error are those of the latest frame (SessionSnapshot::latest),
// null before the first: t to 1 ms [s], x, y and error to 0.1 mm [m], theta to 1e-4 [rad]; the
// saturated shares to 1e-4; a link's command latency to 0.01 [ms] and its line rate to 0.1
// [lines/s]. twin_error [m, to 0.1 mm] is the latest frame's when the session runs the robot's
// twin, else null.
void append_fleet_map_message(std::string& out, const std::vector<SessionSnapshot>& sessions,
                              bool estop, const FleetTick& tick);

// Appends `value` with at most `decimals` (0..9) digits after the point, trailing zeros and a
// trailing point dropped (1.5000 -> 1.5, 2.0000 -> 2, -0.00001 -> 0). A non-finite value is
// written as 0, as the frame codec does (frames never hold one).
void append_rounded(std::string& out, double value, int decimals);

namespace detail {
// {"type":"hello","session":{...},"config":{...},"frames":[
void append_hello_prefix(std::string& out, const SessionSnapshot& session);
}  // namespace detail

template <class Frames>
void append_hello_message(std::string& out, const SessionSnapshot& session, const Frames& frames) {
  detail::append_hello_prefix(out, session);
  bool first = true;
  for (const Frame& frame : frames) {
    if (!first) out += ',';
    first = false;
    append_frame_json(out, frame);
  }
  out += "]}";
}

}  // namespace ddrive::api
