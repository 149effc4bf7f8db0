#include "ddrive/api/stream_codec.h"

#include "ddrive/api/json_input.h"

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
