#include "ddrive/core/landing_reference.h"

#include <cmath>

#include "ddrive/core/angle.h"

namespace ddrive {

DesiredState oriented_like(DesiredState desired, double theta_d) noexcept {
  if (std::abs(wrap_angle(desired.pose.theta - theta_d)) > 0.5 * kPi) {
    desired.pose.theta = wrap_angle(desired.pose.theta + kPi);
    desired.v = -desired.v;
  }
  return desired;
}

DesiredState interpolated(const DesiredState& a, const DesiredState& b, double w) noexcept {
  DesiredState out;
  out.pose.x = a.pose.x + w * (b.pose.x - a.pose.x);
  out.pose.y = a.pose.y + w * (b.pose.y - a.pose.y);
  out.pose.theta = wrap_angle(a.pose.theta + w * wrap_angle(b.pose.theta - a.pose.theta));
  out.v = a.v + w * (b.v - a.v);
  out.omega = a.omega + w * (b.omega - a.omega);
  return out;
}

}  // namespace ddrive
