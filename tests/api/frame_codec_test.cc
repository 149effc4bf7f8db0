#include "ddrive/api/frame_codec.h"

#include <gtest/gtest.h>

namespace ddrive::api {
namespace {

Frame sample_frame() {
  Frame frame;
  frame.step = 7;
  frame.t = 0.35;
  frame.x = 0.1;
  frame.theta = -3.0;
  frame.error = 0.012345678901234567;
  frame.cmd_left = -255;
  frame.saturated = true;
  frame.waypoint = 2;
  frame.k << 1, 2, 3, 4, 5, 6;
  frame.spectral_radius = 0.95;
  frame.tau = 0.25;  // a time-scaled reference behind t
  return frame;
}

TEST(FrameCodec, JsonHasEveryFieldWithTheContractNames) {
  const nlohmann::json json = frame_to_json(sample_frame());
  for (std::string_view field : frame_fields()) EXPECT_TRUE(json.contains(field)) << field;
  EXPECT_EQ(json.size(), frame_fields().size());
  EXPECT_EQ(json["step"], 7);
  EXPECT_EQ(json["cmd_left"], -255);
  EXPECT_EQ(json["saturated"], true);
  EXPECT_EQ(json["k"][1][2], 6.0);
  EXPECT_EQ(json["tau"], 0.25);
  // Shortest round-trip text: the value reads back exactly.
  EXPECT_EQ(json["error"].get<double>(), 0.012345678901234567);
}

TEST(FrameCodec, CsvRowMatchesTheHeader) {
  const std::string header = csv_header();
  std::string row;
  append_frame_csv(row, sample_frame());
  const auto count = [](const std::string& line) {
    return std::count(line.begin(), line.end(), ',');
  };
  EXPECT_EQ(count(header), count(row));
  EXPECT_EQ(header.rfind("step,t,x,y,theta,", 0), 0u);
  EXPECT_NE(
      header.find(",k11,k12,k13,k21,k22,k23,spectral_radius,measured_left,measured_right,tau\n"),
      std::string::npos);
  EXPECT_EQ(row.rfind("7,0.35,0.1,0,-3,", 0), 0u);
  EXPECT_NE(row.find(",-255,0,true,2,1,2,3,4,5,6,0.95,0,0,0.25\n"), std::string::npos);
}

TEST(FrameCodec, ATruePoseAddsItsThreeFieldsToJsonAndCsv) {
  Frame frame = sample_frame();
  frame.true_pose = Pose{1.5, -0.25, 0.125};
  const nlohmann::json json = frame_to_json(frame);
  EXPECT_EQ(json.size(), frame_fields().size() + 3);
  EXPECT_EQ(json["x_true"], 1.5);
  EXPECT_EQ(json["y_true"], -0.25);
  EXPECT_EQ(json["theta_true"], 0.125);
  const std::string header = csv_header(true);
  EXPECT_NE(header.find(",measured_right,tau,x_true,y_true,theta_true\n"), std::string::npos);
  std::string row;
  append_frame_csv(row, frame);
  EXPECT_NE(row.find(",0,0,0.25,1.5,-0.25,0.125\n"), std::string::npos);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), std::count(row.begin(), row.end(), ','));
}

TEST(FrameCodec, NeverWritesInvalidNumbers) {
  Frame frame = sample_frame();
  frame.x = std::nan("");
  std::string out;
  append_frame_json(out, frame);
  EXPECT_NO_THROW([[maybe_unused]] const nlohmann::json parsed = nlohmann::json::parse(out));
}

TEST(FrameCodec, MetricsCarryTheSummaryFields) {
  RunMetrics metrics;
  metrics.steps = 400;
  metrics.time_to_finish = 12.5;
  metrics.stop_reason = StopReason::kReached;
  const nlohmann::json json = metrics_to_json(metrics);
  for (const char* field : {"mean_error", "rms_error", "max_error", "mean_error_after_2s",
                            "final_error", "saturated_fraction", "effort", "smoothness",
                            "waypoints_reached", "time_to_finish", "steps"}) {
    EXPECT_TRUE(json.contains(field)) << field;
  }
  EXPECT_EQ(json["stop_reason"], "reached");
  EXPECT_EQ(json["time_to_finish"], 12.5);
}

}  // namespace
}  // namespace ddrive::api
