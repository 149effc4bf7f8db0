// The Foxglove WebSocket protocol, subprotocol "foxglove.websocket.v1"
// (github.com/foxglove/ws-protocol, docs/spec.md), as far as a server that only publishes
// speaks it: serverInfo, status, advertise, unadvertise and messageData out; subscribe and
// unsubscribe in. Each session's channels are run_mcap.h's, under /sessions/{id}/.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ddrive/api/run_mcap.h"

namespace ddrive::api::foxglove {

inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";

// Whether a Sec-WebSocket-Protocol header ("a, b, c") offers the subprotocol.
bool offers_subprotocol(std::string_view header);

// {"op":"serverInfo","name":NAME,"capabilities":[],"metadata":{},"sessionId":ID}
void append_server_info(std::string& out, std::string_view name, std::string_view session_id);

enum class StatusLevel : int { kInfo = 0, kWarning = 1, kError = 2 };
// {"op":"status","level":L,"message":M}
void append_status(std::string& out, StatusLevel level, std::string_view message);

// One advertised channel: a session's topic.
struct ChannelInfo {
  std::uint32_t id = 0;
  std::string session;  // the session id
  RunTopic topic = RunTopic::kPose;
};
// "/sessions/{id}/pose" ...
std::string topic_name(std::string_view session, RunTopic topic);

// {"op":"advertise","channels":[{"id","topic","encoding":"json","schemaName","schema",
//  "schemaEncoding":"jsonschema"}...]}
void append_advertise(std::string& out, std::span<const ChannelInfo> channels);
// {"op":"unadvertise","channelIds":[...]}
void append_unadvertise(std::string& out, std::span<const std::uint32_t> channel_ids);

// A client's text message.
struct ClientMessage {
  enum class Op { kSubscribe, kUnsubscribe };
  Op op = Op::kSubscribe;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;  // (id, channelId)
  std::vector<std::uint32_t> unsubscriptions;                          // subscription ids
};
// @throws ApiError 400 for text that is not a JSON object with a string "op", 422 naming the
//         field for an op this server does not take or a subscription that is malformed (ids
//         must be integers in [0, 2^32)).
ClientMessage parse_client_message(std::string_view text);

// The 13 bytes before a messageData payload: opcode 0x01, subscription id (uint32 LE), the
// receive time [ns] (uint64 LE).
inline constexpr std::size_t kMessageDataHeaderBytes = 13;
std::array<char, kMessageDataHeaderBytes> message_data_header(std::uint32_t subscription,
                                                              std::uint64_t time_ns);

}  // namespace ddrive::api::foxglove
