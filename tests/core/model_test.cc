#include "ddrive/core/model.h"

#include <gtest/gtest.h>

#include "ddrive/core/angle.h"
#include "ddrive/core/linearization.h"

namespace ddrive {
namespace {

TEST(Angle, WrapsIntoMinusPiPi) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.5), 0.5);
  EXPECT_NEAR(wrap_angle(3.0 * kPi / 2.0), -kPi / 2.0, 1e-15);  // 270 deg is -90 deg
  EXPECT_NEAR(wrap_angle(-5.0 * kPi / 2.0), -kPi / 2.0, 1e-15);
  EXPECT_NEAR(std::abs(wrap_angle(kPi)), kPi, 1e-15);
}

TEST(Angle, FoldsHalfTurns) {
  EXPECT_NEAR(fold_half_turn(kPi), 0.0, 1e-15);  // a reversal is no change of line
  EXPECT_NEAR(fold_half_turn(kPi + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(fold_half_turn(-kPi + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(fold_half_turn(0.2), 0.2, 1e-15);
}

TEST(Model, StepsAlongTheHeading) {
  // Heading 90 deg at 1 m/s for 0.05 s: 5 cm up, and 0.05 rad of turn at 1 rad/s.
  const Pose next = step_unicycle(Pose{1.0, 2.0, kPi / 2.0}, UnicycleInput{1.0, 1.0}, 0.05);
  EXPECT_NEAR(next.x, 1.0, 1e-15);
  EXPECT_NEAR(next.y, 2.05, 1e-15);
  EXPECT_NEAR(next.theta, kPi / 2.0 + 0.05, 1e-15);
}

TEST(Model, KeepsThetaWrapped) {
  const Pose next = step_unicycle(Pose{0.0, 0.0, 3.1}, UnicycleInput{0.0, 2.0}, 0.05);
  EXPECT_NEAR(next.theta, 3.2 - 2.0 * kPi, 1e-12);
}

TEST(Model, WheelSpeedsOfTheReportRobot) {
  const RobotGeometry robot;  // r = 32.5 mm, R = 63 mm
  // Straight at the report's top speed 0.388 m/s: both wheels at 0.388 / 0.0325 = 11.94 rad/s.
  const WheelSpeeds straight = to_wheel_speeds(UnicycleInput{0.388, 0.0}, robot);
  EXPECT_NEAR(straight.left, 11.938461538, 1e-8);
  EXPECT_NEAR(straight.right, 11.938461538, 1e-8);
  // Turning in place at 1 rad/s: the wheels run at -+R omega / r = -+0.063 / 0.0325 = 1.938.
  const WheelSpeeds spin = to_wheel_speeds(UnicycleInput{0.0, 1.0}, robot);
  EXPECT_NEAR(spin.left, -1.938461538, 1e-8);
  EXPECT_NEAR(spin.right, 1.938461538, 1e-8);
}

TEST(Model, WheelMapsAreInverse) {
  const RobotGeometry robot{0.05, 0.1};
  const UnicycleInput input{0.3, -0.7};
  const UnicycleInput back = to_unicycle(to_wheel_speeds(input, robot), robot);
  EXPECT_NEAR(back.v, input.v, 1e-14);
  EXPECT_NEAR(back.omega, input.omega, 1e-14);
}

TEST(Linearization, MatchesTheReport) {
  // V_d = 2, theta_d = 90 deg, dt = 0.1: A(0,2) = -V sin dt = -0.2, A(1,2) = V cos dt = 0.
  const Linearization lin = linearize(2.0, kPi / 2.0, 0.1);
  EXPECT_NEAR(lin.a(0, 2), -0.2, 1e-15);
  EXPECT_NEAR(lin.a(1, 2), 0.0, 1e-15);
  EXPECT_EQ(lin.a.diagonal(), Eigen::Vector3d::Ones());
  EXPECT_NEAR(lin.b(0, 0), 0.0, 1e-15);
  EXPECT_NEAR(lin.b(1, 0), 0.1, 1e-15);
  EXPECT_NEAR(lin.b(2, 1), 0.1, 1e-15);
}

TEST(Linearization, IsTheJacobianOfTheStep) {
  // Central differences of the nonlinear step at the reference agree with A and B.
  const double v = 0.7, theta = 0.9, dt = 0.05, h = 1e-6;
  const Linearization lin = linearize(v, theta, dt);
  const Pose base{0.3, -0.2, theta};
  for (int j = 0; j < 3; ++j) {
    Pose plus = base, minus = base;
    double* p = j == 0 ? &plus.x : j == 1 ? &plus.y : &plus.theta;
    double* m = j == 0 ? &minus.x : j == 1 ? &minus.y : &minus.theta;
    *p += h;
    *m -= h;
    const Pose fp = step_unicycle(plus, {v, 0.2}, dt), fm = step_unicycle(minus, {v, 0.2}, dt);
    EXPECT_NEAR((fp.x - fm.x) / (2 * h), lin.a(0, j), 1e-8);
    EXPECT_NEAR((fp.y - fm.y) / (2 * h), lin.a(1, j), 1e-8);
    EXPECT_NEAR((fp.theta - fm.theta) / (2 * h), lin.a(2, j), 1e-8);
  }
}

}  // namespace
}  // namespace ddrive
