// A session's Foxglove feed without sockets: the session's stream messages in, each
// subscription's payloads out to a client that only records them.
#include "foxglove_feed.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/stream_codec.h"
#include "ddrive/core/simulation.h"

namespace ddrive::server {
namespace {

using api::RunTopic;
using nlohmann::json;

struct Sent {
  std::uint32_t subscription;
  std::uint64_t time_ns;
  json payload;
};

class RecordingClient final : public FoxgloveClient {
 public:
  void send_text(std::shared_ptr<const std::string> message) override { texts.push_back(*message); }
  void send_data(std::uint32_t subscription, std::uint64_t time_ns,
                 std::shared_ptr<const std::string> holder, std::string_view payload) override {
    ASSERT_TRUE(holder);
    data.push_back({subscription, time_ns, api::parse_json(payload)});
  }
  void close(std::uint16_t) override {}
  std::vector<std::string> texts;
  std::vector<Sent> data;
  std::vector<Sent> of(std::uint32_t subscription) const {
    std::vector<Sent> out;
    for (const Sent& s : data) {
      if (s.subscription == subscription) out.push_back(s);
    }
    return out;
  }
};

std::shared_ptr<const std::string> frame_message(const Frame& frame) {
  auto message = std::make_shared<std::string>();
  api::append_frame_message(*message, frame);
  return message;
}

std::shared_ptr<const std::string> text(std::string message) {
  return std::make_shared<const std::string>(std::move(message));
}

std::vector<Frame> frames_of(const RunConfig& config, int count) {
  Simulation simulation(config);
  std::vector<Frame> out;
  while (static_cast<int>(out.size()) < count) out.push_back(*simulation.step());
  return out;
}

TEST(FoxgloveFeed, SendsEachSubscribedTopicOfEachFrameAndNothingElse) {
  RunConfig config;
  FoxgloveFeed feed(config, false);
  auto client = std::make_shared<RecordingClient>();
  feed.add(client, 10, RunTopic::kPose);
  feed.add(client, 11, RunTopic::kFrame);
  feed.add(client, 12, RunTopic::kScene);
  feed.add(client, 13, RunTopic::kLog);
  // The scene at once: the figure-8 over its 20 s, 400 steps.
  ASSERT_EQ(client->of(12).size(), 1U);
  EXPECT_EQ(client->of(12)[0].payload["entities"][0]["lines"][0]["points"].size(), 401U);

  const std::vector<Frame> frames = frames_of(config, 5);
  for (const Frame& frame : frames) feed.deliver(frame_message(frame), true);
  const auto poses = client->of(10);
  const auto sent = client->of(11);
  ASSERT_EQ(poses.size(), 5U);
  ASSERT_EQ(sent.size(), 5U);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(poses[i].payload["pose"]["position"]["x"], frames[i].x);
    EXPECT_EQ(poses[i].time_ns, api::run_time_ns(frames[i].t));
    EXPECT_EQ(sent[i].payload, api::frame_to_json(frames[i]));
  }
  // The ideal plant has no true pose, and nobody subscribed to the reference.
  ASSERT_EQ(client->of(13).size(), 1U);
  EXPECT_EQ(client->of(13)[0].payload["message"], "run started");
  EXPECT_EQ(client->data.size(), 1U + 5U + 5U + 1U);

  // A fault ends the run: the log says why, at the last frame's time, as an error.
  feed.deliver(text(R"({"type":"state","id":"a","state":"faulted","rate":1,"step":5,)"
                    R"("stop_reason":"fault","fault":"robot link lost","robot":null})"),
               false);
  const auto logs = client->of(13);
  ASSERT_EQ(logs.size(), 2U);
  EXPECT_EQ(logs[1].payload["level"], 4);
  EXPECT_EQ(logs[1].payload["message"], "run faulted: robot link lost");
  EXPECT_EQ(logs[1].time_ns, api::run_time_ns(frames.back().t));

  // Removed, a subscription hears nothing more.
  feed.remove(client.get(), 10);
  feed.deliver(frame_message(frames_of(config, 6).back()), true);
  EXPECT_EQ(client->of(10).size(), 5U);
  EXPECT_EQ(client->of(11).size(), 6U);
  feed.remove_client(client.get());
  feed.deliver(frame_message(frames.back()), true);
  EXPECT_EQ(client->of(11).size(), 6U);
}

TEST(FoxgloveFeed, TheTruePoseOnTheRealisticPlantAndANewSceneWithTheConfig) {
  RunConfig config;
  config.plant = PlantConfig{};
  config.plant->encoder_ticks = 360;
  // Joining a run midway: no "run started".
  FoxgloveFeed feed(config, true);
  auto client = std::make_shared<RecordingClient>();
  feed.add(client, 1, RunTopic::kPoseTrue);
  feed.add(client, 2, RunTopic::kScene);
  feed.add(client, 3, RunTopic::kLog);
  for (const Frame& frame : frames_of(config, 3)) feed.deliver(frame_message(frame), true);
  ASSERT_EQ(client->of(1).size(), 3U);
  EXPECT_TRUE(client->of(3).empty());

  RunConfig path;
  path.mode = Mode::kPath;
  path.path.waypoints = {{0.0, 0.0}, {1.0, 1.0}};
  std::string message;
  api::append_config_message(message, api::dump(api::encode_config(path)));
  feed.deliver(text(message), false);
  const auto scenes = client->of(2);
  ASSERT_EQ(scenes.size(), 2U);
  EXPECT_EQ(scenes[1].payload["entities"][0]["cylinders"].size(), 2U);
  // Other messages (hello, deleted) change nothing.
  feed.deliver(text(R"({"type":"deleted","id":"a"})"), false);
  EXPECT_EQ(client->data.size(), 3U + 2U);
}

}  // namespace
}  // namespace ddrive::server
