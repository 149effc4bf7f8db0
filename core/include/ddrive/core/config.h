// The run configuration shared by the simulator, the REST API and the CSV export.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "ddrive/core/curves.h"
#include "ddrive/core/motor_map.h"
#include "ddrive/core/types.h"

namespace ddrive {

enum class Mode { kTrajectory, kPath };

struct Waypoint {
  double x = 0.0;  // [m]
  double y = 0.0;  // [m]
};

struct TrajectoryConfig {
  CurveSpec x{Curve::kSin, 1.0, 1.0};
  CurveSpec y{Curve::kSin, 0.5, 2.0};
  double point_speed = 0.3;  // [m/s], V_d towards a constant point
};

struct PathConfig {
  std::vector<Waypoint> waypoints{{0.0, 0.0}, {1.0, 0.5}};
  double speed = 0.3;  // [m/s], constant V_d
};

struct ConstraintsConfig {
  bool enabled = false;  // drive the constrained plant (integer commands, deadband, cap)
  MotorModel motor;
};

struct RunConfig {
  Mode mode = Mode::kTrajectory;
  double dt = 0.05;        // [s], Ts
  double duration = 20.0;  // [s]
  RobotGeometry robot;
  Pose initial_pose;
  StateMatrix q = StateMatrix::Identity();  // LQR state weight
  InputWeight r = InputWeight::Identity();  // LQR input weight
  TrajectoryConfig trajectory;
  PathConfig path;
  double tolerance = 0.05;  // [m], reach distance for points and waypoints
  ConstraintsConfig constraints;
};

// Limits a config must respect; the API rejects anything outside them.
struct ConfigLimits {
  static constexpr double kMinDt = 0.001;         // [s]
  static constexpr double kMaxDt = 1.0;           // [s]
  static constexpr double kMaxDuration = 3600.0;  // [s]
  static constexpr std::size_t kMaxWaypoints = 10000;
  static constexpr double kMaxCoordinate = 1e6;  // [m]
  static constexpr double kMaxSpeed = 100.0;     // [m/s]
};

// A rejected field: `pointer` is the JSON pointer of the field in the config document
// (e.g. "/lqr/q"), `message` says what is wrong with it.
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string pointer, const std::string& message)
      : std::invalid_argument(message), pointer_(std::move(pointer)) {}
  const std::string& pointer() const { return pointer_; }

 private:
  std::string pointer_;
};

// @throws ConfigError naming the first field that is out of range or inconsistent.
void validate(const RunConfig& config);

}  // namespace ddrive
