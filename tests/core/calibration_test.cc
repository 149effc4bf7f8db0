#include "ddrive/core/calibration.h"

#include <gtest/gtest.h>

#include <random>

namespace ddrive {
namespace {

// A wheel pair with known per-direction deadband and slope, and Gaussian speed noise on the
// averaged encoder reading.
class SimulatedRig : public MotorRig {
 public:
  SimulatedRig(MotorModel truth, double noise, unsigned seed)
      : truth_(truth), noise_(0.0, noise), rng_(seed) {}

  WheelSpeeds measure(const CalibrationRequest& request) override {
    ++measurements_;
    WheelSpeeds speeds{to_speed(truth_.left, request.left), to_speed(truth_.right, request.right)};
    if (speeds.left != 0.0 || left_noisy_at_rest_) speeds.left += noise_(rng_);
    if (speeds.right != 0.0) speeds.right += noise_(rng_);
    if (flip_right_) speeds.right = -speeds.right;
    return speeds;
  }

  MotorModel truth_;
  std::normal_distribution<double> noise_;
  std::mt19937 rng_;
  int measurements_ = 0;
  bool left_noisy_at_rest_ = false;
  bool flip_right_ = false;
};

MotorModel uneven_motors() {
  MotorModel model;
  model.left = WheelMotor{MotorDirection{12.5, 95.0}, MotorDirection{13.6, 104.0}};
  model.right = WheelMotor{MotorDirection{13.0, 100.0}, MotorDirection{14.2, 111.0}};
  return model;
}

void expect_recovered(const DirectionCalibration& found, const MotorDirection& truth,
                      const char* what) {
  SCOPED_TRACE(what);
  EXPECT_NEAR(found.deadband, truth.deadband, 2.0);
  EXPECT_NEAR(found.slope, truth.slope, 0.03 * truth.slope);
  EXPECT_NEAR(found.intercept, truth.deadband, 3.0);
  EXPECT_NEAR(found.omega_255, truth.omega_255(), 0.1);
  EXPECT_LT(found.residual, 0.1);
}

TEST(Calibration, RecoversDeadbandAndSlopeOfEachWheelAndDirection) {
  const MotorModel truth = uneven_motors();
  SimulatedRig rig(truth, 0.02, 11);
  std::string failure;
  const std::optional<CalibrationResult> result = run_calibration(rig, {}, &failure);
  ASSERT_TRUE(result.has_value()) << failure;
  expect_recovered(result->left.forward, truth.left.forward, "left forward");
  expect_recovered(result->left.reverse, truth.left.reverse, "left reverse");
  expect_recovered(result->right.forward, truth.right.forward, "right forward");
  expect_recovered(result->right.reverse, truth.right.reverse, "right reverse");
  // Per direction: 1 at full speed + 8 bisection steps + 8 fit points = 17; both wheels at once.
  EXPECT_EQ(rig.measurements_, 34);
  const MotorModel model = result->motor_model();
  EXPECT_NEAR(model.right.reverse.deadband, 111.0, 2.0);
}

TEST(Calibration, BisectionFindsTheExactDeadbandWithoutNoise) {
  const MotorModel truth = uneven_motors();
  SimulatedRig rig(truth, 0.0, 1);
  const std::optional<CalibrationResult> result = run_calibration(rig, {}, nullptr);
  ASSERT_TRUE(result.has_value());
  // The largest stalling command is L itself (|n| <= L stalls); 1 count above moves at
  // 1 / slope = 0.08 rad/s, under the stall threshold 0.12: so bisection lands on L or L + 1.
  EXPECT_GE(result->left.forward.deadband, 95.0);
  EXPECT_LE(result->left.forward.deadband, 96.0);
  EXPECT_NEAR(result->right.reverse.slope, 14.2, 1e-9);  // exact samples: exact fit
  EXPECT_NEAR(result->right.reverse.residual, 0.0, 1e-9);
}

TEST(Calibration, FailsWhenAWheelNeverMoves) {
  MotorModel truth = uneven_motors();
  truth.right.forward.deadband = 254.9;  // 255 gives 0.1 / 13 rad/s: effectively stuck
  SimulatedRig rig(truth, 0.0, 3);
  std::string failure;
  EXPECT_FALSE(run_calibration(rig, {}, &failure).has_value());
  EXPECT_NE(failure.find("right wheel forward: never moves"), std::string::npos) << failure;
}

TEST(Calibration, FailsWhenAWheelTurnsTheWrongWay) {
  SimulatedRig rig(uneven_motors(), 0.0, 3);
  rig.flip_right_ = true;
  std::string failure;
  EXPECT_FALSE(run_calibration(rig, {}, &failure).has_value());
  EXPECT_NE(failure.find("turns the wrong way"), std::string::npos) << failure;
}

TEST(Calibration, ReportsProgressAndPhases) {
  CalibrationProcedure procedure;
  EXPECT_EQ(procedure.progress(), 0.0);
  EXPECT_EQ(procedure.phase_name(), "forward: full speed");
  const std::optional<CalibrationRequest> first = procedure.next();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->left, 255);
  EXPECT_EQ(first->right, 255);
  procedure.record(WheelSpeeds{11.9, 11.9});
  EXPECT_GT(procedure.progress(), 0.0);
  EXPECT_EQ(procedure.phase_name(), "forward: deadband search");
  const std::optional<CalibrationRequest> second = procedure.next();
  EXPECT_EQ(second->left, 127);  // (0 + 255) / 2
}

TEST(Calibration, NonFiniteMeasurementFails) {
  CalibrationProcedure procedure;
  procedure.next();
  procedure.record(WheelSpeeds{std::nan(""), 1.0});
  EXPECT_TRUE(procedure.failed());
  EXPECT_FALSE(procedure.next().has_value());
}

}  // namespace
}  // namespace ddrive
