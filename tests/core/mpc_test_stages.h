// What the MPC tests share: random stages along a turning reference, the lab robot's wheel
// limits, and the check of a first command against u_d[0] + du.
#pragma once

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/mpc.h"

namespace ddrive::mpc_testing {

// `count` stages dt [s] apart: a random speed, heading and turn rate at the first, each next
// one turned by omega_d dt with its speeds nudged.
inline std::vector<MpcStage> random_stages(std::mt19937& rng, int count, double dt) {
  std::uniform_real_distribution<double> speed(-0.35, 0.35), angle(-3.1, 3.1), turn(-1.0, 1.0);
  std::vector<MpcStage> stages;
  MpcStage stage{speed(rng), angle(rng), turn(rng)};
  for (int k = 0; k < count; ++k) {
    stages.push_back(stage);
    stage.theta_d += stage.omega_d * dt;
    stage.v_d += 0.01 * turn(rng);
    stage.omega_d += 0.05 * turn(rng);
  }
  return stages;
}

inline WheelLimits lab_limits() { return wheel_limits(MotorModel{}); }

// The step converged, and its command is the first stage's u_d plus `du` [V, omega] within
// `tolerance`.
inline void expect_command(const MpcStep& step, const MpcStage& first, const Input& du,
                           double tolerance) {
  ASSERT_TRUE(step.converged);
  EXPECT_NEAR(step.command.v, first.v_d + du(0), tolerance);
  EXPECT_NEAR(step.command.omega, first.omega_d + du(1), tolerance);
}

}  // namespace ddrive::mpc_testing
