#include "ddrive/core/reference.h"

#include <cmath>

#include "ddrive/core/angle.h"

namespace ddrive {

TrajectoryReference::TrajectoryReference(const CurveSpec& x, const CurveSpec& y, double dt)
    : TrajectoryReference(x, y, ReferenceTiming(dt)) {}

TrajectoryReference::TrajectoryReference(const CurveSpec& x, const CurveSpec& y,
                                         ReferenceTiming timing)
    : x_(x),
      y_(y),
      timing_(std::move(timing)),
      is_point_(x.curve == Curve::kConstant && y.curve == Curve::kConstant) {}

const TrajectoryReference::Sample& TrajectoryReference::sample(double tau) noexcept {
  for (const Sample& known : samples_) {
    if (known.tau == tau) return known;
  }
  Sample& fresh = samples_[next_sample_];
  next_sample_ = (next_sample_ + 1) % samples_.size();
  fresh = Sample{tau, evaluate(x_, tau), evaluate(y_, tau)};
  return fresh;
}

double TrajectoryReference::heading_between(long step) noexcept {
  const Sample p0 = sample(timing_.tau(step));
  const Sample p1 = sample(timing_.tau(step + 1));
  const double dx = p1.x - p0.x;
  const double dy = p1.y - p0.y;
  // A step shorter than V_floor dt has no direction worth following: hold the last one.
  if (std::hypot(dx, dy) > kMinReferenceSpeed * timing_.dt()) held_heading_ = std::atan2(dy, dx);
  return held_heading_;
}

std::optional<double> TrajectoryReference::start_heading() const noexcept {
  constexpr double kMoved = 1e-3;  // [m]
  const double x0 = evaluate(x_, 0.0);
  const double y0 = evaluate(y_, 0.0);
  for (int k = 1; k <= 10000; ++k) {
    const double tau = static_cast<double>(k) * timing_.dt();
    const double dx = evaluate(x_, tau) - x0;
    const double dy = evaluate(y_, tau) - y0;
    if (std::hypot(dx, dy) >= kMoved) return std::atan2(dy, dx);
  }
  return std::nullopt;
}

DesiredState TrajectoryReference::at(long step) noexcept {
  const double dt = timing_.dt();
  const double t0 = timing_.tau(step);
  const double t1 = timing_.tau(step + 1);
  DesiredState desired;
  const Sample p0 = sample(t0);
  const Sample p1 = sample(t1);
  desired.pose.x = p0.x;
  desired.pose.y = p0.y;
  const double length = std::hypot(p1.x - p0.x, p1.y - p0.y);
  desired.v = std::max(length / dt, kMinReferenceSpeed);
  desired.pose.theta = heading_between(step);
  const double next_heading = heading_between(step + 1);
  // heading_between(step + 1) moved the hold forward; the next call for `step + 1` recomputes
  // the same value from the same samples, so the sequence stays consistent.
  desired.omega = fold_half_turn(next_heading - desired.pose.theta) / dt;
  return desired;
}

}  // namespace ddrive
