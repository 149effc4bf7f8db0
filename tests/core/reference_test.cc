#include "ddrive/core/reference.h"

#include <gtest/gtest.h>

#include "ddrive/core/angle.h"

namespace ddrive {
namespace {

TEST(Curves, EvaluateWithAmplitudeAndFrequency) {
  EXPECT_DOUBLE_EQ(evaluate({Curve::kConstant, 5.0, 3.0}, 7.0), 5.0);  // frequency ignored
  EXPECT_DOUBLE_EQ(evaluate({Curve::kLinear, 2.0, 0.5}, 4.0), 4.0);    // 2 * (0.5 * 4)
  EXPECT_NEAR(evaluate({Curve::kSin, 0.5, 2.0}, kPi / 4.0), 0.5, 1e-15);
  EXPECT_NEAR(evaluate({Curve::kCos, 1.0, 1.0}, kPi), -1.0, 1e-15);
  EXPECT_NEAR(evaluate({Curve::kTriangle, 1.0, 1.0}, kPi / 2.0), 1.0, 1e-15);
  EXPECT_NEAR(evaluate({Curve::kTriangle, 1.0, 1.0}, kPi / 4.0), 0.5, 1e-15);
  EXPECT_NEAR(evaluate({Curve::kTriangle, 1.0, 1.0}, 3.0 * kPi / 2.0), -1.0, 1e-15);
  EXPECT_NEAR(evaluate({Curve::kQuadratic, 1.0, 2.0}, 1.5), 9.0, 1e-15);
}

TEST(Curves, CatalogNamesRoundTrip) {
  for (const CurveInfo& info : curve_catalog()) {
    ASSERT_TRUE(curve_from_name(info.name).has_value());
    EXPECT_EQ(*curve_from_name(info.name), info.curve);
    EXPECT_EQ(curve_name(info.curve), info.name);
  }
  EXPECT_FALSE(curve_from_name("tan").has_value());
  EXPECT_GE(curve_catalog().size(), 6u);
}

TEST(TrajectoryReference, HeadingAndSpeedOfAStraightLine) {
  // x = 0.3 t, y = 0.4 t: 0.5 m/s along atan2(0.4, 0.3), no turn.
  TrajectoryReference reference({Curve::kLinear, 0.3, 1.0}, {Curve::kLinear, 0.4, 1.0}, 0.05);
  const DesiredState d = reference.at(10);
  EXPECT_NEAR(d.pose.x, 0.15, 1e-15);
  EXPECT_NEAR(d.pose.theta, std::atan2(0.4, 0.3), 1e-12);
  EXPECT_NEAR(d.v, 0.5, 1e-12);
  EXPECT_NEAR(d.omega, 0.0, 1e-9);
}

TEST(TrajectoryReference, ReversalGivesNoOmegaSpike) {
  // x = sin t, y = 0 reverses at t = pi/2 + n pi; theta_d flips between 0 and pi there.
  // Wrapped differences would give omega_d = +-pi/dt = 62.8 rad/s for one step.
  TrajectoryReference reference({Curve::kSin, 1.0, 1.0}, {Curve::kConstant, 0.0, 1.0}, 0.05);
  bool saw_forward = false, saw_backward = false;
  for (long k = 0; k < 400; ++k) {
    const DesiredState d = reference.at(k);
    EXPECT_NEAR(d.omega, 0.0, 1e-9) << "step " << k;
    EXPECT_GE(d.v, kMinReferenceSpeed);
    saw_forward = saw_forward || std::abs(d.pose.theta) < 1e-9;
    saw_backward = saw_backward || std::abs(std::abs(d.pose.theta) - kPi) < 1e-9;
  }
  EXPECT_TRUE(saw_forward);
  EXPECT_TRUE(saw_backward);
}

TEST(TrajectoryReference, OmegaOfACircle) {
  // x = cos t, y = sin t: a unit circle at 1 rad/s; V_d = 1 m/s up to the chord factor.
  TrajectoryReference reference({Curve::kCos, 1.0, 1.0}, {Curve::kSin, 1.0, 1.0}, 0.05);
  for (long k = 0; k < 200; ++k) {
    const DesiredState d = reference.at(k);
    EXPECT_NEAR(d.omega, 1.0, 1e-9);
    EXPECT_NEAR(d.v, 2.0 * std::sin(0.025) / 0.05, 1e-12);  // chord length / dt
  }
}

TEST(TrajectoryReference, StandingStillHoldsHeadingAtTheFloorSpeed) {
  // x = t^2 with frequency 0 stands still at 0: V_d at the floor, heading held at 0.
  TrajectoryReference reference({Curve::kQuadratic, 1.0, 0.0}, {Curve::kSin, 0.0, 1.0}, 0.05);
  const DesiredState d = reference.at(3);
  EXPECT_DOUBLE_EQ(d.v, kMinReferenceSpeed);
  EXPECT_DOUBLE_EQ(d.pose.theta, 0.0);
  EXPECT_DOUBLE_EQ(d.omega, 0.0);
}

TEST(TrajectoryReference, ConstantCurvesMakeAPoint) {
  EXPECT_TRUE(TrajectoryReference({Curve::kConstant, 5.0, 1.0}, {Curve::kConstant, -2.0, 1.0}, 0.05)
                  .is_point());
  EXPECT_FALSE(
      TrajectoryReference({Curve::kConstant, 5.0, 1.0}, {Curve::kSin, 1.0, 1.0}, 0.05).is_point());
}

}  // namespace
}  // namespace ddrive
