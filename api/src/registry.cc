#include "ddrive/api/registry.h"

#include <cmath>

#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"

namespace ddrive::api {

std::string_view state_name(SessionState state) {
  switch (state) {
    case SessionState::kCreated:
      return "created";
    case SessionState::kRunning:
      return "running";
    case SessionState::kPaused:
      return "paused";
    case SessionState::kFinished:
      return "finished";
    case SessionState::kStopped:
      return "stopped";
    case SessionState::kFaulted:
      return "faulted";
  }
  return "unknown";
}

bool is_terminal(SessionState state) {
  return state == SessionState::kFinished || state == SessionState::kStopped ||
         state == SessionState::kFaulted;
}

Rate rate_from_json(const nlohmann::json& value, const std::string& pointer) {
  if (value.is_string() && value.get_ref<const std::string&>() == "max") return Rate{0};
  if (value.is_number()) {
    const double rate = value.get<double>();
    if (rate == 1.0 || rate == 2.0 || rate == 10.0) return Rate{static_cast<int>(rate)};
  }
  throw ApiError(422, "rate must be 1, 2, 10 or \"max\"", pointer);
}

void append_rate_json(std::string& out, Rate rate) {
  if (rate.is_max()) {
    out += "\"max\"";
  } else {
    out += std::to_string(rate.factor);
  }
}

void append_state_members(std::string& out, const SessionSnapshot& session) {
  out += "\"id\":";
  append_json_string(out, session.id);
  out += ",\"state\":\"";
  out += state_name(session.state);
  out += "\",\"rate\":";
  append_rate_json(out, session.rate);
  out += ",\"step\":";
  out += std::to_string(session.step);
  out += ",\"stop_reason\":";
  if (session.stop_reason == StopReason::kNone) {
    out += "null";
  } else {
    out += '"';
    out += stop_reason_name(session.stop_reason);
    out += '"';
  }
  out += ",\"fault\":";
  append_json_string_or_null(out, session.fault);
  // The binding is status too: a robot is bound between a session's created message and its
  // first run, and its alerts name it from the state messages that follow.
  out += ",\"robot\":";
  append_json_string_or_null(out, session.robot);
}

namespace {

void append_summary_fields(std::string& out, const SessionSnapshot& session) {
  append_state_members(out, session);
  out += ",\"mode\":\"";
  out += session.mode == Mode::kPath ? "path" : "trajectory";
  out += "\",\"plant\":\"";
  out += session.plant;
  out += "\",\"total_steps\":";
  out += std::to_string(session.total_steps);
  out += ",\"saturated_fraction\":";
  append_json_number(out, session.saturated_fraction);
  out += ",\"saturated_recent\":";
  append_json_number(out, session.saturated_recent);
  out += ",\"link\":";
  if (session.link) {
    out += "{\"connected\":";
    out += session.link->connected ? "true" : "false";
    out += ",\"command_latency_ms\":";
    if (session.link->command_latency_ms) {
      append_json_number(out, *session.link->command_latency_ms);
    } else {
      out += "null";
    }
    out += ",\"line_rate\":";
    append_json_number(out, session.link->line_rate);
    out += '}';
  } else {
    out += "null";
  }
  out += ",\"frame\":";
  if (session.frame_json.empty()) {
    out += "null";
  } else {
    out += session.frame_json;
  }
}

}  // namespace

void append_summary_json(std::string& out, const SessionSnapshot& session) {
  out += '{';
  append_summary_fields(out, session);
  out += '}';
}

void append_session_json(std::string& out, const SessionSnapshot& session) {
  out += '{';
  append_summary_fields(out, session);
  if (session.config_json) {
    out += ",\"config\":";
    out += *session.config_json;
  }
  if (session.feasibility_json) {
    out += ",\"feasibility\":";
    out += *session.feasibility_json;
  }
  if (session.metrics_json) {
    out += ",\"metrics\":";
    out += *session.metrics_json;
  }
  out += '}';
}

}  // namespace ddrive::api
