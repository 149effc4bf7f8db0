// The robot's twin through the real ddrive-server over loopback, against real ddrive-robot
// processes with a hidden truth: after an identification the twin follows a
// 30 s figure-eight within 10 mm on average at 2 s windows, and the nominal plant's twin
// misses it by at least three times that; a wheel that stalls mid-run raises twin_error above
// the alert's threshold within a second, while the healthy run stays below it; the frames,
// and the summary carry the twin's figures; a bad window is refused with its
// pointer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "enrolled_robots_fixture.h"

namespace ddrive::test {
namespace {

// The hidden truth of the emulated robot: lags, dead time and motor maps none of which the
// report's map (slope 13, deadband 100) or a twin without lag knows.
const std::vector<std::string> kTruth =
    hidden_truth_args("60", "0.15", "0.09", {"12:90", "14:110", "11.5:120", "15:85"});

// The dashboard's default threshold of the "twin diverges" alert (web/js/alerts.js) [m].
constexpr double kAlertThreshold = 0.03;

// The figure-eight with the twin on, its window 2 s.
json figure_eight(double duration) {
  json config = figure_eight_config(duration);
  config["twin"] = {{"window", 2}};
  return config;
}

class RobotTwin : public EnrolledRobotsTest {
 protected:
  // Keeps what the robot traced, for the checks of the commands it was sent.
  void drain(Child& robot) override {
    // 5 ms: the reader rounds what is left of its timeout down to whole milliseconds.
    while (const auto line = robot.line(5ms)) traced_.push_back(*line);
  }
  // Runs `config` on robot `id` to its end; the session's id. The previous run's session is
  // deleted first: a session holds its robot until then.
  std::string run(const std::string& id, Child& robot, const json& config) {
    if (!last_.empty()) {
      EXPECT_EQ(server_->del("/api/v1/sessions/" + last_).status, 204);
    }
    const auto created = server_->post("/api/v1/sessions", config.dump());
    EXPECT_EQ(created.status, 201) << created.body;
    const std::string session = json::parse(created.body)["id"];
    const auto bound =
        server_->post("/api/v1/sessions/" + session + "/bind", json{{"robot", id}}.dump());
    EXPECT_EQ(bound.status, 200) << bound.body;
    traced_.clear();
    EXPECT_EQ(server_->post("/api/v1/sessions/" + session + "/start", R"({"rate": 1})").status,
              200);
    const double duration = config["duration"];
    bool fleet_checked = false;
    EXPECT_TRUE(eventually(
        [&] {
          drain(robot);
          const json s = server_->get_json("/api/v1/sessions/" + session);
          if (!fleet_checked && s.value("step", 0) > 10 && config.contains("twin")) {
            // A session's summary (the full fleet stream's entry) holds the latest frame,
            // twin_error with it; the map view's column is tested in the codec's tests.
            EXPECT_TRUE(s["frame"].contains("twin_error")) << s["frame"].dump();
            fleet_checked = true;
          }
          return s.value("state", "") == "finished" || s.value("state", "") == "faulted";
        },
        std::chrono::milliseconds(static_cast<long>(1000.0 * duration) + 10000)));
    EXPECT_EQ(fleet_checked, config.contains("twin"));
    drain(robot);
    last_ = session;
    return session;
  }
  json frames(const std::string& session) {
    return server_->get_json("/api/v1/sessions/" + session + "/frames")["frames"];
  }
  json metrics(const std::string& session) {
    return server_->get_json("/api/v1/sessions/" + session)["metrics"];
  }

  std::vector<std::string> traced_;
  std::string last_;  // the last run's session
};

TEST_F(RobotTwin, AfterIdentificationTheTwinFollowsAFigureEightWithinTheGoal) {
  auto r = robot("twin-a", kTruth);
  identify("twin-a", *r);

  json identified = figure_eight(30);
  identified["plant"] = {{"robot", "twin-a"}};
  const std::string with_fit = run("twin-a", *r, identified);
  const json m_fit = metrics(with_fit);
  ASSERT_EQ(m_fit["stop_reason"], "duration") << m_fit.dump();
  // The summary's figures are the frames' mean and largest twin_error.
  const json f_fit = frames(with_fit);
  ASSERT_EQ(f_fit.size(), 600u);
  double sum = 0.0;
  double largest = 0.0;
  for (const json& frame : f_fit) {
    ASSERT_TRUE(frame.contains("twin_error")) << frame.dump();
    ASSERT_TRUE(frame.contains("x_twin") && frame.contains("y_twin") &&
                frame.contains("theta_twin"));
    const double e = frame["twin_error"];
    // twin_error is the distance from the measured pose to the twin's.
    EXPECT_NEAR(e,
                std::hypot(frame["x"].get<double>() - frame["x_twin"].get<double>(),
                           frame["y"].get<double>() - frame["y_twin"].get<double>()),
                1e-9);
    sum += e;
    largest = std::max(largest, e);
  }
  EXPECT_NEAR(m_fit["twin_error_mean"].get<double>(), sum / 600.0, 1e-9);
  EXPECT_NEAR(m_fit["twin_error_max"].get<double>(), largest, 1e-9);

  const std::string nominal = run("twin-a", *r, figure_eight(30));
  const json m_nominal = metrics(nominal);
  ASSERT_EQ(m_nominal["stop_reason"], "duration") << m_nominal.dump();
  const double fit_mean = m_fit["twin_error_mean"];
  const double nominal_mean = m_nominal["twin_error_mean"];
  std::printf(
      "twin, 30 s figure-eight, 2 s windows: identified plant mean %.2f mm max %.2f mm; "
      "nominal plant mean %.2f mm max %.2f mm (%.1fx)\n",
      1e3 * fit_mean, 1e3 * m_fit["twin_error_max"].get<double>(), 1e3 * nominal_mean,
      1e3 * m_nominal["twin_error_max"].get<double>(), nominal_mean / fit_mean);
  EXPECT_LE(fit_mean, 0.010);
  EXPECT_GE(nominal_mean, 3.0 * fit_mean);
  // The healthy robot under its identified twin never reaches the alert's threshold.
  EXPECT_LT(m_fit["twin_error_max"].get<double>(), kAlertThreshold);
}

TEST_F(RobotTwin, AStalledWheelRaisesTwinErrorAboveTheThresholdWithinASecond) {
  auto r = robot("twin-c", kTruth);
  identify("twin-c", *r);
  json identified = figure_eight(15);
  identified["plant"] = {{"robot", "twin-c"}};
  // The robot reconnects with the same truth and a left wheel that stops 8 s after its first
  // moving command (the identification's, before, do not count: the clock starts anew).
  r.reset();
  ASSERT_TRUE(eventually(
      [&] { return !server_->get_json("/api/v1/robots/twin-c").value("connected", true); }));
  std::vector<std::string> stalling = kTruth;
  stalling.insert(stalling.end(), {"--stall-after", "8"});
  r = robot("twin-c", stalling);
  const std::string stalled = run("twin-c", *r, identified);
  ASSERT_EQ(metrics(stalled)["stop_reason"], "duration") << metrics(stalled).dump();
  double first_moving_ms = -1.0;
  double stalled_ms = -1.0;
  for (const std::string& line : traced_) {
    const auto f = fields(line);
    if (f.size() == 6 && f[2] == "cmd" && first_moving_ms < 0.0 && (f[4] != "0" || f[5] != "0")) {
      first_moving_ms = std::stod(f[0]);
    }
    if (f.size() >= 4 && f[2] == "stalled" && f[3] == "left") stalled_ms = std::stod(f[0]);
  }
  ASSERT_GE(first_moving_ms, 0.0) << traced_.size() << " lines traced";
  ASSERT_GE(stalled_ms, 0.0) << "the emulator did not stall";
  // The first frame's command is the first moving one: it left at t = 0 of the run.
  const double stall_t = (stalled_ms - first_moving_ms) / 1000.0;
  EXPECT_NEAR(stall_t, 8.06, 0.1);  // 8 s after the command reached the motors, 60 ms late
  std::optional<double> raised;
  double before = 0.0;
  for (const json& frame : frames(stalled)) {
    const double t = frame["t"];
    const double e = frame["twin_error"];
    if (t < stall_t) before = std::max(before, e);
    if (t >= stall_t && e > kAlertThreshold) {
      raised = t;
      break;
    }
  }
  ASSERT_TRUE(raised.has_value()) << "twin_error never rose above the threshold";
  std::printf(
      "twin, left wheel stalled at t = %.3f s: twin_error above %.0f mm at %.3f s "
      "(%.0f ms later), %.2f mm at most before\n",
      stall_t, 1e3 * kAlertThreshold, *raised, 1e3 * (*raised - stall_t), 1e3 * before);
  EXPECT_LT(*raised - stall_t, 1.0);
  EXPECT_LT(before, kAlertThreshold);
}

TEST_F(RobotTwin, ASlipOnlyPoseLinesSeeShowsInTheTwin) {
  // From 5 s on the left wheel's ground motion loses 40 % of what it turns: the encoders do
  // not see it, the robot's POSE lines do, and the twin (nominal, with the report's map on a
  // robot that has the report's motors) parts from the pose they give.
  auto r = robot("twin-s", {"--pose", "--slip-at", "5", "--slip-factor", "0.4", "--noise", "0.03",
                            "--battery-sag", "0", "--time-constant", "0.01"});
  // POSE lines are the emulator's ground truth, which starts at (0, 0, 0): so does the run.
  json config = figure_eight(10);
  config["initial_pose"]["theta"] = 0;
  const std::string session = run("twin-s", *r, config);
  double before = 0.0;
  double after = 0.0;
  for (const json& frame : frames(session)) {
    const double t = frame["t"];
    const double e = frame["twin_error"];
    if (t < 5.0) before = std::max(before, e);
    if (t >= 5.0 && t < 6.0) after = std::max(after, e);
  }
  std::printf(
      "twin, left wheel slipping 40 %% from t = 5 s: twin_error at most %.2f mm before, "
      "%.2f mm within the second after\n",
      1e3 * before, 1e3 * after);
  EXPECT_LT(before, kAlertThreshold);
  EXPECT_GT(after, kAlertThreshold);
}

TEST_F(RobotTwin, NoTwinNoTwinFieldsAndABadWindowIsRefusedWithItsPointer) {
  auto r = robot("twin-b", {"--battery-sag", "0"});
  json plain = figure_eight(1);
  plain.erase("twin");
  const std::string session = run("twin-b", *r, plain);
  const json f = frames(session);
  ASSERT_FALSE(f.empty());
  EXPECT_FALSE(f[0].contains("twin_error"));
  EXPECT_FALSE(f[0].contains("x_twin"));
  EXPECT_FALSE(metrics(session).contains("twin_error_mean"));
  // A simulated session ignores the twin: it has no robot to be the twin of.
  const auto simulated = server_->post("/api/v1/sessions", figure_eight(1).dump());
  ASSERT_EQ(simulated.status, 201) << simulated.body;
  EXPECT_EQ(json::parse(simulated.body)["config"]["twin"]["window"], 2);

  for (const json& twin : {json{{"window", 0}}, json{{"window", -2}}, json{{"window", 601}},
                           json{{"window", "2"}}, json{{"windw", 2}}, json(3)}) {
    json config = figure_eight(1);
    config["twin"] = twin;
    const auto refused = server_->post("/api/v1/sessions", config.dump());
    EXPECT_EQ(refused.status, 422) << twin.dump() << " " << refused.body;
    const json body = json::parse(refused.body, nullptr, false);
    const std::string pointer = body.is_object() ? body.value("pointer", "") : "";
    EXPECT_EQ(pointer.rfind("/twin", 0), 0u) << twin.dump() << " " << pointer;
    EXPECT_NE(refused.headers.find("application/problem+json"), std::string::npos);
  }
}

}  // namespace
}  // namespace ddrive::test
