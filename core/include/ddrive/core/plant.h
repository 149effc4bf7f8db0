// The simulated robot: the report's ideal unicycle, its constrained plant, or the robot as it
// really is (motor lag, latency, encoder quantization, motor and radius errors, noise).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <string_view>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/frame.h"
#include "ddrive/core/plant_reading.h"

namespace ddrive {

// One plant per run. Each control step the controller reads measured_pose(), and the step's
// frame goes to apply(), which moves the robot over dt:
//
// - ideal (no `plant`, constraints off): the unicycle takes u = [V, omega] as it is, by the
//   report's Euler step.
// - constrained (no `plant`, constraints on): the wheels turn at what the integer commands
//   produce through the motor map (stall in the deadband, cap at +-255).
// - realistic (`plant` present): each wheel's target is the commanded speed (constrained or
//   not) times its motor gain; it reaches the wheel `latency` later, and the wheel's speed
//   follows it with the first-order lag of its own time constant (motor_lag[wheel])
//     d omega / dt = (target - omega) / motor_lag,
//   integrated exactly over the pieces of each step on which the target is constant:
//     omega(h) = target + (omega(0) - target) exp(-h / motor_lag)
//     angle(h) = angle(0) + target h + (omega(0) - target) motor_lag (1 - exp(-h / motor_lag)).
//   White speed noise is added per wheel and step. The true pose moves along the arc the
//   true radii give; the encoders quantize the true wheel angles; the measured pose is
//   odometry from the encoders with the nominal geometry (as the robot bridge computes it),
//   or the true pose seen through the external sensor's noise.
//
// Deterministic: the same config gives the same sequence; random draws come from
// plant.seed, the wheels' and the sensor's from separate streams.
class SimulatedPlant {
 public:
  // @throws ConfigError for a config validate() rejects.
  explicit SimulatedPlant(const RunConfig& config);

  // Back to the start of a run: the initial pose, the wheels at rest, nothing in flight.
  // @throws ConfigError for a config validate() rejects.
  void reset(const RunConfig& config);

  // "ideal", "constrained" or "realistic".
  std::string_view kind() const;
  bool realistic() const { return realistic_; }

  // The pose the controller sees for the next step.
  const Pose& measured_pose() const { return measured_; }
  // Where the robot is; the measured pose on the report's plants.
  const Pose& true_pose() const { return true_pose_; }
  // The wheel speeds [rad/s] measured over the last step: those that moved the robot on the
  // report's plants, the encoders' on the realistic one.
  const WheelSpeeds& measured_wheel_speeds() const { return measured_speeds_; }
  // What a control step reads (control_step.h): the measured pose and wheel speeds, and the
  // true pose on the realistic plant, where it differs from the measured one.
  PlantReading reading() const {
    return PlantReading{measured_, realistic_ ? std::optional<Pose>(true_pose_) : std::nullopt,
                        measured_speeds_};
  }

  // Drives the robot over one step of config.dt with the step's command (frame.v, frame.omega,
  // frame.omega_left/right, frame.cmd_left/right). `config` is the session's current one:
  // a paused run may switch its constraints. Never throws.
  void apply(const Frame& frame, const RunConfig& config) noexcept;

  // Puts the robot on `pose` (true, measured and odometry alike), the wheels' speeds, angles
  // and the commands in flight kept: a twin re-anchored on a measured pose. Never throws.
  void set_pose(const Pose& pose) noexcept;

 private:
  void apply_realistic(const Frame& frame, const RunConfig& config) noexcept;
  Pose sense(const Pose& pose) noexcept;  // the external sensor
  double wheel_noise() noexcept;

  bool realistic_ = false;
  bool constrained_ = false;
  PlantConfig plant_;
  Pose true_pose_;
  Pose measured_;
  WheelSpeeds measured_speeds_;

  // Realistic plant only.
  long step_ = 0;
  long delay_steps_ = 0;       // whole steps of latency
  double delay_fraction_ = 0;  // [s], the rest of the latency, in [0, dt)
  // The last delay_steps_ + 2 targets, by step modulo the size: what is still in flight.
  std::vector<std::array<double, 2>> targets_;
  std::array<double, 2> speed_{};         // [rad/s], the wheels' true speeds
  std::array<double, 2> angle_{};         // [rad], the wheels' true angles since the start
  std::array<double, 2> sensed_angle_{};  // [rad], the angles at the last step (exact encoders)
  std::array<std::int64_t, 2> ticks_{};   // the encoders' counts at the last step
  Pose odometry_;
  std::mt19937_64 wheel_random_;
  std::mt19937_64 sensor_random_;
  std::normal_distribution<double> normal_;
  std::normal_distribution<double> sensor_normal_;
};

}  // namespace ddrive
