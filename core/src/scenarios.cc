#include "ddrive/core/scenarios.h"

#include <cmath>

#include "ddrive/core/angle.h"

namespace ddrive {

RunConfig figure_eight_scenario() {
  RunConfig config;  // the defaults are the figure-8
  config.trajectory.x = {Curve::kSin, 1.0, 1.0};
  config.trajectory.y = {Curve::kSin, 0.5, 2.0};
  config.duration = 20.0;
  return config;
}

RunConfig forward_backward_scenario(bool constraints) {
  RunConfig config;
  config.trajectory.x = {Curve::kSin, 1.0, 1.0};
  config.trajectory.y = {Curve::kConstant, 0.0, 1.0};
  config.constraints.enabled = constraints;
  return config;
}

RunConfig sine_path_scenario() {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  // Facing along the path's initial slope, atan(0.5 cos 0) = 0.46 rad.
  config.initial_pose = {0.0, 0.0, 0.4};
  config.r = Input(1.0, 10.0).asDiagonal();
  config.path.speed = 0.3;
  config.path.waypoints.clear();
  for (int i = 0; i <= 20; ++i) {
    config.path.waypoints.push_back({0.3 * i, 0.5 * std::sin(0.3 * i)});
  }
  config.constraints.enabled = true;
  return config;
}

RunConfig fast_circle_scenario() {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.initial_pose = {1.0, 0.0, kPi / 2.0};
  config.path.speed = 0.8;
  config.path.waypoints.clear();
  for (int i = 0; i <= 8; ++i) {
    config.path.waypoints.push_back({std::cos(kPi * i / 4.0), std::sin(kPi * i / 4.0)});
  }
  return config;
}

RunConfig constant_point_scenario() {
  RunConfig config;
  config.duration = 60.0;
  config.trajectory.x = {Curve::kConstant, 5.0, 1.0};
  config.trajectory.y = {Curve::kConstant, -2.0, 1.0};
  return config;
}

RunConfig reverse_point_scenario() {
  RunConfig config;
  config.duration = 20.0;
  config.trajectory.x = {Curve::kConstant, -1.0, 1.0};
  config.trajectory.y = {Curve::kConstant, 0.0, 1.0};
  return config;
}

const std::vector<Scenario>& report_scenarios() {
  static const std::vector<Scenario> scenarios{
      {"figure8", "Figure-8 trajectory",
       "x = sin t, y = 0.5 sin 2t from (0, 0, 0) on the ideal plant: a small start-up deviation, "
       "then under 1 cm of error (report Fig. 2).",
       figure_eight_scenario()},
      {"forward_backward", "Forward and backward, constrained",
       "x = sin t, y = 0 under the motor constraints: drives backwards instead of turning "
       "round, and saturates (report Fig. 3).",
       forward_backward_scenario(true)},
      {"sine_path", "Sinusoidal waypoint path, constrained",
       "21 waypoints along y = 0.5 sin x at 0.3 m/s with turning cost 10 under the motor "
       "constraints, each reached within 5 cm (report Fig. 4).",
       sine_path_scenario()},
      {"fast_circle", "Circle of waypoints at 0.8 m/s",
       "Too fast for Q = I, R = I without constraints: overshoots its second waypoint and "
       "circles it without reaching it (report Fig. 5).",
       fast_circle_scenario()},
      {"point", "Constant point (5, -2)",
       "Both curves \"1\": heads for (5, -2) at 0.3 m/s and stops within 5 cm (report §5.1).",
       constant_point_scenario()},
  };
  return scenarios;
}

PlantConfig lab_robot_plant() {
  PlantConfig plant;
  plant.motor_lag = {0.06, 0.06};
  plant.latency = 0.05;
  plant.encoder_ticks = 1440;
  plant.motor_gain = {1.0, 0.95};
  plant.pose_source = PoseSource::kOdometry;
  return plant;
}

RunConfig lab_robot_scenario() {
  RunConfig config = sine_path_scenario();
  config.plant = lab_robot_plant();
  return config;
}

const std::vector<Scenario>& preset_scenarios() {
  static const std::vector<Scenario> scenarios = [] {
    std::vector<Scenario> out = report_scenarios();
    out.push_back({"lab_robot", "Lab robot, as it really is",
                   "Fig. 4's sinusoidal path on the report's motors with 60 ms of motor lag, one "
                   "step of latency, 1440-tick encoders and a 5 % gain error on the right motor; "
                   "the pose from odometry, the error from the true pose: what the report's "
                   "controller does on the robot it was written for.",
                   lab_robot_scenario()});
    return out;
  }();
  return scenarios;
}

}  // namespace ddrive
