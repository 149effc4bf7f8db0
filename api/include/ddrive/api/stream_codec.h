// The WebSocket messages of the session and fleet streams (api/openapi.yaml, the
// x-websocket section), one function per kind, each appending one compact JSON message to
// `out`. The server composes none itself: a message's shape lives here and in the spec only.
#pragma once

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
