#include "plant.h"

#include "ddrive/core/model.h"

namespace ddrive::server {

void SimulatedPlant::reset(const RunConfig& config) {
  pose_ = config.initial_pose;
  wheels_ = {};
  constrained_ = config.constraints.enabled;
}

void SimulatedPlant::apply(const Frame& frame, const RunConfig& config) {
  constrained_ = config.constraints.enabled;  // a PATCH may switch it while paused
  UnicycleInput applied{frame.v, frame.omega};
  wheels_ = WheelSpeeds{frame.omega_left, frame.omega_right};
  if (constrained_) {
    wheels_ = constrained_wheel_speeds(config.constraints.motor, frame.cmd_left, frame.cmd_right);
    applied = to_unicycle(wheels_, config.robot);
  }
  pose_ = step_unicycle(pose_, applied, config.dt);
}

}  // namespace ddrive::server
