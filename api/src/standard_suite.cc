// The standard scorecard suite, beside the presets: the report's scenarios on both of its
// plants, the lab robot as it really is, the cases each controller option is for (a motor gain
// error on a line and a circle, a fast line that saturates a turning wheel, a slowed figure-8
// on the lab motors), and the options as variants.
#include <cmath>

#include "ddrive/api/config_json.h"
#include "ddrive/api/scorecard.h"
#include "ddrive/core/angle.h"
#include "ddrive/core/scenarios.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

json scenario(std::string name, const RunConfig& config) {
  return json{{"name", std::move(name)}, {"config", encode_config(config)}};
}

RunConfig with_constraints(RunConfig config, bool enabled) {
  config.constraints.enabled = enabled;
  return config;
}

RunConfig on_the_lab_robot(RunConfig config) {
  config.constraints.enabled = true;
  config.plant = lab_robot_plant();
  return config;
}

// x = 0.2 t along y = 0 for 25 s, the right motor 5 % weak, the pose from exact odometry.
RunConfig straight_line_with_gain_error() {
  RunConfig config;
  config.duration = 25.0;
  config.trajectory.x = {Curve::kLinear, 0.2, 1.0};
  config.trajectory.y = {Curve::kConstant, 0.0, 1.0};
  PlantConfig plant;
  plant.motor_gain = {1.0, 0.95};
  config.plant = plant;
  return config;
}

// x = cos 0.3t, y = sin 0.3t from (1, 0) facing along it: a 1 m circle at 0.3 m/s, the right
// motor 5 % weak, the pose from an exact external sensor.
RunConfig circle_with_gain_error() {
  RunConfig config;
  config.duration = 25.0;
  config.initial_pose = {1.0, 0.0, kPi / 2.0};
  config.trajectory.x = {Curve::kCos, 1.0, 0.3};
  config.trajectory.y = {Curve::kSin, 1.0, 0.3};
  PlantConfig plant;
  plant.motor_gain = {1.0, 0.95};
  plant.pose_source = PoseSource::kExternal;
  config.plant = plant;
  return config;
}

// x = 0.33 t on the lab motors, starting 1 rad off: near the top speed, the integrals would
// wind up while the turn saturates a wheel.
RunConfig fast_line_turned_away() {
  RunConfig config = straight_line_with_gain_error();
  config.trajectory.x.amplitude = 0.33;
  config.initial_pose.theta = 1.0;
  config.constraints.enabled = true;
  return config;
}

// The figure-8 slowed to x = sin 0.3t, y = 0.5 sin 0.6t on the lab motors: saturated at times.
RunConfig slow_figure_eight_constrained() {
  RunConfig config = figure_eight_scenario();
  config.trajectory.x = {Curve::kSin, 1.0, 0.3};
  config.trajectory.y = {Curve::kSin, 0.5, 0.6};
  config.constraints.enabled = true;
  return config;
}

// The lab robot behind a slow gearmotor and Wi-Fi: 0.25 s of motor lag and 0.15 s of
// latency (three steps), the rest as lab_robot_plant().
RunConfig on_a_slow_lab_robot(RunConfig config) {
  config = on_the_lab_robot(std::move(config));
  config.plant->motor_lag = {0.25, 0.25};
  config.plant->latency = 0.15;
  return config;
}

// Ten waypoints on a 1.5 m ring at 0.3 m/s on the lab motors, entered from its centre facing
// across the way to the first one: a start 1.5 m off the path.
RunConfig ring_from_the_centre() {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.initial_pose = {0.0, 0.0, kPi / 2.0};
  config.path.speed = 0.3;
  config.path.waypoints.clear();
  for (int i = 0; i < 10; ++i) {
    const double angle = 2.0 * kPi * i / 10.0;
    config.path.waypoints.push_back({1.5 * std::cos(angle), 1.5 * std::sin(angle)});
  }
  config.constraints.enabled = true;
  return config;
}

// A 2 m square from (0, 0), anticlockwise, the robot starting 1.2 m below its first side and
// facing away from it, on the lab motors.
RunConfig square_from_below() {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.initial_pose = {1.0, -1.2, -kPi / 2.0};
  config.path.speed = 0.3;
  config.path.waypoints = {{0.0, 0.0}, {2.0, 0.0}, {2.0, 2.0}, {0.0, 2.0}, {0.0, 0.0}};
  config.constraints.enabled = true;
  return config;
}

// A zigzag with a corner every 0.36 m (0.3 m along, 0.2 m across, turning 67 degrees) and
// omega ten times as expensive as V, R = diag(1, 10), at 0.3 m/s on the lab robot.
RunConfig zigzag_expensive_turns() {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.r = Input(1.0, 10.0).asDiagonal();
  config.initial_pose = {0.0, -0.1, std::atan2(0.2, 0.3)};
  config.path.speed = 0.3;
  config.path.waypoints.clear();
  for (int i = 0; i <= 12; ++i) {
    config.path.waypoints.push_back({0.3 * i, i % 2 == 0 ? -0.1 : 0.1});
  }
  return on_the_lab_robot(config);
}

// A merge patch of several.
json merged(std::initializer_list<const char*> patches) {
  json out = json::object();
  for (const char* patch : patches) out.merge_patch(json::parse(patch));
  return out;
}

// The report's scenarios ideal and constrained, then on the lab robot, then the cases the
// options are for.
json standard_scenarios() {
  const std::pair<const char*, RunConfig> report[] = {
      {"figure-8", figure_eight_scenario()},
      {"forward-backward", forward_backward_scenario(false)},
      {"sine path", sine_path_scenario()},
      {"fast circle", fast_circle_scenario()},
      {"point (5, -2)", constant_point_scenario()},
      {"point behind (-1, 0)", reverse_point_scenario()},
  };
  json scenarios = json::array();
  for (const auto& [name, config] : report) {
    scenarios.push_back(scenario(std::string(name) + ", ideal", with_constraints(config, false)));
    scenarios.push_back(
        scenario(std::string(name) + ", constrained", with_constraints(config, true)));
  }
  scenarios.push_back(scenario("figure-8, lab robot", on_the_lab_robot(figure_eight_scenario())));
  scenarios.push_back(scenario("sine path, lab robot", on_the_lab_robot(sine_path_scenario())));
  scenarios.push_back(
      scenario("forward-backward, lab robot", on_the_lab_robot(forward_backward_scenario(true))));
  scenarios.push_back(scenario("figure-8, lab robot, lag 0.25 s, latency 0.15 s",
                               on_a_slow_lab_robot(figure_eight_scenario())));
  scenarios.push_back(scenario("sine path, lab robot, lag 0.25 s, latency 0.15 s",
                               on_a_slow_lab_robot(sine_path_scenario())));
  scenarios.push_back(scenario("forward-backward, lab robot, lag 0.25 s, latency 0.15 s",
                               on_a_slow_lab_robot(forward_backward_scenario(true))));
  scenarios.push_back(
      scenario("straight line, 5 % motor gain error", straight_line_with_gain_error()));
  scenarios.push_back(scenario("circle, 5 % motor gain error", circle_with_gain_error()));
  scenarios.push_back(scenario("fast line on the lab motors, 1 rad off, 5 % motor gain error",
                               fast_line_turned_away()));
  scenarios.push_back(scenario("figure-8 at 0.3, constrained", slow_figure_eight_constrained()));
  scenarios.push_back(scenario("ring entered from its centre", ring_from_the_centre()));
  scenarios.push_back(scenario("square entered 1.2 m off", square_from_below()));
  scenarios.push_back(scenario("zigzag, corners every 0.36 m, R = diag(1, 10), lab robot",
                               zigzag_expensive_turns()));
  return scenarios;
}

// The report's LQR first (the baseline row), then each option alone, then combinations.
json standard_variants() {
  constexpr const char* kAuto = R"({"trajectory": {"time_scaling": {"mode": "auto"}}})";
  constexpr const char* kTurnFirst = R"({"constraints": {"allocation": "turn_first"}})";
  constexpr const char* kLqi = R"({"lqr": {"integral": {"q": [2, 2]}}})";
  constexpr const char* kCrosstrack = R"({"path": {"follower": "crosstrack"}})";
  constexpr const char* kAlign = R"({"trajectory": {"align": {}}})";
  constexpr const char* kMpc =
      R"({"control": {"law": "mpc", "horizon": 20, "max_iterations": 30}})";
  // The slow lab robot's lag and latency as the controller believes them: right, and 30 %
  // short of and beyond the truth on both (a latency of 2.1 and 3.9 steps for 3).
  constexpr const char* kModel = R"({"control": {"model": {"motor_lag": 0.25, "latency": 0.15}}})";
  constexpr const char* kModelLow =
      R"({"control": {"model": {"motor_lag": 0.175, "latency": 0.105}}})";
  constexpr const char* kModelHigh =
      R"({"control": {"model": {"motor_lag": 0.325, "latency": 0.195}}})";
  const std::pair<const char*, json> options[] = {
      {"report LQR", json::object()},
      {"desaturate", merged({R"({"constraints": {"allocation": "desaturate"}})"})},
      {"turn first", merged({kTurnFirst})},
      {"time scaling auto", merged({kAuto})},
      {"LQI", merged({kLqi})},
      {"LQI, no anti-windup", merged({kLqi, R"({"lqr": {"integral": {"anti_windup": "none"}}})"})},
      {"crosstrack", merged({kCrosstrack})},
      {"auto + turn first", merged({kAuto, kTurnFirst})},
      {"auto + align", merged({kAuto, kAlign})},
      {"crosstrack + LQI", merged({kCrosstrack, kLqi})},
      {"all: auto, align, turn first, LQI, crosstrack",
       merged({kAuto, kAlign, kTurnFirst, kLqi, kCrosstrack})},
      // MPC plans over each follower's reference ahead (a path's, a trajectory's; a waypoint or
      // point headed for stands still), and its allocation (turn first) acts on fallback steps
      // alone.
      {"MPC", merged({kMpc, kTurnFirst})},
      {"MPC + auto + align", merged({kMpc, kAuto, kAlign, kTurnFirst, kCrosstrack})},
      {"all + model (lag 0.25 s, latency 0.15 s)",
       merged({kAuto, kAlign, kTurnFirst, kLqi, kCrosstrack, kModel})},
      {"all + model 30 % low", merged({kAuto, kAlign, kTurnFirst, kLqi, kCrosstrack, kModelLow})},
      {"all + model 30 % high", merged({kAuto, kAlign, kTurnFirst, kLqi, kCrosstrack, kModelHigh})},
      // MPC with the model: the lag and the commands in flight in its prediction.
      {"MPC + auto + align + model",
       merged({kMpc, kAuto, kAlign, kTurnFirst, kCrosstrack, kModel})},
      // "all + model" with law mpc: the integrals in the plan's state as well.
      {"MPC + all + model", merged({kMpc, kAuto, kAlign, kTurnFirst, kLqi, kCrosstrack, kModel})},
  };
  json variants = json::array();
  for (const auto& [name, patch] : options)
    variants.push_back(json{{"name", name}, {"patch", patch}});
  return variants;
}

json build() {
  return json{{"scenarios", standard_scenarios()},
              {"variants", standard_variants()},
              {"seeds", json::array({1, 2, 3})}};
}

}  // namespace

const json& standard_suite() {
  static const json suite = build();
  return suite;
}

}  // namespace ddrive::api
