#include "ddrive/api/frame_codec.h"

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <limits>
#include <random>

#include "ddrive/api/config_json.h"
#include "ddrive/api/number_text.h"
#include "ddrive/core/simulation.h"
#include "frame_text_reference.h"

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

// Under the MPC law a frame says how many QP iterations its step took and whether the LQR
// law took over; the columns come after the true pose's.
TEST(FrameCodec, TheMpcFieldsFollowInJsonAndCsv) {
  Frame frame = sample_frame();
  frame.mpc = Frame::Mpc{4, true};
  const nlohmann::json json = frame_to_json(frame);
  EXPECT_EQ(json.size(), frame_fields().size() + 2);
  EXPECT_EQ(json["mpc_iterations"], 4);
  EXPECT_EQ(json["mpc_fallback"], true);
  frame.true_pose = Pose{1.5, -0.25, 0.125};
  const std::string header = csv_header(true, true);
  EXPECT_NE(header.find(",theta_true,mpc_iterations,mpc_fallback\n"), std::string::npos);
  std::string row;
  append_frame_csv(row, frame);
  EXPECT_NE(row.find(",0.125,4,true\n"), std::string::npos);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), std::count(row.begin(), row.end(), ','));
  EXPECT_EQ(frame_to_json(frame)["mpc_iterations"], 4);
}

// The plan's path is JSON only: [[x, y], ...] to 0.1 mm, read back to the same text; the CSV
// row does not change. A path without the MPC fields, or longer than kMaxPathPoints, is refused.
TEST(FrameCodec, TheMpcPathIsJsonOnly) {
  Frame frame = sample_frame();
  frame.mpc = Frame::Mpc{3, false};
  std::string row_without;
  append_frame_csv(row_without, frame);
  frame.mpc->path_points = 3;
  frame.mpc->path[0] = {1.23456f, -0.5f};
  frame.mpc->path[1] = {1.3f, -0.45f};
  frame.mpc->path[2] = {-1000.25f, 2.0f};
  const nlohmann::json json = frame_to_json(frame);
  ASSERT_TRUE(json.contains("mpc_path"));
  ASSERT_EQ(json["mpc_path"].size(), 3U);
  EXPECT_DOUBLE_EQ(json["mpc_path"][0][0].get<double>(), 1.2346);  // 0.1 mm
  EXPECT_DOUBLE_EQ(json["mpc_path"][0][1].get<double>(), -0.5);
  EXPECT_DOUBLE_EQ(json["mpc_path"][2][0].get<double>(), -1000.25);
  std::string row;
  append_frame_csv(row, frame);
  EXPECT_EQ(row, row_without);
  std::string text;
  append_frame_json(text, frame);
  const std::optional<Frame> back = decode_frame_json(text);
  ASSERT_TRUE(back.has_value() && back->mpc.has_value());
  EXPECT_EQ(back->mpc->path_points, 3);
  std::string again;
  append_frame_json(again, *back);
  EXPECT_EQ(again, text);
  // Without a path (a fallback step) no key at all.
  frame.mpc->path_points = 0;
  EXPECT_FALSE(frame_to_json(frame).contains("mpc_path"));
  // Refused: a path without mpc_iterations and mpc_fallback, 17 points, a point of 3 numbers.
  nlohmann::json bad = json;
  bad.erase("mpc_iterations");
  bad.erase("mpc_fallback");
  EXPECT_FALSE(decode_frame_json(bad.dump()).has_value());
  bad = json;
  bad["mpc_path"] = nlohmann::json::array();
  for (int i = 0; i < Frame::Mpc::kMaxPathPoints + 1; ++i) bad["mpc_path"].push_back({0.0, 0.0});
  EXPECT_FALSE(decode_frame_json(bad.dump()).has_value());
  bad["mpc_path"] = {{0.0, 0.0, 1.0}};
  EXPECT_FALSE(decode_frame_json(bad.dump()).has_value());
}

// With the robot's twin: x_twin, y_twin, theta_twin, twin_error, after the MPC's fields.
TEST(FrameCodec, TheTwinFieldsFollowInJsonAndCsv) {
  Frame frame = sample_frame();
  frame.twin = Frame::Twin{Pose{0.75, -0.5, 0.25}, 0.0625};
  const nlohmann::json json = frame_to_json(frame);
  EXPECT_EQ(json.size(), frame_fields().size() + 4);
  EXPECT_EQ(json["x_twin"], 0.75);
  EXPECT_EQ(json["y_twin"], -0.5);
  EXPECT_EQ(json["theta_twin"], 0.25);
  EXPECT_EQ(json["twin_error"], 0.0625);
  frame.mpc = Frame::Mpc{4, false};
  const std::string header = csv_header(false, true, true);
  EXPECT_NE(header.find(",mpc_fallback,x_twin,y_twin,theta_twin,twin_error\n"), std::string::npos);
  std::string row;
  append_frame_csv(row, frame);
  EXPECT_NE(row.find(",4,false,0.75,-0.5,0.25,0.0625\n"), std::string::npos);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), std::count(row.begin(), row.end(), ','));
  // Read back, the same frame; a twin with a field missing is no frame.
  std::string text;
  append_frame_json(text, frame);
  const std::optional<Frame> back = decode_frame_json(text);
  ASSERT_TRUE(back && back->twin);
  EXPECT_EQ(back->twin->pose.x, 0.75);
  EXPECT_EQ(back->twin->error, 0.0625);
  nlohmann::json partial = json;
  partial.erase("theta_twin");
  EXPECT_FALSE(decode_frame_json(partial.dump()).has_value());
  // The summary's figures, only with a twin.
  RunMetrics metrics;
  EXPECT_FALSE(metrics_to_json(metrics).contains("twin_error_mean"));
  metrics.twin_error_mean = 0.004;
  metrics.twin_error_max = 0.02;
  EXPECT_EQ(metrics_to_json(metrics)["twin_error_mean"], 0.004);
  EXPECT_EQ(metrics_to_json(metrics)["twin_error_max"], 0.02);
}

// A record's frames are read back from their JSON: the same frame, bit for bit (the text
// keeps the shortest digits that round-trip), so its CSV row is the same too.
TEST(FrameCodec, JsonReadsBackTheSameFrame) {
  for (const int variant : {0, 1, 2, 3}) {
    Frame frame = sample_frame();
    frame.measured_left = 1.0 / 3.0;
    if (variant >= 1) frame.true_pose = Pose{1.5, -0.25, 0.1 + 0.2};
    if (variant == 2) frame.mpc = Frame::Mpc{7, true};
    if (variant == 3) frame.twin = Frame::Twin{Pose{1.0 / 3.0, -0.25, 0.1 + 0.2}, 0.1 + 0.7};
    std::string json;
    append_frame_json(json, frame);
    const std::optional<Frame> back = decode_frame_json(json);
    ASSERT_TRUE(back.has_value());
    std::string again;
    append_frame_json(again, *back);
    EXPECT_EQ(again, json);
    std::string row;
    std::string row_back;
    append_frame_csv(row, frame);
    append_frame_csv(row_back, *back);
    EXPECT_EQ(row_back, row);
    EXPECT_EQ(back->measured_left, frame.measured_left);
    EXPECT_EQ(back->k, frame.k);
    EXPECT_EQ(back->mpc.has_value(), frame.mpc.has_value());
  }
  EXPECT_FALSE(decode_frame_json("{\"step\":1}").has_value());
  EXPECT_FALSE(decode_frame_json("not json").has_value());
}

TEST(FrameCodec, NeverWritesInvalidNumbers) {
  Frame frame = sample_frame();
  frame.x = std::nan("");
  std::string out;
  append_frame_json(out, frame);
  EXPECT_NO_THROW([[maybe_unused]] const nlohmann::json parsed = nlohmann::json::parse(out));
}

// The metrics as the recording writes them with each batch (append_metrics_json) are the
// object metrics_to_json() makes: the same keys in the same order, each number the same double
// (read back from the shortest digits), a non-finite one null as nlohmann dumps it. Checked on
// the metrics of real runs (each mode, a plant with lag, a run cut at its first steps)
// and on made ones with every optional field set, empty and not finite.
TEST(FrameCodec, MetricsWrittenDirectlyAreTheObjectsMetricsToJsonMakes) {
  std::vector<RunMetrics> cases;
  for (const char* config : {
           R"({"mode": "trajectory", "duration": 20})",
           R"({"mode": "path", "duration": 40, "path": {"waypoints": [[0, 0], [1, 0.5], [2, -0.5]],
               "speed": 0.3}})",
           R"({"duration": 30, "plant": {"motor_lag": 0.06, "latency": 0.05}})",
           R"({"duration": 0.1})",
       }) {
    Simulation simulation(decode_config(nlohmann::json::parse(config)));
    while (simulation.step()) {
    }
    cases.push_back(simulation.metrics());
  }
  RunMetrics all;
  all.steps = 123456;
  all.mean_error = 1.0 / 3.0;
  all.rms_error = 2.0;  // an integral double: "2" here, "2.0" from nlohmann, the same number
  all.max_error = 1e-300;
  all.final_error = -0.0;
  all.saturated_fraction = 0.1 + 0.2;
  all.effort = 6.02e23;
  all.smoothness = std::numeric_limits<double>::quiet_NaN();
  all.mean_error_after_2s = std::numeric_limits<double>::infinity();
  all.path_deviation_rms = 0.015625;
  all.waypoints_reached = 3;
  all.waypoint_count = 4;
  all.time_to_finish = 17.35;
  all.stop_reason = StopReason::kFault;
  all.mpc_fallbacks = 7;
  all.twin_error_mean = 0.004;
  all.twin_error_max = std::numeric_limits<double>::quiet_NaN();
  cases.push_back(all);
  cases.push_back(RunMetrics{});
  for (const RunMetrics& metrics : cases) {
    std::string text = "prefix";  // appended, not replaced
    append_metrics_json(text, metrics);
    ASSERT_EQ(text.rfind("prefix", 0), 0u);
    const std::string written = text.substr(6);
    const nlohmann::ordered_json direct = nlohmann::ordered_json::parse(written);
    const nlohmann::ordered_json made =
        nlohmann::ordered_json::parse(metrics_to_json(metrics).dump());
    ASSERT_EQ(direct.size(), made.size()) << written;
    auto d = direct.begin();
    for (auto m = made.begin(); m != made.end(); ++m, ++d) {
      EXPECT_EQ(d.key(), m.key()) << written;
      if (m->is_number()) {
        ASSERT_TRUE(d->is_number()) << d.key();
        EXPECT_EQ(std::bit_cast<std::uint64_t>(d->get<double>() + 0.0),
                  std::bit_cast<std::uint64_t>(m->get<double>() + 0.0))
            << d.key();  // + 0.0: -0 is written "-0", and read back as 0 when an integer
      } else {
        EXPECT_EQ(*d, *m) << d.key();
      }
    }
  }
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

std::string std_text(double value) {
  char buffer[64];
  return {buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr};
}

std::string fast_text(double value) {
  char buffer[kMaxNumberChars + 8];
  return {buffer, write_number(buffer, value)};
}

// write_number is std::to_chars' text, byte for byte, wherever the choice between fixed and
// scientific or the digits could go wrong: the edges of both layouts, every power of ten,
// integers on both sides of 2^53, subnormals, and a million doubles of random bits (every
// exponent) and of the magnitudes frames hold.
TEST(NumberText, WritesWhatToCharsWrites) {
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                -1.0,
                                0.1,
                                0.35,
                                255.0,
                                100.0,
                                1e-4,
                                1e-5,
                                1.5e-5,
                                0.001,
                                123456.0,
                                1e15,
                                1e16,
                                1e17,
                                1e21,
                                1e22,
                                1e23,
                                9007199254740992.0,
                                9007199254740993.0,
                                18014398509481988.0,
                                std::ldexp(1.0, 60),
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::epsilon(),
                                0.012345678901234567,
                                5e-324,
                                2.2250738585072014e-308};
  for (int e = -325; e <= 309; ++e) {
    const double power = std::pow(10.0, e);
    for (double scale : {1.0, 1.5, 9.999999, 1.0000001}) values.push_back(scale * power);
  }
  for (long i = 0; i < 2000; ++i) {
    values.push_back(static_cast<double>(i));
    values.push_back(static_cast<double>((std::int64_t{1} << 53) - 1000 + i));
  }
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> frame_like(-50.0, 50.0);
  std::uniform_int_distribution<int> digits(1, 17);
  for (int i = 0; i < 500000; ++i) {
    double bits = std::bit_cast<double>(rng());
    if (!std::isfinite(bits)) bits = 1.0;
    values.push_back(bits);
    const double value = frame_like(rng);
    values.push_back(value);
    // Short decimals (0.05 * step and the like) as well as 17-digit ones.
    const double scale = std::pow(10.0, digits(rng) - 3);
    values.push_back(std::round(value * scale) / scale);
  }
  int mismatches = 0;
  for (double value : values) {
    if (!std::isfinite(value)) continue;  // 1.5e308 and beyond: the non-finite case is below
    for (double signed_value : {value, -value}) {
      const std::string expected = std_text(signed_value);
      const std::string got = fast_text(signed_value);
      if (got != expected && ++mismatches <= 10) {
        ADD_FAILURE() << "for " << expected << " write_number wrote " << got;
      }
      ASSERT_LE(got.size(), kMaxNumberChars);
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(fast_text(std::nan("")), "0");
  EXPECT_EQ(fast_text(-std::numeric_limits<double>::infinity()), "0");
}

TEST(NumberText, IntegersAsToChars) {
  for (long value : {0L, 1L, -1L, 9L, 10L, 99L, 100L, -255L, 255L, 12345678L,
                     std::numeric_limits<long>::max(), std::numeric_limits<long>::min()}) {
    char expected[32];
    char got[32];
    char* expected_end = std::to_chars(expected, expected + sizeof expected, value).ptr;
    char* got_end = write_integer(got, value);
    EXPECT_EQ(std::string_view(got, got_end), std::string_view(expected, expected_end));
  }
}

// Real runs' frames: the ideal, the constrained and the realistic plant (its true pose adds
// three columns), a trajectory and a path, over 3000 frames in all.
std::vector<Frame> run_frames() {
  const char* configs[] = {
      R"({"duration": 60, "trajectory": {"x": {"curve": "sin", "amplitude": 1, "frequency": 1},
          "y": {"curve": "sin", "amplitude": 0.5, "frequency": 2}}})",
      R"({"duration": 60, "constraints": {"enabled": true}})",
      R"({"duration": 60, "plant": {"motor_lag": 0.06, "latency": 0.05, "encoder_ticks": 1440}})",
      R"({"mode": "path", "duration": 40, "path": {"waypoints": [[0, 0], [1, 0.5], [2, -0.5]],
          "speed": 0.3}, "plant": {"motor_lag": 0.06, "encoder_ticks": 1440}})"};
  std::vector<Frame> frames;
  for (const char* text : configs) {
    Simulation simulation(decode_config(nlohmann::json::parse(text)));
    while (std::optional<Frame> frame = simulation.step()) frames.push_back(*frame);
  }
  return frames;
}

TEST(FrameCodec, CsvAndJsonAreTheReferenceTextByteForByte) {
  const std::vector<Frame> frames = run_frames();
  ASSERT_GT(frames.size(), 3000u);
  std::size_t with_true_pose = 0;
  std::string csv;
  std::string expected_csv;
  std::string json;
  std::string expected_json;
  for (const Frame& frame : frames) {
    with_true_pose += frame.true_pose ? 1 : 0;
    append_frame_csv(csv, frame);
    reference::append_frame_csv(expected_csv, frame);
    json.clear();
    expected_json.clear();
    append_frame_json(json, frame);
    reference::append_frame_json(expected_json, frame);
    ASSERT_EQ(json, expected_json) << "step " << frame.step;
  }
  EXPECT_GT(with_true_pose, 1000u);
  EXPECT_EQ(csv, expected_csv);
  // And the writer appends: what was in the buffer stays.
  std::string prefix = "kept\n";
  append_frame_csv(prefix, frames.front());
  std::string expected = "kept\n";
  reference::append_frame_csv(expected, frames.front());
  EXPECT_EQ(prefix, expected);
}

}  // namespace
}  // namespace ddrive::api
