// The run configuration shared by the simulator, the REST API and the CSV export.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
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

enum class TimeScalingMode {
  kNone,     // the curve's own timing (the report)
  kUniform,  // one slow-down factor: the peak wheel demand becomes margin x its limit
  kAuto,     // per point, as fast as the wheel limits x margin and max_accel allow, never faster
};

// How fast the reference runs along its curve: tau, the curve's own time, against t.
struct TimeScalingConfig {
  TimeScalingMode mode = TimeScalingMode::kNone;
  double margin = 0.85;    // share of each wheel's limit the reference may ask for
  double max_accel = 0.5;  // [m/s^2] along the path (auto)
};

// A start facing away from the curve: the robot first turns in place to the curve's initial
// heading while the reference waits at tau = 0, as Nav2's RotationShimController does before
// a path. Without it the reference runs off at once and Q = I, R = I mends the sideways
// error over seconds. The turn: omega = -clamp(gain x heading error, +-max_omega).
struct AlignConfig {
  double tolerance = 0.05;  // [rad], the heading error at which the reference starts
  double gain = 4.0;        // [1/s]; at most 1 / dt (one step would then remove the error)
  double max_omega = 2.0;   // [rad/s]
  double timeout = 5.0;     // [s], the reference starts then, whatever the heading
};

struct TrajectoryConfig {
  CurveSpec x{Curve::kSin, 1.0, 1.0};
  CurveSpec y{Curve::kSin, 0.5, 2.0};
  double point_speed = 0.3;  // [m/s], V_d towards a constant point
  // With time scaling, RunConfig::duration is how much of the curve to follow, in its own
  // time tau; the run ends when tau reaches it.
  TimeScalingConfig time_scaling;
  std::optional<AlignConfig> align;  // absent: the reference starts at once (the report)
};

enum class PathFollower {
  kHeading,     // the report's: steer the heading towards the next waypoint at constant speed
  kCrosstrack,  // follow the polyline (corners rounded within the tolerance), slowing for turns
};

struct PathConfig {
  std::vector<Waypoint> waypoints{{0.0, 0.0}, {1.0, 0.5}};
  double speed = 0.3;  // [m/s], V_d (the top speed of the cross-track follower)
  PathFollower follower = PathFollower::kHeading;
  // The cross-track follower's speed profile: the share of the wheel limits a turn may ask
  // for, and the acceleration along the path.
  double margin = 0.85;
  double max_accel = 0.5;  // [m/s^2]
};

// How a wheel command beyond its limit is brought back within it (constraints on).
enum class Allocation {
  kClip,        // each wheel capped alone (the report): the curvature bends
  kDesaturate,  // both wheel speeds scaled by one factor: the curvature is kept
  kTurnFirst,   // the turn kept, the forward speed shed first
};

struct ConstraintsConfig {
  bool enabled = false;  // drive the constrained plant (integer commands, deadband, cap)
  MotorModel motor;
  Allocation allocation = Allocation::kClip;
};

enum class AntiWindup {
  kConditional,  // no integration while a wheel saturates, and the clamp
  kClamp,        // only the +-limit bound
  kNone,         // neither (for comparison)
};

// Integral action (LQI): the error state gains the integrals of the along-track and
// cross-track position errors, in the desired pose's frame.
struct IntegralConfig {
  std::array<double, 2> q{0.5, 0.5};  // their weights in Q: along, cross
  double limit = 0.5;                 // [m s], bound on each integral
  AntiWindup anti_windup = AntiWindup::kConditional;
};

// Where the controller's pose comes from on the realistic plant.
enum class PoseSource {
  kOdometry,  // integrated from the quantized encoders with the nominal geometry (a robot's ENC)
  kExternal,  // the true pose seen through a noisy sensor (motion capture, a robot's POSE)
};

// The robot as it really is: what the report's ideal and constrained plants leave out. Left
// and right pairs are [left, right]. Every random draw comes from `seed`.
struct PlantConfig {
  // [s], first-order time constant of each wheel's speed, [left, right]; 0 = none
  std::array<double, 2> motor_lag{0.0, 0.0};
  double latency = 0.0;   // [s], from a command leaving the controller to the wheels; 0 = none
  int encoder_ticks = 0;  // [ticks per wheel revolution]; 0 = exact wheel angles
  std::array<double, 2> motor_gain{1.0, 1.0};          // actual / mapped wheel speed
  std::array<double, 2> wheel_radius_scale{1.0, 1.0};  // true radius / the controller's radius
  double wheel_speed_noise = 0.0;  // [rad/s], standard deviation, white, per wheel and step
  PoseSource pose_source = PoseSource::kOdometry;
  std::array<double, 2> pose_noise{0.0, 0.0};  // [m, rad], the external sensor's std. deviation
  std::uint64_t seed = 1;
};

// The control law that turns the tracking error into the command.
enum class ControlLaw {
  kLqr,  // the report's LQR (LQI with lqr.integral)
  kMpc,  // linear time-varying MPC along the reference, over `horizon` steps
};

// The controller's belief about the robot's dynamics, which the realistic plant has as
// PlantConfig::motor_lag and ::latency. Both zero: the report's kinematic model, exactly.
struct ControlModel {
  double motor_lag = 0.0;  // [s], first-order time constant of each wheel's speed; 0 = none
  double latency = 0.0;    // [s], from a command leaving the controller to the wheels; 0 = none

  bool none() const { return motor_lag == 0.0 && latency == 0.0; }
};

struct ControlConfig {
  ControlLaw law = ControlLaw::kLqr;
  int horizon = 20;         // [steps], MPC's prediction horizon
  int max_iterations = 30;  // MPC's QP iterations per step before it falls back to the LQR law
  std::optional<ControlModel> model;  // absent: the report's kinematic model
};

// A robot's twin (a session bound to a robot only): a simulated plant fed the commands the
// robot is sent, put back on the measured pose every `window` seconds. The config's `plant`
// is the twin's (absent: the nominal plant, the motor map without lag).
struct TwinConfig {
  double window = 2.0;  // [s], between re-anchorings on the measured pose
};

struct RunConfig {
  Mode mode = Mode::kTrajectory;
  double dt = 0.05;        // [s], Ts
  double duration = 20.0;  // [s]
  RobotGeometry robot;
  Pose initial_pose;
  StateMatrix q = StateMatrix::Identity();  // LQR state weight
  InputWeight r = InputWeight::Identity();  // LQR input weight
  std::optional<IntegralConfig> integral;   // absent: no integral action (the report)
  TrajectoryConfig trajectory;
  PathConfig path;
  double tolerance = 0.05;  // [m], reach distance for points and waypoints
  ConstraintsConfig constraints;
  // Absent: the report's ideal plant, or its constrained one when constraints are enabled.
  std::optional<PlantConfig> plant;
  ControlConfig control;
  std::optional<TwinConfig> twin;  // absent: no twin (ignored unless bound to a robot)
};

// Limits a config must respect; the API rejects anything outside them.
struct ConfigLimits {
  static constexpr double kMinDt = 0.001;          // [s]
  static constexpr double kMaxDt = 1.0;            // [s]
  static constexpr double kMaxDuration = 86400.0;  // [s], 24 h: a shift-long run is one run
  static constexpr std::size_t kMaxWaypoints = 10000;
  static constexpr double kMaxCoordinate = 1e6;  // [m]
  static constexpr double kMaxSpeed = 100.0;     // [m/s]
  static constexpr double kMaxAccel = 100.0;     // [m/s^2]
  static constexpr double kMaxMotorLag = 1.0;    // [s]
  static constexpr double kMaxLatency = 1.0;     // [s]
  static constexpr int kMaxEncoderTicks = 1000000;
  static constexpr int kMaxHorizon = 100;  // [steps]
  static constexpr int kMaxMpcIterations = 100000;
  static constexpr double kMaxWheelSpeedNoise = 100.0;                 // [rad/s]
  static constexpr double kMaxTwinWindow = 600.0;                      // [s]
  static constexpr std::uint64_t kMaxSeed = (std::uint64_t{1} << 53);  // exact in a JSON number
};

// A rejected field: `pointer` is the JSON pointer of the field in the config document
// (e.g. "/lqr/q", empty for the document itself), `reason` says what is wrong with it, and
// what() says both: "/lqr/q: Q must be symmetric".
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string pointer, std::string reason)
      : std::invalid_argument((pointer.empty() ? std::string("/") : pointer) + ": " + reason),
        pointer_(std::move(pointer)),
        reason_(std::move(reason)) {}
  const std::string& pointer() const { return pointer_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string pointer_;
  std::string reason_;
};

// @throws ConfigError naming the first field that is out of range or inconsistent.
void validate(const RunConfig& config);

}  // namespace ddrive
