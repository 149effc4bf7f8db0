#include "ddrive/core/time_scaling.h"

#include <algorithm>
#include <cmath>

#include "ddrive/core/angle.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/reference.h"
#include "ddrive/core/speed_profile.h"

namespace ddrive {
namespace {

constexpr std::size_t kMaxSamples = 400000;  // of the curve, for the auto pass

// The curve cut into pieces of h [s of curve time] from tau = 0, over the run and the
// reference's look-ahead.
struct CurvePieces {
  double h = 0.0;               // [s of curve time]
  std::vector<double> length;   // [m]
  std::vector<double> heading;  // [rad], held where the curve stands still
};

CurvePieces sample_curve(const RunConfig& config) {
  const TrajectoryConfig& trajectory = config.trajectory;
  const double dt = config.dt;
  const double span = config.duration + 3.0 * dt;  // [s of curve time], with the look-ahead
  CurvePieces curve;
  curve.h = 0.25 * dt;  // the sampling of the curve [s]
  if (span / curve.h > static_cast<double>(kMaxSamples)) {
    curve.h = span / static_cast<double>(kMaxSamples);
  }
  const double h = curve.h;
  const std::size_t pieces = static_cast<std::size_t>(std::ceil(span / h));
  curve.length.resize(pieces);
  curve.heading.resize(pieces);
  double x0 = evaluate(trajectory.x, 0.0);
  double y0 = evaluate(trajectory.y, 0.0);
  double held = 0.0;
  for (std::size_t j = 0; j < pieces; ++j) {
    const double tau = static_cast<double>(j + 1) * h;
    const double x1 = evaluate(trajectory.x, tau);
    const double y1 = evaluate(trajectory.y, tau);
    curve.length[j] = std::hypot(x1 - x0, y1 - y0);
    if (curve.length[j] > kMinReferenceSpeed * h) held = std::atan2(y1 - y0, x1 - x0);
    curve.heading[j] = held;
    x0 = x1;
    y0 = y1;
  }
  return curve;
}

// Per piece, the largest rate d tau / d t: at most 1, and within margin x each wheel's limit
// for the piece's speed and turn per unit of tau (V_c, omega_c).
std::vector<double> rate_bounds(const RunConfig& config, const CurvePieces& curve) {
  const RobotGeometry& robot = config.robot;
  const WheelLimits limits = wheel_limits(config.constraints.motor);
  const double margin = config.trajectory.time_scaling.margin;
  const double h = curve.h;
  const std::size_t pieces = curve.length.size();
  std::vector<double> rate_bound(pieces);
  for (std::size_t j = 0; j < pieces; ++j) {
    const double v_curve = curve.length[j] / h;
    const double w_curve =
        j > 0 ? fold_half_turn(curve.heading[j] - curve.heading[j - 1]) / h : 0.0;
    const WheelSpeeds demand{(v_curve - robot.half_track * w_curve) / robot.wheel_radius,
                             (v_curve + robot.half_track * w_curve) / robot.wheel_radius};
    rate_bound[j] = wheel_limited_scale(limits, margin, demand, 1.0, 1.0);
  }
  return rate_bound;
}

// The along-path speed [m/s] at each sample, within the bounds of the pieces on either side;
// then from rest, |dv/dt| <= max_accel [m/s^2] forward and backward.
std::vector<double> sample_speeds(const CurvePieces& curve, const std::vector<double>& rate_bound,
                                  double max_accel) {
  const std::size_t pieces = curve.length.size();
  const std::size_t samples = pieces + 1;
  std::vector<double> speed(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    const std::size_t before = i > 0 ? i - 1 : 0;
    const std::size_t after = std::min(i, pieces - 1);
    speed[i] = std::min(rate_bound[before] * curve.length[before],
                        rate_bound[after] * curve.length[after]) /
               curve.h;
  }
  speed[0] = 0.0;
  limit_acceleration(speed, curve.length, max_accel);
  return speed;
}

// tau at t = k dt for every step until tau passes the duration (and two steps more, for the
// look-ahead): each piece at constant acceleration from speed[j] to speed[j + 1] (where the
// curve moves), or at its rate bound (where it stands still); tau follows the distance covered.
std::vector<double> tau_of_steps(const RunConfig& config, const CurvePieces& curve,
                                 const std::vector<double>& rate_bound,
                                 const std::vector<double>& speed) {
  struct Piece {
    double duration;  // [s] of real time
    double v0;        // [m/s] at its start
    double accel;     // [m/s^2]
    bool moving;
  };
  const double h = curve.h;
  const std::vector<double>& length = curve.length;
  const std::size_t pieces = length.size();
  const auto piece = [&](std::size_t j) {
    const double v0 = speed[j];
    const double v1 = speed[j + 1];
    if (length[j] > kMinReferenceSpeed * h && v0 + v1 > 1e-12) {
      return Piece{2.0 * length[j] / (v0 + v1), v0, (v1 * v1 - v0 * v0) / (2.0 * length[j]), true};
    }
    return Piece{h / rate_bound[j], 0.0, 0.0, false};
  };
  const double dt = config.dt;
  std::vector<double> tau_of_step;
  const long max_steps = std::lround(ConfigLimits::kMaxDuration / dt) + 3;
  double start = 0.0;  // [s], when piece j starts
  std::size_t j = 0;
  Piece current = piece(0);
  long past_end = 0;
  for (long k = 0; k <= max_steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    while (start + current.duration < t && j + 1 < pieces) {
      start += current.duration;
      current = piece(++j);
    }
    const double into = std::clamp(t - start, 0.0, current.duration);
    const double share =
        current.moving
            ? std::min(1.0, (current.v0 * into + 0.5 * current.accel * into * into) / length[j])
            : into / current.duration;
    const double tau = (static_cast<double>(j) + share) * h;
    tau_of_step.push_back(tau);
    if (tau >= config.duration - 1e-9 && ++past_end > 2) break;
    if (j + 1 >= pieces && into >= current.duration) break;  // the samples are used up
  }
  return tau_of_step;
}

// The auto pass: tau at t = k dt for every step until tau passes the duration, plus the
// reference's look-ahead.
std::vector<double> auto_timing(const RunConfig& config) {
  const CurvePieces curve = sample_curve(config);
  const std::vector<double> rate_bound = rate_bounds(config, curve);
  const std::vector<double> speed =
      sample_speeds(curve, rate_bound, config.trajectory.time_scaling.max_accel);
  return tau_of_steps(config, curve, rate_bound, speed);
}

}  // namespace

ReferenceTiming ReferenceTiming::uniform(double dt, double factor) {
  ReferenceTiming timing(dt);
  timing.factor_ = factor;
  return timing;
}

ReferenceTiming ReferenceTiming::table(double dt, std::vector<double> tau) {
  ReferenceTiming timing(dt);
  timing.tau_ = std::make_shared<const std::vector<double>>(std::move(tau));
  return timing;
}

double ReferenceTiming::tau(long step) const noexcept {
  if (!tau_) {
    const double t = static_cast<double>(step) * dt_;
    return factor_ == 1.0 ? t : t / factor_;
  }
  const std::vector<double>& table = *tau_;
  const long size = static_cast<long>(table.size());
  if (step < size) return table[static_cast<std::size_t>(std::max(step, 0L))];
  // Past the table, at its last rate.
  const double last = table.back();
  const double slope = size > 1 ? last - table[table.size() - 2] : dt_;
  return last + slope * static_cast<double>(step - size + 1);
}

long ReferenceTiming::steps_to(double duration, long max_steps) const noexcept {
  if (!tau_) {
    long steps = std::lround(duration * factor_ / dt_);
    // Rounded down, tau would stop short of the duration by up to half a step.
    if (factor_ != 1.0 && tau(steps) < duration - 1e-9) ++steps;
    return std::clamp(steps, 1L, std::max(1L, max_steps));
  }
  const std::vector<double>& table = *tau_;
  for (long k = 0; k < static_cast<long>(table.size()) && k <= max_steps; ++k) {
    if (table[static_cast<std::size_t>(k)] >= duration - 1e-9) return std::max(1L, k);
  }
  return std::max(1L, std::min(max_steps, static_cast<long>(table.size()) - 1));
}

ReferenceTiming make_timing(const RunConfig& config) {
  validate(config);
  const TimeScalingConfig& scaling = config.trajectory.time_scaling;
  const bool point = config.trajectory.x.curve == Curve::kConstant &&
                     config.trajectory.y.curve == Curve::kConstant;
  if (config.mode != Mode::kTrajectory || point || scaling.mode == TimeScalingMode::kNone) {
    return ReferenceTiming(config.dt);
  }
  if (scaling.mode == TimeScalingMode::kUniform) {
    const Feasibility raw = scan_feasibility(config, ReferenceTiming(config.dt));
    return ReferenceTiming::uniform(config.dt, std::max(1.0, raw.peak_ratio / scaling.margin));
  }
  return ReferenceTiming::table(config.dt, auto_timing(config));
}

}  // namespace ddrive
