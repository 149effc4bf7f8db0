#include "ddrive/api/stream_codec.h"

#include <charconv>
#include <cmath>
#include <optional>

#include "ddrive/api/http.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"

namespace ddrive::api {
namespace {

constexpr std::string_view kFramePrefix = R"({"type":"frame","frame":)";

}  // namespace

void append_frame_message(std::string& out, const Frame& frame) {
  out += kFramePrefix;
  append_frame_json(out, frame);
  out += '}';
}

std::string_view frame_in_message(std::string_view frame_message) {
  if (!frame_message.starts_with(kFramePrefix) || !frame_message.ends_with('}')) return {};
  return frame_message.substr(kFramePrefix.size(), frame_message.size() - kFramePrefix.size() - 1);
}

void append_config_message(std::string& out, std::string_view config_json) {
  out += R"({"type":"config","config":)";
  out += config_json;
  out += '}';
}

void append_state_message(std::string& out, const SessionSnapshot& session) {
  out += R"({"type":"state",)";
  append_state_members(out, session);
  if (session.metrics_json) {
    out += ",\"metrics\":";
    out += *session.metrics_json;
  }
  out += '}';
}

void append_created_message(std::string& out, const SessionSnapshot& session) {
  out += R"({"type":"created","session":)";
  append_summary_json(out, session);
  out += '}';
}

void append_deleted_message(std::string& out, std::string_view id) {
  out += R"({"type":"deleted","id":)";
  append_json_string(out, id);
  out += '}';
}

void append_estop_message(std::string& out, bool engaged) {
  out += R"({"type":"estop","engaged":)";
  out += engaged ? "true" : "false";
  out += '}';
}

void append_event_message(std::string& out, std::string_view event, const nlohmann::json& fields) {
  nlohmann::json message = fields.is_object() ? fields : nlohmann::json::object();
  message["type"] = "event";
  message["event"] = std::string(event);
  out += dump(message);
}

void append_error_message(std::string& out, const Problem& problem) {
  out += R"({"type":"error")";
  append_problem_members(out, problem);
  out += '}';
}

namespace detail {

void append_hello_prefix(std::string& out, const SessionSnapshot& session) {
  out += R"({"type":"hello","session":)";
  append_summary_json(out, session);
  out += ",\"config\":";
  out += session.config_json ? std::string_view(*session.config_json) : std::string_view("null");
  out += ",\"frames\":[";
}

}  // namespace detail
}  // namespace ddrive::api

// ---- the fleet summary, in its two views

namespace ddrive::api {
namespace {

// The map view's precision, in digits after the point: [s] 1 ms, [m] 0.1 mm, [rad] 1e-4,
// shares 1e-4 (the table shows 0.1 %), [ms] 0.01, [lines/s] 0.1.
constexpr int kTimeDecimals = 3;
constexpr int kPositionDecimals = 4;
constexpr int kAngleDecimals = 4;
constexpr int kShareDecimals = 4;
constexpr int kLatencyDecimals = 2;
constexpr int kLineRateDecimals = 1;

// One column: "name":[v0,v1,...], each value appended by `write(out, session)`.
template <typename Write>
void append_column(std::string& out, std::string_view name,
                   const std::vector<SessionSnapshot>& sessions, Write&& write) {
  out += '"';
  out += name;
  out += "\":[";
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    if (i > 0) out += ',';
    write(out, sessions[i]);
  }
  out += ']';
}

void append_quoted(std::string& out, std::string_view plain) {
  out += '"';
  out += plain;
  out += '"';
}

void append_integer(std::string& out, long value) {
  char buffer[24];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

// ,"tick":N,"tick_time":T: first after the type, so a client reads them without the rest.
void append_tick(std::string& out, const FleetTick& tick) {
  char buffer[24];
  out += ",\"tick\":";
  out.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, tick.number).ptr);
  out += ",\"tick_time\":";
  out.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, tick.time).ptr);
}

}  // namespace

FleetView fleet_view_from_query(std::string_view query) {
  const std::optional<std::string> view = query_param(query, "view");
  if (!view || *view == "full") return FleetView::kFull;
  if (*view == "map") return FleetView::kMap;
  throw ApiError(422, "query parameter 'view' must be full or map");
}

void append_rounded(std::string& out, double value, int decimals) {
  if (!std::isfinite(value)) value = 0.0;
  char buffer[352];  // fixed notation of the largest double (309 digits) and 9 decimals
  const std::to_chars_result result =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  const char* end = result.ptr;
  if (decimals > 0) {
    while (end[-1] == '0') --end;
    if (end[-1] == '.') --end;
  }
  // A negative value that rounds to zero: "-0" reads back as 0 but is a byte longer.
  if (end - buffer == 2 && buffer[0] == '-' && buffer[1] == '0') {
    out += '0';
    return;
  }
  out.append(buffer, static_cast<std::size_t>(end - buffer));
}

void append_fleet_message(std::string& out, const std::vector<SessionSnapshot>& sessions,
                          bool estop, const FleetTick& tick) {
  out += R"({"type":"fleet")";
  append_tick(out, tick);
  out += R"(,"sessions":[)";
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    if (i > 0) out += ',';
    append_summary_json(out, sessions[i]);
  }
  out += "],\"estop\":";
  out += estop ? "true" : "false";
  out += '}';
}

namespace {

using Session = SessionSnapshot;

// The sessions' own columns: id, state, mode, plant, robot, step and stop_reason.
void append_identity_columns(std::string& out, const std::vector<Session>& sessions) {
  append_column(out, "id", sessions,
                [](std::string& o, const Session& s) { append_json_string(o, s.id); });
  out += ',';
  append_column(out, "state", sessions,
                [](std::string& o, const Session& s) { append_quoted(o, state_name(s.state)); });
  out += ',';
  append_column(out, "mode", sessions, [](std::string& o, const Session& s) {
    append_quoted(o, s.mode == Mode::kPath ? "path" : "trajectory");
  });
  out += ',';
  append_column(out, "plant", sessions,
                [](std::string& o, const Session& s) { append_quoted(o, s.plant); });
  out += ',';
  append_column(out, "robot", sessions,
                [](std::string& o, const Session& s) { append_json_string_or_null(o, s.robot); });
  out += ',';
  append_column(out, "step", sessions,
                [](std::string& o, const Session& s) { append_integer(o, s.step); });
  out += ',';
  append_column(out, "stop_reason", sessions, [](std::string& o, const Session& s) {
    if (s.stop_reason == StopReason::kNone) {
      o += "null";
    } else {
      append_quoted(o, stop_reason_name(s.stop_reason));
    }
  });
}

// The latest frame's figures, each column after a comma: t, x, y, theta, error, null before
// the first frame; twin_error, null without a frame or without a twin.
void append_latest_columns(std::string& out, const std::vector<Session>& sessions) {
  const auto latest_column = [&](std::string_view name, double (*value)(const LatestPose&),
                                 int decimals) {
    out += ',';
    append_column(out, name, sessions, [&](std::string& o, const Session& s) {
      if (s.latest) {
        append_rounded(o, value(*s.latest), decimals);
      } else {
        o += "null";
      }
    });
  };
  latest_column(
      "t", [](const LatestPose& p) { return p.t; }, kTimeDecimals);
  latest_column(
      "x", [](const LatestPose& p) { return p.pose.x; }, kPositionDecimals);
  latest_column(
      "y", [](const LatestPose& p) { return p.pose.y; }, kPositionDecimals);
  latest_column(
      "theta", [](const LatestPose& p) { return p.pose.theta; }, kAngleDecimals);
  latest_column(
      "error", [](const LatestPose& p) { return p.error; }, kPositionDecimals);
  out += ',';
  append_column(out, "twin_error", sessions, [](std::string& o, const Session& s) {
    if (s.latest && s.latest->twin_error) {
      append_rounded(o, *s.latest->twin_error, kPositionDecimals);
    } else {
      o += "null";
    }
  });
}

// One session's link: {"connected", "command_latency_ms", "line_rate"}, null without one.
void append_link(std::string& out, const Session& s) {
  if (!s.link) {
    out += "null";
    return;
  }
  out += "{\"connected\":";
  out += s.link->connected ? "true" : "false";
  out += ",\"command_latency_ms\":";
  if (s.link->command_latency_ms) {
    append_rounded(out, *s.link->command_latency_ms, kLatencyDecimals);
  } else {
    out += "null";
  }
  out += ",\"line_rate\":";
  append_rounded(out, s.link->line_rate, kLineRateDecimals);
  out += '}';
}

}  // namespace

void append_fleet_map_message(std::string& out, const std::vector<SessionSnapshot>& sessions,
                              bool estop, const FleetTick& tick) {
  out += R"({"type":"fleet_map")";
  append_tick(out, tick);
  out += R"(,"estop":)";
  out += estop ? "true" : "false";
  out += ",\"sessions\":{";
  append_identity_columns(out, sessions);
  append_latest_columns(out, sessions);
  out += ',';
  append_column(out, "saturated_fraction", sessions, [](std::string& o, const Session& s) {
    append_rounded(o, s.saturated_fraction, kShareDecimals);
  });
  out += ',';
  append_column(out, "saturated_recent", sessions, [](std::string& o, const Session& s) {
    append_rounded(o, s.saturated_recent, kShareDecimals);
  });
  out += ',';
  append_column(out, "link", sessions, append_link);
  out += "}}";
}

}  // namespace ddrive::api
