#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ddrive/api/frame_codec.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/stream_codec.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

// Three sessions: one created (no step yet), one running on the realistic plant (its true pose
// apart from the measured one, which the map shows as the full view does), one on a robot
// whose link is measured.
std::vector<SessionSnapshot> sample_sessions() {
  std::vector<SessionSnapshot> out(3);
  out[0].id = "a0";
  out[0].state = SessionState::kCreated;

  out[1].id = "b1";
  out[1].state = SessionState::kRunning;
  out[1].mode = Mode::kPath;
  out[1].plant = "realistic";
  out[1].step = 41;
  out[1].saturated_fraction = 2.0 / 3.0;
  out[1].saturated_recent = 0.25;
  Frame frame;
  frame.step = 40;
  frame.t = 2.0000000000000004;
  frame.x = 1.20004999;  // measured
  frame.y = -0.00004;
  frame.theta = 3.14159265;
  frame.true_pose = Pose{1.3, 0.1, 3.0};
  frame.error = 0.012345678;
  out[1].latest =
      LatestPose{frame.t, Pose{frame.x, frame.y, frame.theta}, frame.error, std::nullopt};
  static const std::string frame_json = frame_to_json(frame).dump();
  out[1].frame_json = frame_json;

  out[2].id = "c\"2";  // escaped as a string
  out[2].state = SessionState::kFaulted;
  out[2].plant = "robot";
  out[2].robot = "emu-1";
  out[2].step = 3;
  out[2].stop_reason = StopReason::kFault;
  out[2].fault = "the robot's link was lost";
  out[2].link = LinkFigures{false, 12.345678, 49.96};
  Frame robot_frame;
  robot_frame.step = 2;
  robot_frame.t = 0.1;
  robot_frame.x = -2.5;
  robot_frame.y = 0.5;
  robot_frame.theta = -1.0;
  robot_frame.error = 0.3;
  robot_frame.twin = Frame::Twin{Pose{-2.49, 0.5, -1.0}, 0.012345678};  // its twin runs
  out[2].latest = LatestPose{robot_frame.t, Pose{robot_frame.x, robot_frame.y, robot_frame.theta},
                             robot_frame.error, robot_frame.twin->error};
  static const std::string robot_frame_json = frame_to_json(robot_frame).dump();
  out[2].frame_json = robot_frame_json;
  return out;
}

std::string map_message(const std::vector<SessionSnapshot>& sessions, bool estop,
                        const FleetTick& tick = {}) {
  std::string out;
  append_fleet_map_message(out, sessions, estop, tick);
  return out;
}

// Every figure of the map view against the full view of the same sessions: the same ids,
// states and links, and each number within half a unit of its last digit (a rounding, never
// another value).
void expect_map_agrees_with_full(const json& map, const json& full) {
  const json& columns = map["sessions"];
  const json& summaries = full["sessions"];
  EXPECT_EQ(map["estop"], full["estop"]);
  ASSERT_EQ(columns["id"].size(), summaries.size());
  const auto near = [](const json& rounded, const json& exact, double unit, const char* what) {
    EXPECT_NEAR(rounded.get<double>(), exact.get<double>(), 0.5 * unit + 1e-12) << what;
  };
  for (std::size_t i = 0; i < summaries.size(); ++i) {
    const json& s = summaries[i];
    for (const char* field : {"id", "state", "mode", "plant", "robot", "step", "stop_reason"}) {
      EXPECT_EQ(columns[field][i], s[field]) << field << " of session " << i;
    }
    near(columns["saturated_fraction"][i], s["saturated_fraction"], 1e-4, "saturated_fraction");
    near(columns["saturated_recent"][i], s["saturated_recent"], 1e-4, "saturated_recent");
    if (s["frame"].is_null()) {
      for (const char* field : {"t", "x", "y", "theta", "error"}) {
        EXPECT_TRUE(columns[field][i].is_null()) << field << " of session " << i;
      }
    } else {
      near(columns["t"][i], s["frame"]["t"], 1e-3, "t");
      near(columns["x"][i], s["frame"]["x"], 1e-4, "x");
      near(columns["y"][i], s["frame"]["y"], 1e-4, "y");
      near(columns["theta"][i], s["frame"]["theta"], 1e-4, "theta");
      near(columns["error"][i], s["frame"]["error"], 1e-4, "error");
    }
    if (s["link"].is_null()) {
      EXPECT_TRUE(columns["link"][i].is_null());
    } else {
      const json& link = columns["link"][i];
      EXPECT_EQ(link["connected"], s["link"]["connected"]);
      near(link["line_rate"], s["link"]["line_rate"], 0.1, "line_rate");
      if (s["link"]["command_latency_ms"].is_null()) {
        EXPECT_TRUE(link["command_latency_ms"].is_null());
      } else {
        near(link["command_latency_ms"], s["link"]["command_latency_ms"], 0.01, "latency");
      }
    }
  }
}

std::string full_message(const std::vector<SessionSnapshot>& sessions, bool estop,
                         const FleetTick& tick = {}) {
  std::string out;
  append_fleet_message(out, sessions, estop, tick);
  return out;
}

TEST(FleetCodec, TheViewComesFromTheQuery) {
  EXPECT_EQ(fleet_view_from_query(""), FleetView::kFull);
  EXPECT_EQ(fleet_view_from_query("token=abc"), FleetView::kFull);
  EXPECT_EQ(fleet_view_from_query("view=full&token=abc"), FleetView::kFull);
  EXPECT_EQ(fleet_view_from_query("token=abc&view=map"), FleetView::kMap);
  for (const char* query : {"view=table", "view=", "view=MAP"}) {
    try {
      fleet_view_from_query(query);
      ADD_FAILURE() << "an unknown view was taken: " << query;
    } catch (const ApiError& error) {
      EXPECT_EQ(error.status(), 422) << query;
      EXPECT_NE(std::string(error.what()).find("'view'"), std::string::npos) << error.what();
    }
  }
}

TEST(FleetCodec, TheMapViewHasAColumnPerFieldAndARowPerSession) {
  const json message = json::parse(map_message(sample_sessions(), true));
  EXPECT_EQ(message["type"], "fleet_map");
  EXPECT_EQ(message["estop"], true);
  const json& s = message["sessions"];
  for (const char* column :
       {"id", "state", "mode", "plant", "robot", "step", "stop_reason", "t", "x", "y", "theta",
        "error", "twin_error", "saturated_fraction", "saturated_recent", "link"}) {
    ASSERT_TRUE(s.contains(column)) << column;
    EXPECT_EQ(s[column].size(), 3U) << column;
  }
  EXPECT_EQ(s.size(), 16U);
  // The twin's error only where a twin runs, rounded as the error is (0.012345678 -> 0.0123).
  EXPECT_EQ(s["twin_error"], json({nullptr, nullptr, 0.0123}));
  EXPECT_EQ(s["id"], json({"a0", "b1", "c\"2"}));
  EXPECT_EQ(s["state"], json({"created", "running", "faulted"}));
  EXPECT_EQ(s["mode"], json({"trajectory", "path", "trajectory"}));
  EXPECT_EQ(s["plant"], json({"ideal", "realistic", "robot"}));
  EXPECT_EQ(s["robot"], json({nullptr, nullptr, "emu-1"}));
  EXPECT_EQ(s["step"], json({0, 41, 3}));
  EXPECT_EQ(s["stop_reason"], json({nullptr, nullptr, "fault"}));
  // Before the first step: no pose, no error.
  for (const char* column : {"t", "x", "y", "theta", "error"}) EXPECT_TRUE(s[column][0].is_null());
  // The measured pose (as the full view's frame has it), rounded: x to 0.1 mm (1.20004999 ->
  // 1.2, trailing zeros dropped), y -0.00004 -> 0 (not "-0"), theta to 1e-4 rad, t to 1 ms.
  EXPECT_EQ(s["x"][1].get<double>(), 1.2);
  EXPECT_EQ(s["y"][1].get<double>(), 0.0);
  EXPECT_EQ(s["theta"][1].get<double>(), 3.1416);
  EXPECT_EQ(s["t"][1].get<double>(), 2.0);
  EXPECT_EQ(s["error"][1].get<double>(), 0.0123);
  EXPECT_EQ(s["x"][2].get<double>(), -2.5);
  EXPECT_EQ(s["saturated_fraction"], json({0, 0.6667, 0}));
  EXPECT_EQ(s["saturated_recent"], json({0, 0.25, 0}));
  EXPECT_TRUE(s["link"][0].is_null());
  EXPECT_EQ(s["link"][2],
            json({{"connected", false}, {"command_latency_ms", 12.35}, {"line_rate", 50}}));
  expect_map_agrees_with_full(message, json::parse(full_message(sample_sessions(), true)));
}

TEST(FleetCodec, AnEmptyFleetHasEmptyColumns) {
  const json message = json::parse(map_message({}, false));
  EXPECT_EQ(message["type"], "fleet_map");
  EXPECT_EQ(message["estop"], false);
  EXPECT_EQ(message["sessions"].size(), 16U);
  for (const auto& [name, column] : message["sessions"].items()) {
    EXPECT_EQ(column, json::array()) << name;
  }
  EXPECT_EQ(json::parse(full_message({}, false)),
            json::parse(R"({"type":"fleet","tick":0,"tick_time":0,"sessions":[],"estop":false})"));
}

TEST(FleetCodec, TheMapViewIsAFractionOfTheFullOne) {
  // 500 running sessions with a full frame each, as the fleet map's benchmark has them.
  std::vector<SessionSnapshot> sessions(500);
  std::vector<std::string> frames(sessions.size());
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    Frame frame;
    frame.step = 1000;
    frame.t = 50.0;
    frame.x = 0.1 * static_cast<double>(i) + 1.0 / 3.0;
    frame.y = std::sqrt(2.0) * static_cast<double>(i % 7);
    frame.theta = 0.5 + 1e-9 * static_cast<double>(i);
    frame.x_ref = frame.x + 0.001;
    frame.error = 0.0012345678;
    frame.k << 0.7, 0.1, 0.2, 0.01, 0.9, 1.1;
    frames[i] = frame_to_json(frame).dump();
    sessions[i].id = std::string(16, static_cast<char>('a' + i % 26));
    sessions[i].state = SessionState::kRunning;
    sessions[i].step = 1001;
    sessions[i].frame_json = frames[i];
    sessions[i].latest =
        LatestPose{frame.t, Pose{frame.x, frame.y, frame.theta}, frame.error, std::nullopt};
  }
  const std::string full = full_message(sessions, false);
  const std::string map = map_message(sessions, false);
  expect_map_agrees_with_full(json::parse(map), json::parse(full));
  // Each session costs some 90 bytes in the map view against 700 and more in the full one.
  EXPECT_LT(map.size() * 5, full.size()) << map.size() << " vs " << full.size();
}

TEST(FleetCodec, TheFullViewIsEverySummary) {
  const std::vector<SessionSnapshot> sessions = sample_sessions();
  const json message = json::parse(full_message(sessions, false));
  EXPECT_EQ(message["type"], "fleet");
  EXPECT_EQ(message["estop"], false);
  ASSERT_EQ(message["sessions"].size(), 3U);
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    std::string summary;
    append_summary_json(summary, sessions[i]);
    EXPECT_EQ(message["sessions"][i], json::parse(summary));
  }
  EXPECT_EQ(message["sessions"][1]["frame"]["x"], 1.20004999);  // exact in the full view
}

TEST(FleetCodec, BothViewsCarryTheTickNumberAndItsTime) {
  // Three summaries of a server whose tick 0 was at 1,798,000,000,000 ms since the epoch
  // (Dec 2026): tick k at that + k * 200 ms, whole milliseconds, exact in a JSON double (below
  // 2^53). Each view carries the number and the time it was given, one more tick each time.
  constexpr std::int64_t kEpoch = 1'798'000'000'000;
  const std::vector<SessionSnapshot> sessions = sample_sessions();
  for (std::uint64_t k = 41; k <= 43; ++k) {
    const FleetTick tick{k, kEpoch + static_cast<std::int64_t>(k) * 200};
    const std::string full = full_message(sessions, false, tick);
    const std::string map = map_message(sessions, false, tick);
    for (const std::string* text : {&full, &map}) {
      const json message = json::parse(*text);
      EXPECT_EQ(message["tick"], k);
      EXPECT_EQ(message["tick_time"], 1'798'000'008'200 + (k - 41) * 200);  // 41 * 200 = 8,200
      // Right after the type, before the sessions: a client that wants only the tick (a load
      // client timing 2 MB summaries) finds it in the first few dozen bytes.
      EXPECT_LT(text->find("\"tick\":"), text->find("\"sessions\""));
    }
  }
}

TEST(FleetCodec, RoundedNumbersAreValidJson) {
  const auto rounded = [](double value, int decimals) {
    std::string out;
    append_rounded(out, value, decimals);
    return out;
  };
  EXPECT_EQ(rounded(1.5, 4), "1.5");
  EXPECT_EQ(rounded(2.0, 4), "2");
  EXPECT_EQ(rounded(-0.00004, 4), "0");
  EXPECT_EQ(rounded(-0.00005001, 4), "-0.0001");
  EXPECT_EQ(rounded(123456.78901, 3), "123456.789");
  EXPECT_EQ(rounded(100.0, 0), "100");
  EXPECT_EQ(rounded(0.00049999, 3), "0");
  EXPECT_EQ(rounded(0.0005001, 3), "0.001");
  // Non-finite values never reach a frame; a stray one is still valid JSON.
  EXPECT_EQ(rounded(std::numeric_limits<double>::quiet_NaN(), 4), "0");
  EXPECT_EQ(rounded(-std::numeric_limits<double>::infinity(), 4), "0");
  // The largest double fits in fixed notation and reads back as itself.
  const double big = std::numeric_limits<double>::max();
  EXPECT_EQ(json::parse(rounded(big, 9)).get<double>(), big);
  EXPECT_EQ(json::parse(rounded(-big, 9)).get<double>(), -big);
}

}  // namespace
}  // namespace ddrive::api
