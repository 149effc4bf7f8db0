// The simulated plant: the report's plants as they were, and each element of the realistic
// one against a worked-out expectation.
#include "ddrive/core/plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ddrive/core/angle.h"
#include "ddrive/core/model.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

// A realistic plant with every imperfection off: the tests turn on one at a time.
RunConfig neutral_config() {
  RunConfig config;
  config.plant = PlantConfig{};
  return config;
}

// A command of `left` and `right` [rad/s] at both wheels, as the controller's frame has it.
Frame wheel_command(double left, double right, const RunConfig& config) {
  Frame frame;
  frame.omega_left = left;
  frame.omega_right = right;
  const UnicycleInput u = to_unicycle(WheelSpeeds{left, right}, config.robot);
  frame.v = u.v;
  frame.omega = u.omega;
  frame.cmd_left = to_command(config.constraints.motor.left, left).counts;
  frame.cmd_right = to_command(config.constraints.motor.right, right).counts;
  return frame;
}

// The measured wheel speeds over `steps` steps of a constant command.
std::vector<WheelSpeeds> drive(SimulatedPlant& plant, const RunConfig& config, double left,
                               double right, int steps) {
  std::vector<WheelSpeeds> measured;
  const Frame frame = wheel_command(left, right, config);
  for (int k = 0; k < steps; ++k) {
    plant.apply(frame, config);
    measured.push_back(plant.measured_wheel_speeds());
  }
  return measured;
}

TEST(Plant, TheReportsPlantsAreTheUnicycleStepAndTheMotorMap) {
  RunConfig config;
  config.initial_pose = {0.5, -0.2, 0.3};
  SimulatedPlant ideal(config);
  EXPECT_EQ(ideal.kind(), "ideal");
  EXPECT_FALSE(ideal.realistic());
  Frame frame = wheel_command(8.0, 9.0, config);
  ideal.apply(frame, config);
  const Pose expected = step_unicycle(config.initial_pose, {frame.v, frame.omega}, config.dt);
  EXPECT_EQ(ideal.true_pose().x, expected.x);  // bit for bit
  EXPECT_EQ(ideal.true_pose().theta, expected.theta);
  EXPECT_EQ(ideal.measured_pose().y, ideal.true_pose().y);

  config.constraints.enabled = true;
  SimulatedPlant constrained(config);
  EXPECT_EQ(constrained.kind(), "constrained");
  // 8 rad/s -> round(8 * 13 + 100) = 204 counts -> (204 - 100) / 13 = 8 rad/s; 9 -> 217 -> 9.
  constrained.apply(frame, config);
  EXPECT_NEAR(constrained.measured_wheel_speeds().left, 8.0, 1e-12);
  EXPECT_NEAR(constrained.measured_wheel_speeds().right, 9.0, 1e-12);
}

TEST(Plant, TheLagsStepResponseIsTheFirstOrderOne) {
  RunConfig config = neutral_config();
  config.plant->motor_lag = {0.2, 0.2};  // four steps
  SimulatedPlant plant(config);
  EXPECT_EQ(plant.kind(), "realistic");
  const double u = 10.0;  // [rad/s]
  const std::vector<WheelSpeeds> measured = drive(plant, config, u, u, 40);
  // The wheel's angle under omega' = (u - omega) / tau from rest:
  //   angle(t) = u (t - tau (1 - exp(-t / tau))),
  // and the encoders (exact here) see its mean speed over each step.
  double angle = 0.0;
  int first_above = -1;
  for (int k = 0; k < 40; ++k) {
    angle += measured[k].left * config.dt;
    const double t = (k + 1) * config.dt;
    EXPECT_NEAR(angle, u * (t - 0.2 * (1.0 - std::exp(-t / 0.2))), 1e-12) << "t = " << t;
    if (first_above < 0 && measured[k].left >= (1.0 - std::exp(-1.0)) * u) first_above = k;
  }
  // 63 % of the step is reached at t = tau, within one step: the mean over [0.2, 0.25] s is
  // u (1 - 4 e^-1 (1 - e^-0.25)) = 0.674 u; over [0.15, 0.2] s it is 0.582 u.
  ASSERT_GE(first_above, 0);
  EXPECT_NEAR((first_above + 1) * config.dt, 0.2, config.dt + 1e-12);
  EXPECT_NEAR(measured.back().left, u, 1e-3);
}

TEST(Plant, LatencyDelaysTheFirstWheelMotionByItself) {
  RunConfig config = neutral_config();
  config.plant->latency = 0.12;  // 2.4 steps
  SimulatedPlant plant(config);
  const double u = 10.0;
  const std::vector<WheelSpeeds> measured = drive(plant, config, u, u, 6);
  // No lag: the wheels turn at u from t = 0.12 s on. Mean speeds per step: 0, 0, then
  // 10 * (0.15 - 0.12) / 0.05 = 6 over [0.10, 0.15], then 10.
  EXPECT_EQ(measured[0].left, 0.0);
  EXPECT_EQ(measured[1].left, 0.0);
  EXPECT_NEAR(measured[2].left, 6.0, 1e-9);
  EXPECT_NEAR(measured[3].right, 10.0, 1e-9);
  // And the robot stood still until then.
  RunConfig one_step = neutral_config();
  one_step.plant->latency = 0.05;  // the lab robot's: exactly one step
  SimulatedPlant delayed(one_step);
  const std::vector<WheelSpeeds> late = drive(delayed, one_step, u, u, 2);
  EXPECT_EQ(late[0].left, 0.0);
  EXPECT_NEAR(late[1].left, u, 1e-12);
}

TEST(Plant, EncoderSpeedsAreWholeTicksPerStep) {
  RunConfig config = neutral_config();
  config.plant->encoder_ticks = 1440;
  config.plant->motor_lag = {0.06, 0.06};
  SimulatedPlant plant(config);
  // One tick per step is 2 pi / 1440 / 0.05 = 0.0873 rad/s of measured speed.
  const double quantum = 2.0 * kPi / 1440.0 / config.dt;
  double left_angle = 0.0;
  for (const WheelSpeeds& speed : drive(plant, config, 3.3, -7.7, 60)) {
    for (double value : {speed.left, speed.right}) {
      EXPECT_NEAR(value / quantum, std::round(value / quantum), 1e-9) << value;
    }
    left_angle += speed.left * config.dt;
  }
  // The counts lag the true angle by less than one tick: 3 s at about 3.3 rad/s.
  const double true_angle = 3.3 * (3.0 - 0.06 * (1.0 - std::exp(-3.0 / 0.06)));
  EXPECT_LE(left_angle, true_angle);
  EXPECT_GT(left_angle, true_angle - 2.0 * kPi / 1440.0);
}

TEST(Plant, MotorGainScalesWhatTheMotorDoesAgainstItsMap) {
  RunConfig config = neutral_config();
  config.plant->motor_gain = {1.0, 0.95};
  SimulatedPlant plant(config);
  const WheelSpeeds speed = drive(plant, config, 10.0, 10.0, 1).back();
  EXPECT_NEAR(speed.left, 10.0, 1e-12);
  EXPECT_NEAR(speed.right, 9.5, 1e-12);  // 95 % of the mapped speed
  // Under constraints the mapped speed is the motor map's: 8 rad/s -> 204 counts -> 8 rad/s.
  config.constraints.enabled = true;
  SimulatedPlant constrained(config);
  const WheelSpeeds mapped = drive(constrained, config, 8.0, 8.0, 1).back();
  EXPECT_NEAR(mapped.right, 0.95 * 8.0, 1e-12);
}

TEST(Plant, ARadiusErrorCurvesTheTruePathWhileOdometrySeesAStraightLine) {
  RunConfig config = neutral_config();
  config.plant->wheel_radius_scale = {1.0, 1.02};
  SimulatedPlant plant(config);
  drive(plant, config, 10.0, 10.0, 20);  // 1 s
  // Odometry integrates equal wheel angles with the nominal radii: straight along +x.
  EXPECT_NEAR(plant.measured_pose().y, 0.0, 1e-15);
  EXPECT_NEAR(plant.measured_pose().theta, 0.0, 1e-15);
  EXPECT_NEAR(plant.measured_pose().x, 0.0325 * 10.0, 1e-12);
  // The right wheel truly covers 2 % more: theta = r (1.02 - 1) omega t / (2 R)
  // = 0.0325 * 0.02 * 10 * 1 / 0.126 = 0.05159 rad, to the left.
  EXPECT_NEAR(plant.true_pose().theta, 0.0325 * 0.02 * 10.0 / 0.126, 1e-12);
  EXPECT_GT(plant.true_pose().y, 0.0);
}

TEST(Plant, TheExternalSensorsNoiseHasTheConfiguredDeviation) {
  RunConfig config = neutral_config();
  config.plant->pose_source = PoseSource::kExternal;
  config.plant->pose_noise = {0.01, 0.02};
  SimulatedPlant plant(config);
  const Frame still = wheel_command(0.0, 0.0, config);
  double sum_x = 0.0, sum_xx = 0.0, sum_tt = 0.0;
  constexpr int kDraws = 10000;
  for (int k = 0; k < kDraws; ++k) {
    plant.apply(still, config);
    const double dx = plant.measured_pose().x - plant.true_pose().x;
    const double dtheta = wrap_angle(plant.measured_pose().theta - plant.true_pose().theta);
    sum_x += dx;
    sum_xx += dx * dx;
    sum_tt += dtheta * dtheta;
  }
  const double mean_x = sum_x / kDraws;
  EXPECT_NEAR(std::sqrt(sum_xx / kDraws - mean_x * mean_x), 0.01, 0.001);  // within 10 %
  EXPECT_NEAR(std::sqrt(sum_tt / kDraws), 0.02, 0.002);
  EXPECT_EQ(plant.true_pose().x, 0.0);  // the sensor does not move the robot
}

TEST(Plant, WheelSpeedNoiseHasTheConfiguredDeviation) {
  RunConfig config = neutral_config();
  config.plant->wheel_speed_noise = 0.5;
  SimulatedPlant plant(config);
  double sum = 0.0, sum_squares = 0.0;
  constexpr int kSteps = 10000;
  for (const WheelSpeeds& speed : drive(plant, config, 5.0, 5.0, kSteps)) {
    sum += speed.left - 5.0;
    sum_squares += (speed.left - 5.0) * (speed.left - 5.0);
  }
  const double mean = sum / kSteps;
  EXPECT_NEAR(mean, 0.0, 0.05);
  EXPECT_NEAR(std::sqrt(sum_squares / kSteps - mean * mean), 0.5, 0.05);
}

TEST(Plant, TheSameSeedGivesTheSameRunAndAnotherSeedAnother) {
  RunConfig config = figure_eight_scenario();
  config.plant = lab_robot_plant();
  config.plant->wheel_speed_noise = 0.3;
  config.plant->pose_source = PoseSource::kExternal;
  config.plant->pose_noise = {0.005, 0.01};
  Simulation first(config);
  Simulation second(config);
  const std::vector<Frame> a = run_to_end(first);
  const std::vector<Frame> b = run_to_end(second);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].true_pose->y, b[i].true_pose->y);
    EXPECT_EQ(a[i].omega_right, b[i].omega_right);
  }
  config.plant->seed = 2;
  Simulation other(config);
  const std::vector<Frame> c = run_to_end(other);
  EXPECT_NE(a[10].x, c[10].x);
  // A reset starts the same sequence again.
  SimulatedPlant plant(config);
  plant.apply(wheel_command(3.0, 4.0, config), config);
  const Pose once = plant.measured_pose();
  plant.reset(config);
  plant.apply(wheel_command(3.0, 4.0, config), config);
  EXPECT_EQ(plant.measured_pose().x, once.x);
}

TEST(Plant, FramesOfARealisticRunCarryTheTruePoseAndMeasureTheErrorFromIt) {
  RunConfig config = figure_eight_scenario();
  config.plant = lab_robot_plant();
  Simulation simulation(config);
  const std::vector<Frame> frames = run_to_end(simulation);
  ASSERT_EQ(frames.size(), 400u);
  bool differs = false;
  for (const Frame& frame : frames) {
    ASSERT_TRUE(frame.true_pose.has_value());
    EXPECT_DOUBLE_EQ(frame.error, std::hypot(frame.true_pose->x - frame.x_ref,
                                             frame.true_pose->y - frame.y_ref));
    differs = differs || frame.true_pose->x != frame.x;
  }
  EXPECT_TRUE(differs);  // odometry drifts from the truth with a 5 % motor gain error
  // The report's plants carry no true pose apart.
  Simulation ideal(figure_eight_scenario());
  EXPECT_FALSE(ideal.step()->true_pose.has_value());
}

TEST(Plant, TheReportsControllerHoldsLagAndLatencyButNotAMotorGainError) {
  // Fig. 4's path with the lab robot's lag, latency and encoders: every waypoint still.
  RunConfig config = lab_robot_scenario();
  config.plant->motor_gain = {1.0, 1.0};
  Simulation without_gain_error(config);
  run_to_end(without_gain_error);
  EXPECT_EQ(without_gain_error.metrics().waypoints_reached, 21);
  // With the right motor 5 % weak the heading-only law needs a standing heading error to
  // turn as much as it must (nothing integrates), and a waypoint it passes more than 5 cm off
  // is circled instead of reached, as in the report's Fig. 5.
  Simulation lab_robot(lab_robot_scenario());
  run_to_end(lab_robot);
  EXPECT_LT(lab_robot.metrics().waypoints_reached, 21);
  EXPECT_EQ(lab_robot.metrics().stop_reason, StopReason::kDuration);
}

TEST(Plant, TheLoopNeverEmitsANonFiniteCommandOnExtremePlants) {
  for (double lag : {0.0, 1.0}) {
    for (double latency : {0.0, 0.049, 1.0}) {
      RunConfig config = figure_eight_scenario();
      config.duration = 5.0;
      config.constraints.enabled = latency > 0.5;
      config.plant = PlantConfig{
          {lag, lag},  latency, 3, {0.0, 2.0}, {0.01, 2.0}, 100.0, PoseSource::kExternal,
          {10.0, kPi}, 7};
      Simulation simulation(config);
      for (const Frame& frame : run_to_end(simulation)) {
        EXPECT_TRUE(std::isfinite(frame.v) && std::isfinite(frame.omega));
        EXPECT_LE(std::abs(frame.cmd_left), 255);
      }
    }
  }
}

}  // namespace
}  // namespace ddrive
