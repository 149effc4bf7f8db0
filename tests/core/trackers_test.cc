#include "ddrive/core/trackers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ddrive/core/angle.h"

namespace ddrive {
namespace {

TEST(ChooseDirection, KeepsAHeadingWithinAQuarterTurn) {
  double theta_d = 1.0, v_d = 0.3;
  EXPECT_FALSE(choose_direction(0.0, theta_d, v_d));
  EXPECT_DOUBLE_EQ(theta_d, 1.0);
  EXPECT_DOUBLE_EQ(v_d, 0.3);
}

TEST(ChooseDirection, DrivesBackwardsInsteadOfTurningRound) {
  // The report's example: at (0, 0) facing +x, the reference moves towards (-1, 0):
  // theta_d = pi becomes 0 with a negative speed.
  double theta_d = kPi, v_d = 0.3;
  EXPECT_TRUE(choose_direction(0.0, theta_d, v_d));
  EXPECT_NEAR(theta_d, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(v_d, -0.3);
}

TEST(ChooseDirection, WrapsAcrossPi) {
  // Facing 170 deg, a reference at -170 deg is only 20 deg away: no flip.
  double theta_d = -170.0 * kPi / 180.0, v_d = 0.3;
  EXPECT_FALSE(choose_direction(170.0 * kPi / 180.0, theta_d, v_d));
}

TEST(PathTracker, SteersTowardsTheWaypointWithHeadingErrorOnly) {
  PathTracker tracker({{0.0, 1.0}}, 0.3, StateMatrix::Identity(), InputWeight::Identity(), 0.05,
                      0.05);
  // At the origin facing +x, the waypoint is straight left: theta_d = pi/2, e = [0, 0, -pi/2].
  const ControlStep step = tracker.update(0, Pose{0.0, 0.0, 0.0});
  EXPECT_NEAR(step.desired.theta, kPi / 2.0, 1e-15);
  EXPECT_NEAR(step.error(2), -kPi / 2.0, 1e-15);
  EXPECT_EQ(step.error(0), 0.0);
  EXPECT_EQ(step.error(1), 0.0);
  EXPECT_GT(step.command.omega, 0.0);  // turns left
  // u = -K e + [V_d, 0]: V gets -K(0,2) e_theta on top of 0.3.
  EXPECT_NEAR(step.command.v, 0.3 + step.lqr.k(0, 2) * kPi / 2.0, 1e-12);
  EXPECT_NEAR(step.distance, 1.0, 1e-15);
  EXPECT_EQ(step.waypoint, 0);
}

TEST(PathTracker, AdvancesWithinToleranceAndFinishes) {
  PathTracker tracker({{0.0, 0.0}, {0.02, 0.0}, {1.0, 0.0}}, 0.3, StateMatrix::Identity(),
                      InputWeight::Identity(), 0.05, 0.05);
  // The first two waypoints lie within 5 cm of the start: both are passed at once.
  ControlStep step = tracker.update(0, Pose{0.0, 0.0, 0.0});
  EXPECT_EQ(step.waypoint, 2);
  EXPECT_EQ(tracker.reached(), 2);
  EXPECT_FALSE(step.done);
  step = tracker.update(1, Pose{0.96, 0.0, 0.0});
  EXPECT_TRUE(step.done);
  EXPECT_EQ(tracker.reached(), 3);
  EXPECT_EQ(step.command.v, 0.0);
  EXPECT_EQ(step.command.omega, 0.0);
}

TEST(TrajectoryTracker, ErrorIsPoseMinusReference) {
  // x = t, y = 0 at step 0: q_d = (0, 0, 0) moving at 1 m/s; the robot at (0, 0.1, 0.2).
  TrajectoryConfig line;
  line.x = {Curve::kLinear, 1.0, 1.0};
  line.y = {Curve::kConstant, 0.0, 1.0};
  TrajectoryTracker tracker(line, StateMatrix::Identity(), InputWeight::Identity(), 0.05, 0.05);
  const ControlStep step = tracker.update(0, Pose{0.0, 0.1, 0.2});
  EXPECT_NEAR(step.error(0), 0.0, 1e-15);
  EXPECT_NEAR(step.error(1), 0.1, 1e-15);
  EXPECT_NEAR(step.error(2), 0.2, 1e-15);
  const Input expected = -step.lqr.k * step.error + Input(1.0, 0.0);
  EXPECT_NEAR(step.command.v, expected(0), 1e-12);
  EXPECT_NEAR(step.command.omega, expected(1), 1e-12);
  EXPECT_LT(step.command.omega, 0.0);  // left of the line and turned left: turn right
}

TEST(TrajectoryTracker, ConstantPointHeadsForItAtThePointSpeed) {
  TrajectoryConfig point;
  point.x = {Curve::kConstant, 5.0, 1.0};
  point.y = {Curve::kConstant, -2.0, 1.0};
  point.point_speed = 0.3;
  TrajectoryTracker tracker(point, StateMatrix::Identity(), InputWeight::Identity(), 0.05, 0.05);
  ASSERT_TRUE(tracker.is_point());
  const ControlStep step = tracker.update(0, Pose{0.0, 0.0, std::atan2(-2.0, 5.0)});
  EXPECT_NEAR(step.desired.theta, std::atan2(-2.0, 5.0), 1e-15);
  EXPECT_NEAR(step.command.v, 0.3, 1e-12);  // facing it: no correction
  EXPECT_NEAR(step.command.omega, 0.0, 1e-12);
  EXPECT_NEAR(step.distance, std::hypot(5.0, 2.0), 1e-12);
  EXPECT_TRUE(tracker.update(1, Pose{4.97, -1.98, 0.0}).done);
}

// What a heading follower integrates: only the offset across its heading, and nothing while
// it faces away from the waypoint or is far off the leg.
TEST(LegIntegrand, IsTheOffsetAcrossTheHeadingHeldWhileTurningOrFarOff) {
  const Waypoint from{0.0, 0.0};
  const Waypoint to{2.0, 0.0};
  const double tolerance = 0.05;
  // 0.1 m left of the leg, heading 0.2 rad across it: n = (-sin 0.2, cos 0.2),
  // d = (0, 0.1), n . d = 0.1 cos 0.2, the integrand (n . d) n.
  const Pose pose{1.0, 0.1, 0.0};
  const Eigen::Vector2d z = leg_integrand(from, to, pose, 0.2, 0.1, tolerance);
  EXPECT_NEAR(z(0), -0.1 * std::cos(0.2) * std::sin(0.2), 1e-15);
  EXPECT_NEAR(z(1), 0.1 * std::cos(0.2) * std::cos(0.2), 1e-15);
  // Nothing along the heading: the integral does not drive the speed.
  EXPECT_NEAR(z.dot(Eigen::Vector2d(std::cos(0.2), std::sin(0.2))), 0.0, 1e-15);
  // Facing more than kIntegratingHeadingError away from the waypoint: held.
  EXPECT_EQ(leg_integrand(from, to, pose, 0.2, kIntegratingHeadingError + 0.01, tolerance),
            Eigen::Vector2d::Zero());
  // Further than kIntegratingOffset tolerances off the leg: held.
  const Pose far{1.0, kIntegratingOffset * tolerance + 0.01, 0.0};
  EXPECT_EQ(leg_integrand(from, to, far, 0.0, 0.0, tolerance), Eigen::Vector2d::Zero());
  // Just within: integrated.
  const Pose near{1.0, kIntegratingOffset * tolerance - 0.01, 0.0};
  EXPECT_GT(leg_integrand(from, to, near, 0.0, 0.0, tolerance)(1), 0.0);
}

}  // namespace
}  // namespace ddrive
