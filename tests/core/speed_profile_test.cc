// The speed profile that the auto time scaling and the cross-track follower share: the wheels'
// bound on a speed and the acceleration passes over a sampled path.
#include "ddrive/core/speed_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace ddrive {
namespace {

// Forward 20 rad/s and reverse 10 rad/s on the left, 30 and 15 on the right.
constexpr WheelLimits kLimits{20.0, 10.0, 30.0, 15.0};

TEST(SpeedProfile, TheWheelBoundIsTheTighterWheelsAllowedOverItsDemand) {
  // Demands 40 (left) and 15 (right) rad/s at scale 1 against 0.9 x (20, 30): the left binds,
  // s = 0.9 * 20 / 40 = 0.45.
  EXPECT_DOUBLE_EQ(wheel_limited_scale(kLimits, 0.9, WheelSpeeds{40.0, 15.0}, 1.0, 1.0), 0.45);
  // A reverse demand is held to the reverse limit: 0.9 * 15 / 27 = 0.5 on the right.
  EXPECT_DOUBLE_EQ(wheel_limited_scale(kLimits, 0.9, WheelSpeeds{1.0, -27.0}, 1.0, 1.0), 0.5);
  // Within the limits the cap holds, and no demand bounds nothing.
  EXPECT_EQ(wheel_limited_scale(kLimits, 0.9, WheelSpeeds{1.0, 1.0}, 1.0, 0.7), 0.7);
  EXPECT_EQ(wheel_limited_scale(kLimits, 0.9, WheelSpeeds{0.0, 0.0}, 1.0, 3.0), 3.0);
}

TEST(SpeedProfile, TheBoundKeepsEveryWheelWithinItsMarginOfTheLimit) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> demand(-100.0, 100.0), cap(0.0, 5.0);
  for (int trial = 0; trial < 1000; ++trial) {
    const WheelSpeeds d{demand(rng), demand(rng)};
    const double s = wheel_limited_scale(kLimits, 0.8, d, 1.0, cap(rng));
    EXPECT_LE(s * std::abs(d.left), 0.8 * kLimits.of(0, d.left) * (1.0 + 1e-12));
    EXPECT_LE(s * std::abs(d.right), 0.8 * kLimits.of(1, d.right) * (1.0 + 1e-12));
  }
}

TEST(SpeedProfile, AccelerationPassesKeepEveryPieceWithinTwoADsAndTakeTheLargestSuchProfile) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> speed_of(0.0, 2.0), length_of(0.001, 0.05);
  const double a = 0.8;  // [m/s^2]
  std::vector<double> speed(300), length(299);
  for (double& v : speed) v = speed_of(rng);
  for (double& ds : length) ds = length_of(rng);
  speed.front() = 0.0;  // from rest
  const std::vector<double> bound = speed;
  limit_acceleration(speed, length, a);
  for (std::size_t i = 0; i + 1 < speed.size(); ++i) {
    EXPECT_LE(speed[i], bound[i]);
    // v^2 changes by at most 2 a ds over the piece, either way.
    EXPECT_LE(std::abs(speed[i + 1] * speed[i + 1] - speed[i] * speed[i]),
              2.0 * a * length[i] * (1.0 + 1e-9) + 1e-15);
  }
  // The largest such profile: each sample is its bound or held by a neighbour's cone.
  for (std::size_t i = 0; i < speed.size(); ++i) {
    bool held = speed[i] == bound[i];
    if (i > 0)
      held |= std::abs(speed[i] -
                       std::sqrt(speed[i - 1] * speed[i - 1] + 2.0 * a * length[i - 1])) < 1e-12;
    if (i + 1 < speed.size()) {
      held |=
          std::abs(speed[i] - std::sqrt(speed[i + 1] * speed[i + 1] + 2.0 * a * length[i])) < 1e-12;
    }
    EXPECT_TRUE(held) << "sample " << i;
  }
}

TEST(SpeedProfile, EqualPiecesAreTheSameAsTheirLengths) {
  std::vector<double> a{0.0, 3.0, 3.0, 0.5, 3.0, 3.0, 3.0};
  std::vector<double> b = a;
  limit_acceleration(a, 0.02, 1.5);
  limit_acceleration(b, std::vector<double>(b.size() - 1, 0.02), 1.5);
  EXPECT_EQ(a, b);
  // From rest, the second sample is sqrt(2 a ds) = sqrt(0.06).
  EXPECT_DOUBLE_EQ(a[1], std::sqrt(0.06));
}

}  // namespace
}  // namespace ddrive
