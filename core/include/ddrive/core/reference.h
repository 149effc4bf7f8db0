// Desired states of the trajectory tracker (report §4.1).
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>

#include "ddrive/core/curves.h"
#include "ddrive/core/time_scaling.h"
#include "ddrive/core/types.h"

namespace ddrive {

// The report's floor on V_d: the linearized system is uncontrollable at V_d = 0.
inline constexpr double kMinReferenceSpeed = 1e-5;  // [m/s]

struct DesiredState {
  Pose pose;           // x_d, y_d [m]; theta_d [rad]: direction of travel along the reference
  double v = 0.0;      // V_d [m/s], >= kMinReferenceSpeed
  double omega = 0.0;  // omega_d [rad/s]
};

// Samples a parameterized trajectory at its own time tau_k (k dt without time scaling) and
// derives its desired state, p[k] = p(tau_k):
//   theta_d[k] = atan2(y[k+1] - y[k], x[k+1] - x[k])
//   V_d[k]     = |p[k+1] - p[k]| / dt            (floored at kMinReferenceSpeed)
//   omega_d[k] = fold(theta_d[k+1] - theta_d[k]) / dt
// where fold() maps an angle difference into [-pi/2, pi/2]. A reversal of the direction of
// travel turns theta_d by pi in one step; folding sees it as the line it is (no change),
// where wrapping alone would give a one-step spike of +-pi/dt (or 2 pi/dt unwrapped).
// Where the reference stands still, theta_d holds its last value.
class TrajectoryReference {
 public:
  TrajectoryReference(const CurveSpec& x, const CurveSpec& y, double dt);
  TrajectoryReference(const CurveSpec& x, const CurveSpec& y, ReferenceTiming timing);

  // Both curves constant: the reference is a point to reach, not a trajectory.
  bool is_point() const { return is_point_; }

  // The desired state at step k >= 0. Steps must be asked for in increasing order for the
  // heading hold to see every stationary stretch; any order gives the same result elsewhere.
  DesiredState at(long step) noexcept;

  // The curve's initial direction of travel [rad]: towards the first point, in steps of dt of
  // its own time, at least 1 mm from where it starts; none when it stays within 1 mm for
  // 10,000 steps.
  std::optional<double> start_heading() const noexcept;

  double dt() const { return timing_.dt(); }
  // The curve's own time at step k [s].
  double tau(long step) const noexcept { return timing_.tau(step); }

 private:
  double heading_between(long step) noexcept;  // theta_d[step], with the hold

  struct Sample {
    double tau = std::numeric_limits<double>::quiet_NaN();  // [s]; NaN: none yet
    double x = 0.0;                                         // [m]
    double y = 0.0;                                         // [m]
  };
  // p(tau), from the last samples when tau is one of them: step k asks for p at tau_k,
  // tau_k+1 and tau_k+2 (each twice), step k + 1 again for two of them, so that of twelve
  // curve evaluations a step two remain. The same values either way (evaluate is a function).
  const Sample& sample(double tau) noexcept;

  CurveSpec x_;
  CurveSpec y_;
  ReferenceTiming timing_;
  bool is_point_;
  double held_heading_ = 0.0;  // [rad]
  std::array<Sample, 4> samples_{};
  std::size_t next_sample_ = 0;  // the one sample() overwrites next
};

}  // namespace ddrive
