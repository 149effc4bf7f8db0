#include "ddrive/core/plant.h"

#include <cmath>

#include "ddrive/core/angle.h"
#include "ddrive/core/model.h"

namespace ddrive {
namespace {

// Separate streams for the wheels and the sensor, so that turning one noise on leaves the
// other's draws as they were.
std::mt19937_64 stream(std::uint64_t seed, std::uint32_t which) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         which};
  return std::mt19937_64(sequence);
}

}  // namespace

SimulatedPlant::SimulatedPlant(const RunConfig& config) { reset(config); }

std::string_view SimulatedPlant::kind() const {
  if (realistic_) return "realistic";
  return constrained_ ? "constrained" : "ideal";
}

void SimulatedPlant::reset(const RunConfig& config) {
  validate(config);
  realistic_ = config.plant.has_value();
  constrained_ = config.constraints.enabled;
  true_pose_ = config.initial_pose;
  measured_ = config.initial_pose;
  measured_speeds_ = {};
  if (!realistic_) return;

  plant_ = *config.plant;
  step_ = 0;
  // A latency of m steps and a fraction f: command k reaches the wheels at (k + m) dt + f.
  // The small allowance keeps a latency of exactly one step from reading as 0.999... steps.
  delay_steps_ = static_cast<long>(std::floor(plant_.latency / config.dt + 1e-9));
  delay_fraction_ = plant_.latency - static_cast<double>(delay_steps_) * config.dt;
  if (delay_fraction_ < 1e-9 * config.dt) delay_fraction_ = 0.0;
  targets_.assign(static_cast<std::size_t>(delay_steps_ + 2), {0.0, 0.0});
  speed_ = {};
  angle_ = {};
  sensed_angle_ = {};
  ticks_ = {};
  odometry_ = config.initial_pose;
  wheel_random_ = stream(plant_.seed, 1);
  sensor_random_ = stream(plant_.seed, 2);
  normal_.reset();
  sensor_normal_.reset();
  if (plant_.pose_source == PoseSource::kExternal) measured_ = sense(true_pose_);
}

void SimulatedPlant::apply(const Frame& frame, const RunConfig& config) noexcept {
  constrained_ = config.constraints.enabled;  // a PATCH may switch it while paused
  if (realistic_) {
    apply_realistic(frame, config);
    return;
  }
  UnicycleInput applied{frame.v, frame.omega};
  measured_speeds_ = WheelSpeeds{frame.omega_left, frame.omega_right};
  if (constrained_) {
    measured_speeds_ =
        constrained_wheel_speeds(config.constraints.motor, frame.cmd_left, frame.cmd_right);
    applied = to_unicycle(measured_speeds_, config.robot);
  }
  true_pose_ = step_unicycle(true_pose_, applied, config.dt);
  measured_ = true_pose_;
}

void SimulatedPlant::set_pose(const Pose& pose) noexcept {
  true_pose_ = pose;
  measured_ = pose;
  odometry_ = pose;
}

double SimulatedPlant::wheel_noise() noexcept {
  if (plant_.wheel_speed_noise <= 0.0) return 0.0;
  return plant_.wheel_speed_noise * normal_(wheel_random_);
}

Pose SimulatedPlant::sense(const Pose& pose) noexcept {
  Pose seen = pose;
  if (plant_.pose_noise[0] > 0.0) {
    seen.x += plant_.pose_noise[0] * sensor_normal_(sensor_random_);
    seen.y += plant_.pose_noise[0] * sensor_normal_(sensor_random_);
  }
  if (plant_.pose_noise[1] > 0.0) {
    seen.theta = wrap_angle(seen.theta + plant_.pose_noise[1] * sensor_normal_(sensor_random_));
  }
  return seen;
}

void SimulatedPlant::apply_realistic(const Frame& frame, const RunConfig& config) noexcept {
  const double dt = config.dt;
  // What each motor does with the command: the map's speed (or the unconstrained command)
  // times its gain against the map.
  WheelSpeeds mapped{frame.omega_left, frame.omega_right};
  if (constrained_) {
    mapped = constrained_wheel_speeds(config.constraints.motor, frame.cmd_left, frame.cmd_right);
  }
  const std::size_t slots = targets_.size();
  targets_[static_cast<std::size_t>(step_) % slots] = {plant_.motor_gain[0] * mapped.left,
                                                       plant_.motor_gain[1] * mapped.right};
  // In step k the wheels see command k - m - 1 for the first f seconds, then command k - m;
  // commands before the first are zero.
  const auto target = [&](long k) -> std::array<double, 2> {
    if (k < 0) return {0.0, 0.0};
    return targets_[static_cast<std::size_t>(k) % slots];
  };
  struct Piece {
    double duration;  // [s]
    std::array<double, 2> target;
  };
  std::array<Piece, 2> pieces{};
  std::size_t piece_count = 0;
  if (delay_fraction_ > 0.0)
    pieces[piece_count++] = {delay_fraction_, target(step_ - delay_steps_ - 1)};
  pieces[piece_count++] = {dt - delay_fraction_, target(step_ - delay_steps_)};

  const std::array<double, 2> noise{wheel_noise(), wheel_noise()};
  for (std::size_t p = 0; p < piece_count; ++p) {
    const Piece& piece = pieces[p];
    const double h = piece.duration;
    std::array<double, 2> travel{};  // [m], each wheel's contact point
    for (std::size_t i = 0; i < 2; ++i) {
      const double tau = plant_.motor_lag[i];
      const double decay = tau > 0.0 ? std::exp(-h / tau) : 0.0;
      const double u = piece.target[i];
      const double gap = speed_[i] - u;
      const double turned = u * h + gap * tau * (1.0 - decay) + noise[i] * h;  // [rad]
      speed_[i] = u + gap * decay;
      angle_[i] += turned;
      travel[i] = config.robot.wheel_radius * plant_.wheel_radius_scale[i] * turned;
    }
    true_pose_ = integrate_arc(true_pose_, travel[0], travel[1], config.robot.half_track);
  }

  // The encoders: whole ticks of the true angles (counted as a robot counts them), or the
  // angles themselves.
  double d_left = angle_[0] - sensed_angle_[0];
  double d_right = angle_[1] - sensed_angle_[1];
  sensed_angle_ = angle_;
  if (plant_.encoder_ticks > 0) {
    const double radians_per_tick = 2.0 * kPi / plant_.encoder_ticks;
    std::array<std::int64_t, 2> counts{};
    for (std::size_t i = 0; i < 2; ++i) {
      counts[i] = static_cast<std::int64_t>(std::floor(angle_[i] / radians_per_tick));
    }
    d_left = static_cast<double>(counts[0] - ticks_[0]) * radians_per_tick;
    d_right = static_cast<double>(counts[1] - ticks_[1]) * radians_per_tick;
    ticks_ = counts;
  }
  measured_speeds_ = WheelSpeeds{d_left / dt, d_right / dt};
  odometry_ = integrate_odometry(odometry_, d_left, d_right, config.robot);
  measured_ = plant_.pose_source == PoseSource::kExternal ? sense(true_pose_) : odometry_;
  ++step_;
}

}  // namespace ddrive
