// Whether the robot can follow a reference at all: the wheel speeds the reference itself asks
// for, against the motor map's limits, before a run.
#pragma once

#include "ddrive/core/config.h"

namespace ddrive {

// The fastest each wheel turns each way: the motor map's omega_255 = (255 - L) / slope.
struct WheelLimits {
  double left_forward = 0.0;   // [rad/s], > 0
  double left_reverse = 0.0;   // [rad/s], > 0 (the magnitude)
  double right_forward = 0.0;  // [rad/s]
  double right_reverse = 0.0;  // [rad/s]

  // The limit of a wheel (0 left, 1 right) turning at `speed` [rad/s] (its sign's direction).
  double of(int wheel, double speed) const;
};
WheelLimits wheel_limits(const MotorModel& motor);

// The wheel speeds the reference asks for, at each control step, from V_d and omega_d:
//   omega_R = (V_d + R omega_d) / r,  omega_L = (V_d - R omega_d) / r,
// against the limits (travel forward along the reference assumed). A path asks for its
// constant speed on straight lines; a point for point_speed.
struct Feasibility {
  bool feasible = true;              // peak_ratio <= 1
  double peak_ratio = 0.0;           // the largest demand / its limit over the run
  double worst_t = 0.0;              // [s] where it happens (the reference's own time)
  int worst_wheel = 0;               // 0 left, 1 right
  double worst_demand = 0.0;         // [rad/s] the demand there (signed)
  double worst_limit = 0.0;          // [rad/s] the limit there
  double infeasible_fraction = 0.0;  // share of the steps where a demand exceeds its limit
  // The slow-down a uniform time scaling needs for the peak to be margin x the limit
  // (trajectory.time_scaling.margin): max(1, peak_ratio / margin).
  double uniform_time_scale = 1.0;
  // The same peak once the config's time scaling is applied (equal to peak_ratio without).
  double scaled_peak_ratio = 0.0;
};

// @throws ConfigError for a config validate() rejects.
Feasibility check_feasibility(const RunConfig& config);

class ReferenceTiming;
// The scan alone, of the reference under `timing` (uniform_time_scale and scaled_peak_ratio
// left at their defaults). For a config validate() accepts.
Feasibility scan_feasibility(const RunConfig& config, const ReferenceTiming& timing);

}  // namespace ddrive
