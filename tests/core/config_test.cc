#include "ddrive/core/config.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ddrive {
namespace {

void expect_field(const RunConfig& config, const std::string& pointer) {
  try {
    validate(config);
    FAIL() << "accepted a config with a bad " << pointer;
  } catch (const ConfigError& error) {
    EXPECT_EQ(error.pointer(), pointer) << error.what();
  }
}

TEST(Config, DefaultsAreValid) { EXPECT_NO_THROW(validate(RunConfig{})); }

TEST(Config, NamesTheOffendingField) {
  RunConfig c;
  c.dt = 0.0005;
  expect_field(c, "/dt");
  c = {};
  c.dt = 2.0;
  expect_field(c, "/dt");
  c = {};
  c.duration = ConfigLimits::kMaxDuration + 1.0;  // a second past 24 h
  expect_field(c, "/duration");
  c = {};
  c.initial_pose.theta = 4.0;
  expect_field(c, "/initial_pose/theta");
  c = {};
  c.tolerance = -0.01;
  expect_field(c, "/tolerance");
  c = {};
  c.q(2, 2) = 0.0;
  expect_field(c, "/lqr/q");
  c = {};
  c.r(0, 1) = 3.0;
  c.r(1, 0) = 3.0;
  expect_field(c, "/lqr/r");
  c = {};
  c.path.waypoints.assign(10001, Waypoint{});
  expect_field(c, "/path/waypoints");
  c = {};
  c.path.waypoints[1].y = std::numeric_limits<double>::infinity();
  expect_field(c, "/path/waypoints/1/1");
  c = {};
  c.path.waypoints.clear();
  expect_field(c, "/path/waypoints");
  c = {};
  c.constraints.motor.right.reverse.slope = -1.0;
  expect_field(c, "/constraints/motor/right/reverse/slope");
  c = {};
  c.constraints.motor.left.forward.deadband = 300.0;
  expect_field(c, "/constraints/motor/left/forward/deadband");
  c = {};
  c.trajectory.x.amplitude = std::nan("");
  expect_field(c, "/trajectory/x/amplitude");
  c = {};
  c.robot.wheel_radius = 0.0;
  expect_field(c, "/robot/wheel_radius");
  c = {};
  c.path.speed = 0.0;
  expect_field(c, "/path/speed");
}

TEST(Config, BoundariesAreInclusive) {
  RunConfig c;
  c.dt = 0.001;
  c.duration = ConfigLimits::kMaxDuration;
  c.initial_pose.theta = -3.14159265358979;
  EXPECT_NO_THROW(validate(c));
  c.dt = 1.0;
  EXPECT_NO_THROW(validate(c));
}

TEST(Config, NamesTheBadControlField) {
  RunConfig c;
  c.control.horizon = 0;
  expect_field(c, "/control/horizon");
  c.control.horizon = 101;
  expect_field(c, "/control/horizon");
  c = {};
  c.control.max_iterations = 0;
  expect_field(c, "/control/max_iterations");
  c = {};
  c.control.model = ControlModel{-0.01, 0.0};
  expect_field(c, "/control/model/motor_lag");
  c.control.model = ControlModel{0.25, 1.01};
  expect_field(c, "/control/model/latency");
  c.control.model = ControlModel{std::nan(""), 0.1};
  expect_field(c, "/control/model/motor_lag");
  c = {};
  c.control.law = ControlLaw::kMpc;
  EXPECT_NO_THROW(validate(c));
  c.integral = IntegralConfig{};
  EXPECT_NO_THROW(validate(c));  // MPC plans with the integrals in its state
  c.integral->q = {0.0, 1.0};
  expect_field(c, "/lqr/integral/q/0");  // under MPC the integral's bounds hold alike
  c.control.model = ControlModel{0.25, 0.15};
  c.integral = IntegralConfig{};
  EXPECT_NO_THROW(validate(c));  // and with the model
  c = {};
  c.control.law = ControlLaw::kMpc;
  c.control.model = ControlModel{0.25, 0.15};
  EXPECT_NO_THROW(validate(c));  // MPC predicts the lag and latency
  c.control.model = ControlModel{-0.01, 0.15};
  expect_field(c, "/control/model/motor_lag");  // under MPC the model's bounds hold alike
  c.control.model = ControlModel{0.25, 1.01};
  expect_field(c, "/control/model/latency");
  c.control.model = ControlModel{0.0, 0.0};  // no model: exactly the kinematic MPC
  EXPECT_NO_THROW(validate(c));
}

TEST(Config, ControlBoundariesAreInclusive) {
  RunConfig c;
  c.control.horizon = 1;
  c.control.max_iterations = 1;
  c.control.model = ControlModel{1.0, 1.0};
  EXPECT_NO_THROW(validate(c));
  c.control.horizon = 100;
  c.control.model = ControlModel{0.0, 0.0};
  EXPECT_NO_THROW(validate(c));
  EXPECT_TRUE(c.control.model->none());
}

}  // namespace
}  // namespace ddrive
