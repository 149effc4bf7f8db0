// The cross-track path follower: its smoothed path, its speed profile, and the report's paths.
#include "ddrive/core/path_follower.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>

#include "ddrive/core/angle.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

RunConfig crosstrack(RunConfig config) {
  config.path.follower = PathFollower::kCrosstrack;
  return config;
}

TEST(SmoothedPath, ARightAngleIsRoundedThroughHalfTheTolerance) {
  // (0, 0) -> (1, 0) -> (1, 1): a left turn by pi/2. With 2.5 cm allowed at the corner, the
  // fillet's radius is 0.025 / (1 / cos(pi/4) - 1) = 0.06036 m; the path is 2 - 2 rho + rho pi/2.
  const SmoothedPath path({{0.0, 0.0}, {1.0, 0.0}, {1.0, 1.0}}, 0.025);
  const double rho = 0.025 / (std::sqrt(2.0) - 1.0);
  EXPECT_NEAR(path.length(), 2.0 - 2.0 * rho + rho * kPi / 2.0, 1e-12);
  ASSERT_EQ(path.waypoint_s().size(), 3u);
  const SmoothedPath::Point corner = path.at(path.waypoint_s()[1]);
  EXPECT_NEAR(std::hypot(corner.x - 1.0, corner.y), 0.025, 1e-12);  // passes within 2.5 cm
  EXPECT_NEAR(corner.heading, kPi / 4.0, 1e-12);
  EXPECT_NEAR(corner.curvature, 1.0 / rho, 1e-9);
  // Continuous in position and heading along the whole path, ending at the last waypoint.
  SmoothedPath::Point previous = path.at(0.0);
  for (double s = 0.001; s <= path.length(); s += 0.001) {
    const SmoothedPath::Point p = path.at(s);
    EXPECT_LT(std::hypot(p.x - previous.x, p.y - previous.y), 0.0011) << s;
    EXPECT_LT(std::abs(wrap_angle(p.heading - previous.heading)), 0.001 / rho + 1e-9) << s;
    previous = p;
  }
  EXPECT_NEAR(path.at(path.length()).y, 1.0, 1e-12);
  // A point beside the first segment projects straight onto it.
  const SmoothedPath::Projection side = path.project(0.4, -0.1, 0, 3);
  EXPECT_NEAR(side.s, 0.4, 1e-12);
  EXPECT_NEAR(side.distance, 0.1, 1e-12);
  EXPECT_THROW(SmoothedPath({{1.0, 1.0}, {1.0, 1.0}}, 0.025), std::invalid_argument);
}

TEST(CrosstrackFollower, TheLateralErrorOnAStraightSegmentDecays) {
  RunConfig config = crosstrack(RunConfig{});
  config.mode = Mode::kPath;
  config.duration = 30.0;
  config.path.waypoints = {{0.0, 0.0}, {6.0, 0.0}};
  // At the first waypoint, 0.4 rad off the line: the offset it drives up to decays.
  config.initial_pose = {0.0, 0.0, 0.4};
  Simulation simulation(config);
  const std::vector<Frame> frames = run_to_end(simulation);
  ASSERT_GT(frames.size(), 100u);
  // Q = I, R = I at 0.3 m/s, steering for the line at atan(offset / 0.2 m): the offset
  // overshoots the line once the robot is turned back (the steering is stiffer and less
  // damped than the LQR alone), by under 1 cm, and each swing is smaller than the last
  // (measured: 9.4 mm at 3.5 s, 2.5 mm at 5.9 s, 0.6 mm at 8.1 s).
  for (const Frame& frame : frames) {
    if (frame.t < 3.0) continue;  // the first seconds turn the robot back towards the line
    EXPECT_LT(std::abs(frame.y), 0.01) << frame.t;
    if (frame.t >= 6.0) {
      EXPECT_LT(std::abs(frame.y), 0.003) << frame.t;
    }
    if (frame.t >= 15.0) {
      EXPECT_LT(std::abs(frame.y), 0.0002) << frame.t;
    }
  }
  EXPECT_EQ(simulation.metrics().stop_reason, StopReason::kReached);
  EXPECT_EQ(simulation.metrics().waypoints_reached, 2);
}

TEST(CrosstrackFollower, SlowsBeforeASharpTurnToFitTheWheelLimits) {
  RunConfig config = crosstrack(RunConfig{});
  config.mode = Mode::kPath;
  config.constraints.enabled = true;
  config.path.speed = 0.3;
  config.path.waypoints = {{0.0, 0.0}, {2.0, 0.0}, {2.0, 2.0}};
  const CrosstrackFollower follower(config);
  const SmoothedPath& path = follower.path();
  const double corner = path.waypoint_s()[1];
  const double kappa = path.at(corner).curvature;
  // On the fillet the outer wheel would turn at v (1 + R kappa) / r: within 0.85 of 11.92 rad/s.
  const double v = follower.speed_at(corner);
  EXPECT_LT(v, 0.3);
  EXPECT_LE(v * (1.0 + 0.063 * kappa) / 0.0325, 0.85 * 155.0 / 13.0 + 1e-9);
  // On the straights, the path's speed; slowing down ahead of the turn within max_accel.
  EXPECT_NEAR(follower.speed_at(0.5), 0.3, 1e-12);
  const double before = corner - 0.2;
  EXPECT_GT(follower.speed_at(before), v);
  EXPECT_LE(follower.speed_at(before) * follower.speed_at(before) - v * v, 2.0 * 0.5 * 0.2 + 1e-6);
}

TEST(CrosstrackFollower, ReachesTheFastCircleTheHeadingFollowerCircles) {
  // Report Fig. 5: Q = I, R = I at 0.8 m/s on the ideal plant. The heading follower reaches
  // only its first waypoint; the cross-track one all 9: it starts 22.5 degrees off the first
  // chord and slows while it turns (x cos^2 of the heading error), passing the first corner
  // 4.97 cm off (5.06 cm without slowing: a miss); with integral action all 9 too.
  Simulation heading(fast_circle_scenario());
  run_to_end(heading);
  EXPECT_EQ(heading.metrics().waypoints_reached, 1);
  Simulation follower(crosstrack(fast_circle_scenario()));
  run_to_end(follower);
  EXPECT_EQ(follower.metrics().waypoints_reached, 9);
  EXPECT_EQ(follower.metrics().stop_reason, StopReason::kReached);
  RunConfig with_integral = crosstrack(fast_circle_scenario());
  with_integral.integral = IntegralConfig{{2.0, 2.0}, 0.5, AntiWindup::kConditional};
  Simulation lqi(with_integral);
  run_to_end(lqi);
  EXPECT_EQ(lqi.metrics().waypoints_reached, 9);
}

TEST(CrosstrackFollower, HoldsTheSinePathCloserThanTheHeadingFollowerAsFast) {
  // Report Fig. 4 under constraints with its weights: every waypoint, at most 2/3 of the
  // heading follower's RMS distance to the polyline, in at most 1.1x its time.
  Simulation heading(sine_path_scenario());
  run_to_end(heading);
  Simulation follower(crosstrack(sine_path_scenario()));
  run_to_end(follower);
  const RunMetrics h = heading.metrics();
  const RunMetrics c = follower.metrics();
  EXPECT_EQ(c.waypoints_reached, 21);
  ASSERT_TRUE(c.path_deviation_rms && h.path_deviation_rms && c.time_to_finish && h.time_to_finish);
  EXPECT_LE(*c.path_deviation_rms, 2.0 / 3.0 * *h.path_deviation_rms);
  EXPECT_LE(*c.time_to_finish, 1.1 * *h.time_to_finish);
  EXPECT_LT(c.saturated_fraction, 0.01);
}

TEST(CrosstrackFollower, OffThePathsEndItStillComesToTheLastWaypoint) {
  // A path whose end the robot passes 20 cm off: it turns back and reaches the last waypoint.
  RunConfig config = crosstrack(RunConfig{});
  config.mode = Mode::kPath;
  // Turning is dear: it stays off the line. Heading for the first waypoint it turns at
  // 0.16 rad/s at most and drives no faster than that turn reaches the waypoint, so the
  // first waypoint alone takes about 35 s (it took under 60 s for both before that bound,
  // which the lab robot's circling asked for); 120 s, 98 s measured.
  config.duration = 120.0;
  config.path.waypoints = {{0.0, 0.0}, {1.0, 0.0}};
  config.initial_pose = {0.0, 0.2, 0.0};
  config.r = Input(1.0, 100.0).asDiagonal();
  Simulation simulation(config);
  run_to_end(simulation);
  EXPECT_EQ(simulation.metrics().stop_reason, StopReason::kReached);
  // Both: the first, 20 cm off at the start, is headed for before the path is followed.
  EXPECT_EQ(simulation.metrics().waypoints_reached, 2);
}

TEST(PathConfig, TheCrosstrackFollowerRefusesAPathOfOnePoint) {
  RunConfig config = crosstrack(sine_path_scenario());
  config.path.waypoints = {{1.0, 1.0}, {1.0, 1.0}};
  try {
    validate(config);
    FAIL() << "accepted";
  } catch (const ConfigError& error) {
    EXPECT_EQ(error.pointer(), "/path/waypoints");
  }
  config.path.follower = PathFollower::kHeading;
  EXPECT_NO_THROW(validate(config));
}

// lqr.integral on the heading follower integrates its offset from the leg into each waypoint:
// on the lab robot (its right motor 5 % weak) it changes the run, and still reaches every
// waypoint of the report's sine path.
TEST(PathTracker, IntegralActionTakesEffectOnTheHeadingFollower) {
  RunConfig config = lab_robot_scenario();
  const auto run = [](const RunConfig& c) {
    Simulation simulation(c);
    run_to_end(simulation);
    return simulation.metrics();
  };
  const RunMetrics plain = run(config);
  config.integral = IntegralConfig{{2.0, 2.0}, 0.5, AntiWindup::kConditional};
  const RunMetrics lqi = run(config);
  EXPECT_NE(plain.path_deviation_rms, lqi.path_deviation_rms);
  EXPECT_EQ(lqi.waypoints_reached, lqi.waypoint_count);
}

RunMetrics run_metrics(const RunConfig& config) {
  Simulation simulation(config);
  run_to_end(simulation);
  return simulation.metrics();
}

// Ten waypoints on a 1.5 m ring, the robot at its centre facing across the way to the first:
// the projection's nearest point is anywhere on the ring, and taking it would leave waypoints
// behind. The follower heads for the first waypoint, then follows the ring through all ten.
TEST(CrosstrackFollower, EnteredFromTheCentreOfARingItReachesEveryWaypoint) {
  RunConfig config = crosstrack(RunConfig{});
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.initial_pose = {0.0, 0.0, kPi / 2.0};
  config.constraints.enabled = true;
  config.path.waypoints.clear();
  for (int i = 0; i < 10; ++i) {
    const double angle = 2.0 * kPi * i / 10.0;
    config.path.waypoints.push_back({1.5 * std::cos(angle), 1.5 * std::sin(angle)});
  }
  const RunMetrics m = run_metrics(config);
  EXPECT_EQ(m.stop_reason, StopReason::kReached);
  EXPECT_EQ(m.waypoints_reached, 10);
}

// A path run ends "reached" only with every waypoint reached: over random starts up to 2 m
// off a square, either every waypoint counts or the run ran out of time.
TEST(CrosstrackFollower, ARunEndsReachedOnlyWhenEveryWaypointWasReached) {
  RunConfig config = crosstrack(RunConfig{});
  config.mode = Mode::kPath;
  config.duration = 40.0;
  config.path.waypoints = {{0.0, 0.0}, {2.0, 0.0}, {2.0, 2.0}, {0.0, 2.0}, {0.0, 0.0}};
  for (int i = 0; i < 8; ++i) {
    const double angle = 0.8 * i;
    config.initial_pose = {1.0 + 2.0 * std::cos(angle), 1.0 + 2.0 * std::sin(angle),
                           wrap_angle(2.1 * i)};
    const RunMetrics m = run_metrics(config);
    if (m.stop_reason == StopReason::kReached) {
      EXPECT_EQ(m.waypoints_reached, m.waypoint_count) << i;
    } else {
      EXPECT_EQ(m.stop_reason, StopReason::kDuration) << i;
    }
  }
}

// A zigzag with a corner every 0.36 m (turning 67 degrees) and omega ten times as dear as V,
// on the lab robot: the cross-track follower reaches every waypoint, no further from the
// polyline than the heading follower (which misses most of them).
TEST(CrosstrackFollower, HoldsAZigzagWithExpensiveTurnsOnTheLabRobot) {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.r = Input(1.0, 10.0).asDiagonal();
  config.initial_pose = {0.0, -0.1, std::atan2(0.2, 0.3)};
  config.constraints.enabled = true;
  config.plant = lab_robot_plant();
  config.path.waypoints.clear();
  for (int i = 0; i <= 12; ++i) config.path.waypoints.push_back({0.3 * i, i % 2 == 0 ? -0.1 : 0.1});
  const RunMetrics heading = run_metrics(config);
  const RunMetrics follower = run_metrics(crosstrack(config));
  EXPECT_EQ(follower.stop_reason, StopReason::kReached);
  EXPECT_EQ(follower.waypoints_reached, 13);
  ASSERT_TRUE(follower.path_deviation_rms && heading.path_deviation_rms);
  EXPECT_LE(*follower.path_deviation_rms, *heading.path_deviation_rms);
}

RunConfig square_on_the_lab_motors(double side, const Pose& start) {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.constraints.enabled = true;
  config.initial_pose = start;
  config.path.waypoints = {{0.0, 0.0}, {side, 0.0}, {side, side}, {0.0, side}, {0.0, 0.0}};
  return config;
}

// The heading follower with LQI entered from off its path: while it turns towards the first
// waypoint (or is thrown off a leg) its integrals are held, so they do not wind up and drive
// it round the waypoint; it reaches every waypoint of squares of 1.5-2.5 m entered 0.8-1.5 m
// below their first side, facing away, across and along it.
TEST(PathTracker, WithIntegralActionEnteredOffThePathItReachesEveryWaypoint) {
  const double sides[] = {1.5, 2.0, 2.5};
  const double offsets[] = {0.8, 1.2, 1.5};
  const double headings[] = {-kPi / 2.0, 0.0, kPi};
  for (const double side : sides) {
    for (const double offset : offsets) {
      for (const double heading : headings) {
        RunConfig config = square_on_the_lab_motors(side, Pose{0.5 * side, -offset, heading});
        config.integral = IntegralConfig{{2.0, 2.0}, 0.5, AntiWindup::kConditional};
        const RunMetrics m = run_metrics(config);
        EXPECT_EQ(m.waypoints_reached, 5) << side << " " << offset << " " << heading;
        EXPECT_EQ(m.stop_reason, StopReason::kReached) << side << " " << offset << " " << heading;
      }
    }
  }
}

// The goal the cross-track follower is held to, against the heading follower with the same
// options (the same law: the report's LQR, or LQI): it reaches every waypoint, the run ends
// `reached` only then, and its RMS distance to the polyline is no larger.
void expect_holds_against_the_heading_follower(const RunConfig& config, const std::string& name) {
  const RunMetrics heading = run_metrics(config);
  const RunMetrics follower = run_metrics(crosstrack(config));
  EXPECT_EQ(follower.waypoints_reached, follower.waypoint_count) << name;
  EXPECT_EQ(follower.stop_reason == StopReason::kReached,
            follower.waypoints_reached == follower.waypoint_count)
      << name;
  ASSERT_TRUE(follower.path_deviation_rms && heading.path_deviation_rms) << name;
  EXPECT_LE(*follower.path_deviation_rms, *heading.path_deviation_rms) << name;
}

RunConfig with_integral(RunConfig config) {
  config.integral = IntegralConfig{{2.0, 2.0}, 0.5, AntiWindup::kConditional};
  return config;
}

// Sine paths the suite does not have, on the lab robot (R = diag(1, 10), 60 ms lag, a step of
// latency): one period of amplitude 0.5 m over 6 m (21 waypoints) or 0.3 m over 4 m (17),
// at 0.2 and 0.3 m/s, the right or the left motor 5 % weak. A weak motor's turn (0.12 rad/s
// at 0.3 m/s) held the plain LQR's cross-track follower 0.38 m off a straight path in
// equilibrium (K_omega,y = 0.31 per metre); steering for the path at atan(offset / lookahead)
// holds it within the tolerance, and the integral then removes the rest.
TEST(CrosstrackFollower, HoldsSinePathsOnTheLabRobotWithEitherMotorWeak) {
  struct Shape {
    double amplitude;  // [m]
    double length;     // [m]
    int waypoints;
  };
  const Shape shapes[] = {{0.5, 6.0, 21}, {0.3, 4.0, 17}};
  const double speeds[] = {0.2, 0.3};
  for (const Shape& shape : shapes) {
    for (const double speed : speeds) {
      for (const bool weak_left : {false, true}) {
        RunConfig config = lab_robot_scenario();
        config.path.speed = speed;
        config.plant->motor_gain =
            weak_left ? std::array<double, 2>{0.95, 1.0} : std::array<double, 2>{1.0, 0.95};
        config.path.waypoints.clear();
        for (int i = 0; i < shape.waypoints; ++i) {
          const double share = static_cast<double>(i) / (shape.waypoints - 1);
          config.path.waypoints.push_back(
              {shape.length * share, shape.amplitude * std::sin(2.0 * kPi * share)});
        }
        const Waypoint& first = config.path.waypoints[1];
        config.initial_pose = {0.0, 0.0, std::atan2(first.y, first.x)};
        const std::string name = std::to_string(shape.amplitude) + " m, " + std::to_string(speed) +
                                 " m/s, weak " + (weak_left ? "left" : "right");
        expect_holds_against_the_heading_follower(config, name);
        expect_holds_against_the_heading_follower(with_integral(config), name + ", LQI");
      }
    }
  }
}

// The report's sine path on the lab robot with turns as cheap as speed, R = diag(1, 1).
TEST(CrosstrackFollower, HoldsTheLabSinePathWithCheapTurns) {
  RunConfig config = lab_robot_scenario();
  config.r = Input(1.0, 1.0).asDiagonal();
  expect_holds_against_the_heading_follower(config, "R = diag(1, 1)");
  expect_holds_against_the_heading_follower(with_integral(config), "R = diag(1, 1), LQI");
}

RunConfig ring_from_its_centre(double radius, double heading) {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 60.0;
  config.initial_pose = {0.0, 0.0, heading};
  config.constraints.enabled = true;
  config.path.waypoints.clear();
  for (int i = 0; i < 10; ++i) {
    const double angle = 2.0 * kPi * i / 10.0;
    config.path.waypoints.push_back({radius * std::cos(angle), radius * std::sin(angle)});
  }
  return config;
}

// Rings of 1 m and 2 m entered from their centre on the report's motors, facing across the
// way to the first waypoint or away from it; and the 1 m ring on the lab robot with
// R = diag(1, 10), facing across or at it. Most of the RMS is the way in: the follower heads
// for the first waypoint at speed while it faces it within pi/2 (turning as it drives, as the
// heading follower does), turning on the spot only beyond.
TEST(CrosstrackFollower, EnteredFromTheCentreOfOtherRingsItHoldsAgainstTheHeadingFollower) {
  for (const double radius : {1.0, 2.0}) {
    for (const double heading : {kPi / 2.0, kPi}) {
      const RunConfig config = ring_from_its_centre(radius, heading);
      const std::string name = std::to_string(radius) + " m, facing " + std::to_string(heading);
      expect_holds_against_the_heading_follower(config, name);
      expect_holds_against_the_heading_follower(with_integral(config), name + ", LQI");
    }
  }
  for (const double heading : {kPi / 2.0, 0.0}) {
    RunConfig config = ring_from_its_centre(1.0, heading);
    config.r = Input(1.0, 10.0).asDiagonal();
    config.plant = lab_robot_plant();
    const std::string name = "lab robot, facing " + std::to_string(heading);
    expect_holds_against_the_heading_follower(config, name);
    expect_holds_against_the_heading_follower(with_integral(config), name + ", LQI");
  }
}

}  // namespace
}  // namespace ddrive
