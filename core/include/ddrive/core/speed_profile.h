// The speed along a sampled path within the wheels' limits and an acceleration bound: the
// one profile of the auto time scaling (time_scaling.h) and the cross-track follower's
// (path_follower.h).
#pragma once

#include <span>
#include <vector>

#include "ddrive/core/feasibility.h"
#include "ddrive/core/types.h"

namespace ddrive {

// The largest scale s <= cap at which both wheels stay within margin x their limit, where
// wheel w turns at s d_w / unit [rad/s]:
//   s |d_w| <= margin unit limits.of(w, d_w)  for w = left, right.
// `demand` holds d_left, d_right: with unit 1, each wheel's speed [rad/s] at s = 1 (the auto
// time scaling's, per unit of the curve's rate d tau / d t); with unit r, each wheel's speed
// per unit of the chassis' speed times r, 1 -+ R kappa (the cross-track follower's). A wheel
// with no demand bounds nothing. Never throws.
double wheel_limited_scale(const WheelLimits& limits, double margin, const WheelSpeeds& demand,
                           double unit, double cap) noexcept;

// Bounds `speed` [m/s] at the samples of a path in place so that |dv/dt| <= max_accel
// [m/s^2] along it: v^2 changes by at most 2 a ds over each piece, forward from the first
// sample and then backward from the last. `piece_length` [m] holds the length ds between
// samples i and i + 1 (speed.size() - 1 of them). Never throws.
void limit_acceleration(std::vector<double>& speed, std::span<const double> piece_length,
                        double max_accel) noexcept;
// The same with every piece `piece_length` [m] long.
void limit_acceleration(std::vector<double>& speed, double piece_length, double max_accel) noexcept;

}  // namespace ddrive
