#include "ddrive/core/predictor.h"

#include <cmath>
#include <stdexcept>

#include "ddrive/core/model.h"

namespace ddrive {
namespace {

double decay_over(double h, double tau) { return tau > 0.0 ? std::exp(-h / tau) : 0.0; }

}  // namespace

LagDiscretization discretize_lag(double motor_lag, double dt) noexcept {
  if (!(motor_lag > 0.0)) return {};
  const double a = std::exp(-dt / motor_lag);
  return {a, motor_lag * (1.0 - a) / dt};
}

LandingPredictor::LandingPredictor(const ControlModel& model, double dt, const RobotGeometry& robot)
    : motor_lag_(model.motor_lag), latency_(model.latency), dt_(dt), robot_(robot) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    throw std::invalid_argument("dt must be finite and positive");
  }
  for (double time : {model.motor_lag, model.latency}) {
    if (!std::isfinite(time) || time < 0.0 || time > ConfigLimits::kMaxLatency) {
      throw std::invalid_argument("the model's lag and latency must be in [0, 1] s");
    }
  }
  // As SimulatedPlant splits it: a latency of exactly one step is one step, not 0.999...
  delay_steps_ = static_cast<long>(std::floor(latency_ / dt + 1e-9));
  delay_fraction_ = latency_ - static_cast<double>(delay_steps_) * dt;
  if (delay_fraction_ < 1e-9 * dt) delay_fraction_ = 0.0;
  decay_fraction_ = decay_over(delay_fraction_, motor_lag_);
  decay_step_ = decay_over(dt, motor_lag_);
  decay_rest_ = decay_over(dt - delay_fraction_, motor_lag_);
  reset();
}

void LandingPredictor::reset() noexcept {
  step_ = 0;
  wheels_ = {};
  targets_.assign(static_cast<std::size_t>(delay_steps_ + 2), WheelSpeeds{});
}

const WheelSpeeds& LandingPredictor::target(long k) const noexcept {
  static const WheelSpeeds kRest{};
  if (k < 0) return kRest;
  return targets_[static_cast<std::size_t>(k) % targets_.size()];
}

void LandingPredictor::advance(double h, double decay, const WheelSpeeds& target,
                               WheelSpeeds& wheels, Pose* pose) const noexcept {
  // omega(h) = u + (omega(0) - u) e^{-h/tau};
  // angle(h) = angle(0) + u h + (omega(0) - u) tau (1 - e^{-h/tau}).
  const double gap_left = wheels.left - target.left;
  const double gap_right = wheels.right - target.right;
  const double spread = motor_lag_ * (1.0 - decay);  // [s]; 0 without lag
  wheels.left = target.left + gap_left * decay;
  wheels.right = target.right + gap_right * decay;
  if (!pose) return;
  const double turned_left = target.left * h + gap_left * spread;     // [rad]
  const double turned_right = target.right * h + gap_right * spread;  // [rad]
  *pose = integrate_arc(*pose, robot_.wheel_radius * turned_left,
                        robot_.wheel_radius * turned_right, robot_.half_track);
}

Landing LandingPredictor::predict(const Pose& measured) const noexcept {
  Landing out;
  out.pose = measured;
  out.wheels = wheels_;
  // Over [k dt, k dt + f] the wheels follow command k - m - 1, then each whole step one of
  // k - m, ..., k - 1.
  const long k = step_;
  if (delay_fraction_ > 0.0) {
    advance(delay_fraction_, decay_fraction_, target(k - delay_steps_ - 1), out.wheels, &out.pose);
  }
  for (long i = 0; i < delay_steps_; ++i) {
    advance(dt_, decay_step_, target(k - delay_steps_ + i), out.wheels, &out.pose);
  }
  out.velocity = to_unicycle(out.wheels, robot_);
  return out;
}

Pose LandingPredictor::next_pose(const Pose& measured, const WheelSpeeds& command) const noexcept {
  // Over [k dt, (k + 1) dt]: command k - m - 1 for f, then command k - m (this one when m = 0).
  const long k = step_;
  Pose pose = measured;
  WheelSpeeds wheels = wheels_;
  if (delay_fraction_ > 0.0) {
    advance(delay_fraction_, decay_fraction_, target(k - delay_steps_ - 1), wheels, &pose);
  }
  const WheelSpeeds& last = delay_steps_ == 0 ? command : target(k - delay_steps_);
  advance(dt_ - delay_fraction_, delay_fraction_ > 0.0 ? decay_rest_ : decay_step_, last, wheels,
          &pose);
  return pose;
}

void LandingPredictor::sent(const WheelSpeeds& command) noexcept {
  const long k = step_;
  targets_[static_cast<std::size_t>(k) % targets_.size()] = command;
  // Over [k dt, (k + 1) dt]: command k - m - 1 for f, then command k - m.
  if (delay_fraction_ > 0.0) {
    advance(delay_fraction_, decay_fraction_, target(k - delay_steps_ - 1), wheels_, nullptr);
  }
  advance(dt_ - delay_fraction_, delay_fraction_ > 0.0 ? decay_rest_ : decay_step_,
          target(k - delay_steps_), wheels_, nullptr);
  ++step_;
}

}  // namespace ddrive
