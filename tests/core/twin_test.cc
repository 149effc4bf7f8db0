// The robot's twin against a simulation run alone on the same commands: a twin of the robot's
// own plant never parts from it, a twin never re-anchored is that simulation bit for bit, and
// re-anchoring bounds how far a wrong model drifts.
#include "ddrive/core/twin.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ddrive/core/controller.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

static_assert(noexcept(std::declval<Twin&>().observe(Pose{})));
static_assert(noexcept(std::declval<Twin&>().apply(std::declval<const Frame&>())));

// The report's figure-eight on its motors (integer commands, as a robot gets them), with a
// lag, a latency of 1.4 steps and a weak right motor; the pose exact, so that a twin of this
// very plant (plant_config makes sensing exact) is the plant itself.
RunConfig robot_config() {
  RunConfig config;
  config.duration = 20.0;
  config.constraints.enabled = true;
  PlantConfig plant;
  plant.motor_lag = {0.12, 0.08};
  plant.latency = 0.07;
  plant.motor_gain = {1.0, 0.93};
  plant.pose_source = PoseSource::kExternal;
  config.plant = plant;
  return config;
}

struct Step {
  Pose robot;        // the robot's measured pose for the step
  Frame::Twin twin;  // what the twin said of it
  Pose alone;        // a simulation run alone on the commands so far
};

// Drives the robot of `robot` under the controller, the twin of `twin_config` beside it, and
// a SimulatedPlant of `twin_config` alone on the same commands.
std::vector<Step> run(const RunConfig& robot, const RunConfig& twin_config, double window) {
  Controller controller(robot);
  SimulatedPlant plant(robot);
  Twin twin(twin_config, window);
  SimulatedPlant alone(twin_config);
  std::vector<Step> steps;
  while (controller.stop_reason() == StopReason::kNone) {
    const Pose measured = plant.measured_pose();
    Frame frame = controller.update(measured, plant.true_pose());
    Step step{measured, twin.observe(measured), alone.true_pose()};
    steps.push_back(step);
    plant.apply(frame, robot);
    twin.apply(frame);
    alone.apply(frame, twin_config);
  }
  return steps;
}

TEST(Twin, ATwinOfTheRobotsOwnPlantNeverPartsFromIt) {
  const RunConfig robot = robot_config();
  const RunConfig twin_config = Twin::plant_config(robot, std::nullopt);
  const std::vector<Step> steps = run(robot, twin_config, 2.0);
  ASSERT_EQ(steps.size(), 400U);  // 20 s at 0.05 s
  for (const Step& step : steps) {
    // Re-anchoring on the pose it already has changes nothing: the same arithmetic, bit for bit.
    EXPECT_EQ(step.twin.pose.x, step.robot.x);
    EXPECT_EQ(step.twin.pose.y, step.robot.y);
    EXPECT_EQ(step.twin.pose.theta, step.robot.theta);
    EXPECT_EQ(step.twin.error, 0.0);
  }
}

TEST(Twin, NeverReAnchoredItIsTheSimulationRunAloneOnTheSameCommands) {
  // The robot's right motor is 20 % weaker than the nominal twin believes, and it lags.
  RunConfig robot = robot_config();
  robot.plant->motor_gain = {1.0, 0.8};
  RunConfig session = robot;
  session.plant.reset();  // the nominal twin: the motor map, no lag
  const RunConfig twin_config = Twin::plant_config(session, std::nullopt);
  ASSERT_FALSE(twin_config.plant);
  // A window beyond the run: the twin is anchored at step 0 only, on the initial pose.
  const std::vector<Step> steps = run(robot, twin_config, 600.0);
  double largest = 0.0;
  for (const Step& step : steps) {
    EXPECT_EQ(step.twin.pose.x, step.alone.x);
    EXPECT_EQ(step.twin.pose.y, step.alone.y);
    EXPECT_EQ(step.twin.pose.theta, step.alone.theta);
    EXPECT_EQ(step.twin.error,
              std::hypot(step.robot.x - step.alone.x, step.robot.y - step.alone.y));
    largest = std::max(largest, step.twin.error);
  }
  // The weak motor turns the robot off the nominal track by far more than a wheel's width.
  EXPECT_GT(largest, 0.1);
}

TEST(Twin, ReAnchoringBoundsTheDriftOfAWrongModel) {
  RunConfig robot = robot_config();
  robot.plant->motor_gain = {1.0, 0.8};
  RunConfig session = robot;
  session.plant.reset();
  const RunConfig twin_config = Twin::plant_config(session, std::nullopt);
  double mean_error[3] = {};
  const double windows[3] = {0.5, 2.0, 600.0};
  for (int w = 0; w < 3; ++w) {
    const std::vector<Step> steps = run(robot, twin_config, windows[w]);
    double sum = 0.0;
    for (const Step& step : steps) sum += step.twin.error;
    mean_error[w] = sum / static_cast<double>(steps.size());
    // Step 1 after an anchoring: the twin started from the measured pose one step before,
    // so the gap is one step's worth of model error, far below the window's accumulation.
    const auto n = static_cast<std::size_t>(std::lround(windows[w] / robot.dt));
    if (n + 1 < steps.size()) {
      EXPECT_LT(steps[n + 1].twin.error, steps[n].twin.error);
    }
  }
  // The shorter the window, the less a wrong model drifts between anchorings.
  EXPECT_LT(mean_error[0], mean_error[1]);
  EXPECT_LT(mean_error[1], mean_error[2]);
}

TEST(Twin, TheErrorStatisticsAreTheFramesMeanAndLargest) {
  RunConfig robot = robot_config();
  robot.plant->motor_gain = {0.9, 1.0};
  RunConfig session = robot;
  session.plant.reset();
  const RunConfig twin_config = Twin::plant_config(session, std::nullopt);
  Controller controller(robot);
  SimulatedPlant plant(robot);
  Twin twin(twin_config, 1.0);
  EXPECT_EQ(twin.window_steps(), 20);
  EXPECT_EQ(twin.error_mean(), 0.0);
  double sum = 0.0;
  double largest = 0.0;
  for (int k = 0; k < 200; ++k) {
    Frame frame = controller.update(plant.measured_pose());
    const Frame::Twin seen = twin.observe(plant.measured_pose());
    sum += seen.error;
    largest = std::max(largest, seen.error);
    plant.apply(frame, robot);
    twin.apply(frame);
  }
  EXPECT_EQ(twin.steps(), 200);
  EXPECT_NEAR(twin.error_mean(), sum / 200.0, 1e-15);
  EXPECT_EQ(twin.error_max(), largest);
  EXPECT_GT(largest, 0.0);
}

TEST(Twin, ItsPlantIsTheSessionsWithExactSensingAndTheIdentifiedMap) {
  RunConfig session = robot_config();
  session.plant->encoder_ticks = 1440;
  session.plant->wheel_speed_noise = 0.03;
  session.plant->pose_source = PoseSource::kOdometry;
  session.plant->pose_noise = {0.01, 0.01};
  session.twin = TwinConfig{2.0};
  MotorModel identified;
  identified.left.forward = {11.0, 90.0};
  const RunConfig with_map = Twin::plant_config(session, identified);
  ASSERT_TRUE(with_map.plant);
  EXPECT_EQ(with_map.plant->encoder_ticks, 0);
  EXPECT_EQ(with_map.plant->wheel_speed_noise, 0.0);
  EXPECT_EQ(with_map.plant->pose_source, PoseSource::kExternal);
  EXPECT_EQ(with_map.plant->pose_noise[0], 0.0);
  EXPECT_EQ(with_map.plant->motor_lag[0], 0.12);  // the model itself as the session gave it
  EXPECT_EQ(with_map.plant->latency, 0.07);
  EXPECT_EQ(with_map.constraints.motor.left.forward.slope, 11.0);
  EXPECT_TRUE(with_map.constraints.enabled);
  EXPECT_FALSE(with_map.twin);
  // The nominal twin keeps the session's map: the identified one belongs to the identified plant.
  session.plant.reset();
  const RunConfig nominal = Twin::plant_config(session, identified);
  EXPECT_FALSE(nominal.plant);
  EXPECT_EQ(nominal.constraints.motor.left.forward.slope, 13.0);
}

TEST(Twin, AWindowOutsideItsRangeIsRefusedAtItsPointer) {
  const RunConfig config = Twin::plant_config(robot_config(), std::nullopt);
  for (double window : {0.0, -1.0, 601.0, std::numeric_limits<double>::quiet_NaN()}) {
    try {
      Twin twin(config, window);
      ADD_FAILURE() << "window " << window << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.pointer(), "/twin/window") << window;
    }
  }
  // A window shorter than a step re-anchors every step.
  EXPECT_EQ(Twin(config, 0.01).window_steps(), 1);
}

}  // namespace
}  // namespace ddrive
