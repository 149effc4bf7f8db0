#include "ddrive/core/config.h"

#include <cmath>
#include <sstream>

#include "ddrive/core/angle.h"
#include "ddrive/core/riccati.h"

namespace ddrive {
namespace {

[[noreturn]] void reject(const std::string& pointer, const std::string& message) {
  throw ConfigError(pointer, message);
}

std::string describe(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void require_finite(const std::string& pointer, double value) {
  if (!std::isfinite(value)) reject(pointer, "must be a finite number");
}

void require_range(const std::string& pointer, double value, double low, double high,
                   const char* unit) {
  require_finite(pointer, value);
  if (value < low || value > high) {
    reject(pointer, "must be in [" + describe(low) + ", " + describe(high) + "] " + unit +
                        ", got " + describe(value));
  }
}

void require_positive(const std::string& pointer, double value, double high, const char* unit) {
  require_finite(pointer, value);
  if (value <= 0.0 || value > high) {
    reject(pointer, "must be in (0, " + describe(high) + "] " + unit + ", got " + describe(value));
  }
}

void validate_curve(const std::string& pointer, const CurveSpec& curve) {
  require_range(pointer + "/amplitude", curve.amplitude, -ConfigLimits::kMaxCoordinate,
                ConfigLimits::kMaxCoordinate, "[m]");
  require_range(pointer + "/frequency", curve.frequency, -1000.0, 1000.0, "[1/s]");
}

void validate_motor(const std::string& pointer, const MotorDirection& direction) {
  require_finite(pointer + "/slope", direction.slope);
  require_finite(pointer + "/deadband", direction.deadband);
  if (const auto problem = check_motor_direction(direction)) {
    reject(pointer + "/" + std::string(problem->field), problem->reason);
  }
}

void validate_plant(const PlantConfig& plant) {
  // One lag for both wheels is written as one number, and named so.
  if (plant.motor_lag[0] == plant.motor_lag[1]) {
    require_range("/plant/motor_lag", plant.motor_lag[0], 0.0, ConfigLimits::kMaxMotorLag, "[s]");
  }
  require_range("/plant/motor_lag/0", plant.motor_lag[0], 0.0, ConfigLimits::kMaxMotorLag, "[s]");
  require_range("/plant/motor_lag/1", plant.motor_lag[1], 0.0, ConfigLimits::kMaxMotorLag, "[s]");
  require_range("/plant/latency", plant.latency, 0.0, ConfigLimits::kMaxLatency, "[s]");
  if (plant.encoder_ticks < 0 || plant.encoder_ticks > ConfigLimits::kMaxEncoderTicks) {
    reject("/plant/encoder_ticks",
           "must be in [0, " + std::to_string(ConfigLimits::kMaxEncoderTicks) +
               "] [ticks per revolution], got " + std::to_string(plant.encoder_ticks));
  }
  const char* const gain_pointers[] = {"/plant/motor_gain/0", "/plant/motor_gain/1"};
  const char* const scale_pointers[] = {"/plant/wheel_radius_scale/0",
                                        "/plant/wheel_radius_scale/1"};
  for (std::size_t i = 0; i < 2; ++i) {
    require_range(gain_pointers[i], plant.motor_gain[i], 0.0, 2.0, "[actual / mapped speed]");
    require_positive(scale_pointers[i], plant.wheel_radius_scale[i], 2.0,
                     "[true / nominal radius]");
  }
  require_range("/plant/wheel_speed_noise", plant.wheel_speed_noise, 0.0,
                ConfigLimits::kMaxWheelSpeedNoise, "[rad/s]");
  require_range("/plant/pose_noise/0", plant.pose_noise[0], 0.0, 10.0, "[m]");
  require_range("/plant/pose_noise/1", plant.pose_noise[1], 0.0, kPi, "[rad]");
  if (plant.seed > ConfigLimits::kMaxSeed) {
    reject("/plant/seed", "must be in [0, 2^53], got " + std::to_string(plant.seed));
  }
}

void validate_control(const ControlConfig& control) {
  if (control.horizon < 1 || control.horizon > ConfigLimits::kMaxHorizon) {
    reject("/control/horizon", "must be in [1, " + std::to_string(ConfigLimits::kMaxHorizon) +
                                   "] [steps], got " + std::to_string(control.horizon));
  }
  if (control.max_iterations < 1 || control.max_iterations > ConfigLimits::kMaxMpcIterations) {
    reject("/control/max_iterations", "must be in [1, " +
                                          std::to_string(ConfigLimits::kMaxMpcIterations) +
                                          "], got " + std::to_string(control.max_iterations));
  }
  if (control.model) {
    require_range("/control/model/motor_lag", control.model->motor_lag, 0.0,
                  ConfigLimits::kMaxMotorLag, "[s]");
    require_range("/control/model/latency", control.model->latency, 0.0, ConfigLimits::kMaxLatency,
                  "[s]");
  }
}

}  // namespace

void validate(const RunConfig& config) {
  require_range("/dt", config.dt, ConfigLimits::kMinDt, ConfigLimits::kMaxDt, "[s]");
  require_positive("/duration", config.duration, ConfigLimits::kMaxDuration, "[s]");
  require_positive("/robot/wheel_radius", config.robot.wheel_radius, 10.0, "[m]");
  require_positive("/robot/half_track", config.robot.half_track, 10.0, "[m]");
  require_range("/initial_pose/x", config.initial_pose.x, -ConfigLimits::kMaxCoordinate,
                ConfigLimits::kMaxCoordinate, "[m]");
  require_range("/initial_pose/y", config.initial_pose.y, -ConfigLimits::kMaxCoordinate,
                ConfigLimits::kMaxCoordinate, "[m]");
  require_range("/initial_pose/theta", config.initial_pose.theta, -kPi, kPi, "[rad]");
  if (auto problem = check_state_weight(config.q)) reject("/lqr/q", *problem);
  if (auto problem = check_input_weight(config.r)) reject("/lqr/r", *problem);
  validate_curve("/trajectory/x", config.trajectory.x);
  validate_curve("/trajectory/y", config.trajectory.y);
  require_positive("/trajectory/point_speed", config.trajectory.point_speed,
                   ConfigLimits::kMaxSpeed, "[m/s]");
  require_positive("/trajectory/time_scaling/margin", config.trajectory.time_scaling.margin, 1.0,
                   "[share of the wheel limit]");
  require_positive("/trajectory/time_scaling/max_accel", config.trajectory.time_scaling.max_accel,
                   ConfigLimits::kMaxAccel, "[m/s^2]");
  if (const std::optional<AlignConfig>& align = config.trajectory.align) {
    require_positive("/trajectory/align/tolerance", align->tolerance, kPi, "[rad]");
    require_positive("/trajectory/align/gain", align->gain, 1.0 / config.dt, "[1/s] (1 / dt)");
    require_positive("/trajectory/align/max_omega", align->max_omega, 100.0, "[rad/s]");
    require_positive("/trajectory/align/timeout", align->timeout, ConfigLimits::kMaxDuration,
                     "[s]");
  }
  if (config.integral) {
    require_positive("/lqr/integral/q/0", config.integral->q[0], 1e6, "[weight]");
    require_positive("/lqr/integral/q/1", config.integral->q[1], 1e6, "[weight]");
    require_positive("/lqr/integral/limit", config.integral->limit, 1e3, "[m s]");
  }

  const std::vector<Waypoint>& waypoints = config.path.waypoints;
  if (waypoints.empty()) reject("/path/waypoints", "must hold at least one waypoint");
  if (waypoints.size() > ConfigLimits::kMaxWaypoints) {
    reject("/path/waypoints", "must hold at most " + std::to_string(ConfigLimits::kMaxWaypoints) +
                                  " waypoints, got " + std::to_string(waypoints.size()));
  }
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const std::string pointer = "/path/waypoints/" + std::to_string(i);
    require_range(pointer + "/0", waypoints[i].x, -ConfigLimits::kMaxCoordinate,
                  ConfigLimits::kMaxCoordinate, "[m]");
    require_range(pointer + "/1", waypoints[i].y, -ConfigLimits::kMaxCoordinate,
                  ConfigLimits::kMaxCoordinate, "[m]");
  }
  if (config.mode == Mode::kPath && config.path.follower == PathFollower::kCrosstrack) {
    bool distinct = false;
    for (const Waypoint& w : waypoints) {
      distinct =
          distinct || std::hypot(w.x - waypoints.front().x, w.y - waypoints.front().y) > 1e-9;
    }
    if (!distinct) {
      reject("/path/waypoints",
             "the crosstrack follower needs two distinct waypoints (a path to "
             "follow); the heading follower heads for a single one");
    }
  }
  require_positive("/path/speed", config.path.speed, ConfigLimits::kMaxSpeed, "[m/s]");
  require_positive("/path/margin", config.path.margin, 1.0, "[share of the wheel limit]");
  require_positive("/path/max_accel", config.path.max_accel, ConfigLimits::kMaxAccel, "[m/s^2]");
  require_positive("/tolerance", config.tolerance, ConfigLimits::kMaxCoordinate, "[m]");

  const MotorModel& motor = config.constraints.motor;
  validate_motor("/constraints/motor/left/forward", motor.left.forward);
  validate_motor("/constraints/motor/left/reverse", motor.left.reverse);
  validate_motor("/constraints/motor/right/forward", motor.right.forward);
  validate_motor("/constraints/motor/right/reverse", motor.right.reverse);
  if (config.plant) validate_plant(*config.plant);
  validate_control(config.control);
  if (config.twin) {
    require_positive("/twin/window", config.twin->window, ConfigLimits::kMaxTwinWindow, "[s]");
  }
}

}  // namespace ddrive
