// The Foxglove WebSocket protocol's messages (docs/spec.md of foxglove/ws-protocol) as the
// server writes and reads them; the live test against the real server is
// tests/server/foxglove (node, with the protocol's own client).
#include "ddrive/api/foxglove_protocol.h"

#include <gtest/gtest.h>

#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"

namespace ddrive::api::foxglove {
namespace {

TEST(FoxgloveProtocol, FindsTheSubprotocolAmongThoseOffered) {
  EXPECT_TRUE(offers_subprotocol("foxglove.websocket.v1"));
  EXPECT_TRUE(offers_subprotocol("a, foxglove.websocket.v1 ,b"));
  EXPECT_FALSE(offers_subprotocol(""));
  EXPECT_FALSE(offers_subprotocol("foxglove.websocket.v2"));
  EXPECT_FALSE(offers_subprotocol("xfoxglove.websocket.v1"));
}

TEST(FoxgloveProtocol, ServerMessagesHaveTheSpecsFields) {
  std::string info;
  append_server_info(info, "ddrive", "123");
  const nlohmann::json i = parse_json(info);
  EXPECT_EQ(i["op"], "serverInfo");
  EXPECT_EQ(i["capabilities"], nlohmann::json::array());
  EXPECT_EQ(i["sessionId"], "123");

  const ChannelInfo channels[] = {{7, "ab12", RunTopic::kPose}, {12, "ab12", RunTopic::kLog}};
  std::string advertise;
  append_advertise(advertise, channels);
  const nlohmann::json a = parse_json(advertise);
  ASSERT_EQ(a["channels"].size(), 2U);
  EXPECT_EQ(a["channels"][0]["id"], 7);
  EXPECT_EQ(a["channels"][0]["topic"], "/sessions/ab12/pose");
  EXPECT_EQ(a["channels"][0]["encoding"], "json");
  EXPECT_EQ(a["channels"][0]["schemaName"], "foxglove.PoseInFrame");
  EXPECT_EQ(a["channels"][0]["schemaEncoding"], "jsonschema");
  EXPECT_EQ(parse_json(a["channels"][1]["schema"].get<std::string>())["title"], "foxglove.Log");

  const std::uint32_t ids[] = {7, 12};
  std::string unadvertise;
  append_unadvertise(unadvertise, ids);
  EXPECT_EQ(unadvertise, R"({"op":"unadvertise","channelIds":[7,12]})");

  std::string status;
  append_status(status, StatusLevel::kError, "unknown channel \"9\"");
  EXPECT_EQ(status, R"({"op":"status","level":2,"message":"unknown channel \"9\""})");
}

TEST(FoxgloveProtocol, MessageDataHeaderIsLittleEndian) {
  // Subscription 0x01020304, time 0x1122334455667788 ns.
  const auto header = message_data_header(0x01020304U, 0x1122334455667788ULL);
  const unsigned char expected[] = {0x01, 0x04, 0x03, 0x02, 0x01, 0x88, 0x77,
                                    0x66, 0x55, 0x44, 0x33, 0x22, 0x11};
  for (std::size_t i = 0; i < header.size(); ++i) {
    EXPECT_EQ(static_cast<unsigned char>(header[i]), expected[i]) << i;
  }
}

TEST(FoxgloveProtocol, ReadsSubscribeAndUnsubscribe) {
  const ClientMessage s = parse_client_message(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":4294967295,"channelId":5}]})");
  EXPECT_EQ(s.op, ClientMessage::Op::kSubscribe);
  ASSERT_EQ(s.subscriptions.size(), 2U);
  EXPECT_EQ(s.subscriptions[1].first, 4294967295U);
  EXPECT_EQ(s.subscriptions[1].second, 5U);
  const ClientMessage u = parse_client_message(R"({"op":"unsubscribe","subscriptionIds":[0,1]})");
  EXPECT_EQ(u.op, ClientMessage::Op::kUnsubscribe);
  EXPECT_EQ(u.unsubscriptions, (std::vector<std::uint32_t>{0, 1}));
}

TEST(FoxgloveProtocol, RefusesWhatIsMalformedNamingTheField) {
  const auto pointer_of = [](std::string_view text) {
    try {
      parse_client_message(text);
    } catch (const ApiError& error) {
      return std::to_string(error.status()) + " " + error.pointer();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(pointer_of("not json"), "400 ");
  EXPECT_EQ(pointer_of("[1]"), "400 ");
  EXPECT_EQ(pointer_of(R"({"subscriptions":[]})"), "400 /op");
  EXPECT_EQ(pointer_of(R"({"op":"getParameters","parameterNames":[]})"), "422 /op");
  EXPECT_EQ(pointer_of(R"({"op":"subscribe"})"), "422 /subscriptions");
  EXPECT_EQ(pointer_of(R"({"op":"subscribe","subscriptions":[{"channelId":1}]})"),
            "422 /subscriptions/0/id");
  EXPECT_EQ(pointer_of(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})"),
            "422 /subscriptions/0/id");
  EXPECT_EQ(pointer_of(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1.5}]})"),
            "422 /subscriptions/0/channelId");
  EXPECT_EQ(pointer_of(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})"),
            "422 /subscriptions/0/id");
  EXPECT_EQ(pointer_of(R"({"op":"unsubscribe","subscriptionIds":["a"]})"),
            "422 /subscriptionIds/0");
}

}  // namespace
}  // namespace ddrive::api::foxglove
