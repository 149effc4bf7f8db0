// The WebSocket messages: each one JSON object of its kind, with the fields the spec names.
#include "ddrive/api/stream_codec.h"

#include <gtest/gtest.h>

#include <deque>
#include <nlohmann/json.hpp>

#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

SessionSnapshot running_session() {
  SessionSnapshot session;
  session.id = "a1";
  session.state = SessionState::kRunning;
  session.step = 2;
  session.total_steps = 400;
  session.config_json = std::make_shared<const std::string>(R"({"dt":0.05})");
  return session;
}

std::deque<Frame> two_frames() {
  Simulation simulation(figure_eight_scenario());
  std::deque<Frame> frames;
  frames.push_back(*simulation.step());
  frames.push_back(*simulation.step());
  return frames;
}

TEST(StreamCodec, TheHelloCarriesTheSummaryTheConfigAndTheRunSoFar) {
  std::string out;
  append_hello_message(out, running_session(), two_frames());
  const json hello = json::parse(out);
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["session"]["id"], "a1");
  EXPECT_EQ(hello["config"]["dt"], 0.05);
  ASSERT_EQ(hello["frames"].size(), 2u);
  EXPECT_EQ(hello["frames"][1]["step"], 1);
  // No frames yet and no config: an empty list and null.
  out.clear();
  SessionSnapshot fresh;
  fresh.id = "b";
  append_hello_message(out, fresh, std::deque<Frame>{});
  EXPECT_EQ(json::parse(out)["frames"], json::array());
  EXPECT_TRUE(json::parse(out)["config"].is_null());
}

TEST(StreamCodec, AFrameMessageGivesItsFrameBack) {
  const Frame frame = two_frames().back();
  std::string out;
  append_frame_message(out, frame);
  const json message = json::parse(out);
  EXPECT_EQ(message["type"], "frame");
  std::string alone;
  append_frame_json(alone, frame);
  EXPECT_EQ(frame_in_message(out), alone);  // what the summaries embed as "frame"
  EXPECT_TRUE(frame_in_message(R"({"type":"state"})").empty());
}

TEST(StreamCodec, EachEventMessageHasItsTypeAndFields) {
  std::string out;
  append_config_message(out, R"({"dt":0.05})");
  EXPECT_EQ(json::parse(out), (json{{"type", "config"}, {"config", {{"dt", 0.05}}}}));
  out.clear();
  SessionSnapshot session = running_session();
  session.state = SessionState::kFaulted;
  session.stop_reason = StopReason::kFault;
  session.fault = "encoders silent";
  session.robot = "emu-1";
  append_state_message(out, session);
  const json state = json::parse(out);
  EXPECT_EQ(state["type"], "state");
  EXPECT_EQ(state["state"], "faulted");
  EXPECT_EQ(state["stop_reason"], "fault");
  EXPECT_EQ(state["fault"], "encoders silent");
  // The binding is status: bound after the created message, named by every state message.
  EXPECT_EQ(state["robot"], "emu-1");
  EXPECT_FALSE(state.contains("mode"));  // a state message is not a summary
  out.clear();
  append_created_message(out, running_session());
  EXPECT_EQ(json::parse(out)["session"]["total_steps"], 400);
  out.clear();
  append_deleted_message(out, "quote\"d");
  EXPECT_EQ(json::parse(out), (json{{"type", "deleted"}, {"id", "quote\"d"}}));
  out.clear();
  append_estop_message(out, true);
  EXPECT_EQ(json::parse(out), (json{{"type", "estop"}, {"engaged", true}}));
  out.clear();
  append_event_message(out, "robot_connected", json{{"robot", "emu-1"}});
  EXPECT_EQ(json::parse(out),
            (json{{"type", "event"}, {"event", "robot_connected"}, {"robot", "emu-1"}}));
}

TEST(StreamCodec, AnErrorMessageIsTheProblemInAnEnvelope) {
  const Problem problem =
      problem_of(std::make_exception_ptr(ApiError(422, "rate must be 1, 2, 10", "/rate")));
  std::string out;
  append_error_message(out, problem);
  json message = json::parse(out);
  EXPECT_EQ(message["type"], "error");
  // The same members as the problem document, but for its type.
  json document = json::parse(problem_json(422, "rate must be 1, 2, 10", "/rate"));
  message.erase("type");
  document.erase("type");
  EXPECT_EQ(message, document);
  EXPECT_EQ(message["errors"][0]["pointer"], "/rate");
}

}  // namespace
}  // namespace ddrive::api
