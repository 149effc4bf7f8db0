#include "ddrive/core/feasibility.h"

#include <algorithm>
#include <cmath>

#include "ddrive/core/model.h"
#include "ddrive/core/reference.h"
#include "ddrive/core/time_scaling.h"

namespace ddrive {
namespace {

// The demands of one step against the limits, folded into `out`.
void add_step(Feasibility& out, const WheelLimits& limits, const UnicycleInput& u,
              const RobotGeometry& robot, double t, long& over) {
  const WheelSpeeds demand = to_wheel_speeds(u, robot);
  bool exceeded = false;
  for (int wheel = 0; wheel < 2; ++wheel) {
    const double speed = wheel == 0 ? demand.left : demand.right;
    const double limit = limits.of(wheel, speed);
    const double ratio = std::abs(speed) / limit;
    exceeded = exceeded || ratio > 1.0;
    if (ratio > out.peak_ratio) {
      out.peak_ratio = ratio;
      out.worst_t = t;
      out.worst_wheel = wheel;
      out.worst_demand = speed;
      out.worst_limit = limit;
    }
  }
  if (exceeded) ++over;
}

}  // namespace

Feasibility scan_feasibility(const RunConfig& config, const ReferenceTiming& timing) {
  const WheelLimits limits = wheel_limits(config.constraints.motor);
  Feasibility out;
  long over = 0;
  long steps = 0;
  if (config.mode == Mode::kPath || (config.trajectory.x.curve == Curve::kConstant &&
                                     config.trajectory.y.curve == Curve::kConstant)) {
    const double speed =
        config.mode == Mode::kPath ? config.path.speed : config.trajectory.point_speed;
    add_step(out, limits, UnicycleInput{speed, 0.0}, config.robot, 0.0, over);
    steps = 1;
  } else {
    TrajectoryReference reference(config.trajectory.x, config.trajectory.y, timing);
    const long max_steps = std::lround(ConfigLimits::kMaxDuration / config.dt);
    steps = timing.scaled() ? timing.steps_to(config.duration, max_steps)
                            : std::max(1L, std::lround(config.duration / config.dt));
    for (long k = 0; k < steps; ++k) {
      const DesiredState desired = reference.at(k);
      add_step(out, limits, UnicycleInput{desired.v, desired.omega}, config.robot, reference.tau(k),
               over);
    }
  }
  out.feasible = out.peak_ratio <= 1.0;
  out.infeasible_fraction = static_cast<double>(over) / static_cast<double>(std::max(1L, steps));
  out.scaled_peak_ratio = out.peak_ratio;
  return out;
}

double WheelLimits::of(int wheel, double speed) const {
  if (wheel == 0) return speed < 0.0 ? left_reverse : left_forward;
  return speed < 0.0 ? right_reverse : right_forward;
}

WheelLimits wheel_limits(const MotorModel& motor) {
  return WheelLimits{motor.left.forward.omega_255(), motor.left.reverse.omega_255(),
                     motor.right.forward.omega_255(), motor.right.reverse.omega_255()};
}

Feasibility check_feasibility(const RunConfig& config) {
  validate(config);
  Feasibility out = scan_feasibility(config, ReferenceTiming(config.dt));
  out.uniform_time_scale = std::max(1.0, out.peak_ratio / config.trajectory.time_scaling.margin);
  out.scaled_peak_ratio = out.peak_ratio;
  if (config.mode == Mode::kTrajectory &&
      config.trajectory.time_scaling.mode != TimeScalingMode::kNone) {
    out.scaled_peak_ratio = scan_feasibility(config, make_timing(config)).peak_ratio;
  }
  return out;
}

}  // namespace ddrive
