#include "ddrive/api/foxglove_protocol.h"

#include <cstring>

#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"

namespace ddrive::api::foxglove {
namespace {

using nlohmann::json;

void put_integer(std::string& out, std::uint64_t value) { out += std::to_string(value); }

std::uint32_t id_at(const json& value, const std::string& pointer) {
  if (!value.is_number_integer() && !value.is_number_unsigned()) {
    throw ApiError(422, pointer + " must be an integer", pointer);
  }
  if (value.is_number_unsigned()) {
    const auto id = value.get<std::uint64_t>();
    if (id <= 0xFFFFFFFFULL) return static_cast<std::uint32_t>(id);
  } else {
    const auto id = value.get<std::int64_t>();
    if (id >= 0 && id <= 0xFFFFFFFFLL) return static_cast<std::uint32_t>(id);
  }
  throw ApiError(422, pointer + " must be in [0, 4294967295]", pointer);
}

const json& array_at(const json& body, const char* key) {
  const auto it = body.find(key);
  const std::string pointer = std::string("/") + key;
  if (it == body.end()) throw ApiError(422, pointer + " is required", pointer);
  if (!it->is_array()) throw ApiError(422, pointer + " must be an array", pointer);
  return *it;
}

}  // namespace

bool offers_subprotocol(std::string_view header) {
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    std::string_view item = header.substr(0, comma);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) item.remove_suffix(1);
    if (item == kSubprotocol) return true;
    if (comma == std::string_view::npos) break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

void append_server_info(std::string& out, std::string_view name, std::string_view session_id) {
  out += R"({"op":"serverInfo","name":)";
  append_json_string(out, name);
  out += R"(,"capabilities":[],"metadata":{},"sessionId":)";
  append_json_string(out, session_id);
  out += '}';
}

void append_status(std::string& out, StatusLevel level, std::string_view message) {
  out += R"({"op":"status","level":)";
  put_integer(out, static_cast<std::uint64_t>(level));
  out += R"(,"message":)";
  append_json_string(out, message);
  out += '}';
}

std::string topic_name(std::string_view session, RunTopic topic) {
  std::string out = "/sessions/";
  out += session;
  out += '/';
  out += run_topic(topic).name;
  return out;
}

void append_advertise(std::string& out, std::span<const ChannelInfo> channels) {
  out += R"({"op":"advertise","channels":[)";
  bool first = true;
  for (const ChannelInfo& channel : channels) {
    if (!first) out += ',';
    first = false;
    const RunTopicInfo& info = run_topic(channel.topic);
    out += R"({"id":)";
    put_integer(out, channel.id);
    out += R"(,"topic":)";
    append_json_string(out, topic_name(channel.session, channel.topic));
    out += R"(,"encoding":"json","schemaName":)";
    append_json_string(out, info.schema_name);
    out += R"(,"schema":)";
    append_json_string(out, info.schema);
    out += R"(,"schemaEncoding":"jsonschema"})";
  }
  out += "]}";
}

void append_unadvertise(std::string& out, std::span<const std::uint32_t> channel_ids) {
  out += R"({"op":"unadvertise","channelIds":[)";
  bool first = true;
  for (const std::uint32_t id : channel_ids) {
    if (!first) out += ',';
    first = false;
    put_integer(out, id);
  }
  out += "]}";
}

ClientMessage parse_client_message(std::string_view text) {
  const json body = parse_json(text);
  if (!body.is_object()) throw ApiError(400, "a message must be a JSON object");
  const auto op = body.find("op");
  if (op == body.end() || !op->is_string()) throw ApiError(400, "/op must be a string", "/op");
  const std::string& name = op->get_ref<const std::string&>();
  ClientMessage message;
  if (name == "subscribe") {
    message.op = ClientMessage::Op::kSubscribe;
    const json& list = array_at(body, "subscriptions");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string pointer = "/subscriptions/" + std::to_string(i);
      const json& item = list[i];
      if (!item.is_object()) throw ApiError(422, pointer + " must be an object", pointer);
      const auto id = item.find("id");
      const auto channel = item.find("channelId");
      if (id == item.end()) throw ApiError(422, pointer + "/id is required", pointer + "/id");
      if (channel == item.end()) {
        throw ApiError(422, pointer + "/channelId is required", pointer + "/channelId");
      }
      message.subscriptions.emplace_back(id_at(*id, pointer + "/id"),
                                         id_at(*channel, pointer + "/channelId"));
    }
  } else if (name == "unsubscribe") {
    message.op = ClientMessage::Op::kUnsubscribe;
    const json& list = array_at(body, "subscriptionIds");
    for (std::size_t i = 0; i < list.size(); ++i) {
      message.unsubscriptions.push_back(id_at(list[i], "/subscriptionIds/" + std::to_string(i)));
    }
  } else {
    throw ApiError(422,
                   "op '" + name +
                       "' is not supported: this server takes subscribe and "
                       "unsubscribe",
                   "/op");
  }
  return message;
}

std::array<char, kMessageDataHeaderBytes> message_data_header(std::uint32_t subscription,
                                                              std::uint64_t time_ns) {
  std::array<char, kMessageDataHeaderBytes> header{};
  header[0] = 0x01;
  for (int i = 0; i < 4; ++i) {
    header[static_cast<std::size_t>(1 + i)] = static_cast<char>((subscription >> (8 * i)) & 0xFFU);
  }
  for (int i = 0; i < 8; ++i) {
    header[static_cast<std::size_t>(5 + i)] = static_cast<char>((time_ns >> (8 * i)) & 0xFFU);
  }
  return header;
}

}  // namespace ddrive::api::foxglove
