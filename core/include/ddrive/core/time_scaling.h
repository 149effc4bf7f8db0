// Time scaling of a trajectory reference: tau, the curve's own time, at each control step.
#pragma once

#include <memory>
#include <vector>

#include "ddrive/core/config.h"

namespace ddrive {

// tau_k for k >= 0: k dt (none), k dt / factor (uniform), or a table (auto), extrapolated at
// its last rate past its end. Steps past the end are asked for by the reference's look-ahead.
class ReferenceTiming {
 public:
  // The curve's own timing: tau_k = k dt, computed as the unscaled reference always has.
  explicit ReferenceTiming(double dt) : dt_(dt) {}

  static ReferenceTiming uniform(double dt, double factor);
  static ReferenceTiming table(double dt, std::vector<double> tau);

  double tau(long step) const noexcept;
  double dt() const { return dt_; }
  bool scaled() const { return factor_ != 1.0 || tau_ != nullptr; }
  // The first step at which tau reaches `duration` [s of curve time], at most `max_steps`.
  long steps_to(double duration, long max_steps) const noexcept;

 private:
  double dt_;            // [s]
  double factor_ = 1.0;  // real time / curve time, uniform
  // [s], auto; shared, so that the reference and the controller hold one table.
  std::shared_ptr<const std::vector<double>> tau_;
};

// The timing trajectory.time_scaling asks for:
// - none: the curve's own.
// - uniform: factor = max(1, peak / margin), the peak of the wheel demands over the limits
//   (check_feasibility), so that the scaled peak is margin x the limit.
// - auto: a forward-backward pass over samples of the curve (as WPILib's
//   TrajectoryParameterizer and TOPP-RA do). At each sample the rate r = d tau / d t is
//   bounded by 1 (never faster than the curve) and by the wheel limits,
//     r |V_c +- R omega_c| / r_wheel <= margin x limit   (V_c, omega_c per unit of tau),
//   and the speed v = r V_c along the path by the acceleration, from rest at the start,
//     forward:  v[i+1]^2 <= v[i]^2 + 2 max_accel ds[i],   backward: v[i]^2 <= v[i+1]^2 + 2
//     max_accel ds[i];
//   then t(tau) = integral of d tau / r, inverted at t = k dt.
// @throws ConfigError for a config validate() rejects.
ReferenceTiming make_timing(const RunConfig& config);

}  // namespace ddrive
