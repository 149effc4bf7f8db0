#include "ddrive/core/motor_map.h"

#include <gtest/gtest.h>

#include "ddrive/core/model.h"

namespace ddrive {
namespace {

const WheelMotor kReportMotor{};  // slope 13, L = 100 both ways

TEST(MotorMap, ReportFiguresAgree) {
  // omega_255 = (255 - 100) / 13 = 11.92 rad/s; times r = 0.0325 m: 0.3875 m/s.
  EXPECT_NEAR(kReportMotor.forward.omega_255(), 11.923, 1e-3);
  EXPECT_NEAR(kReportMotor.forward.omega_255() * RobotGeometry{}.wheel_radius, 0.388, 1e-3);
  const WheelCommand full = to_command(kReportMotor, kReportMotor.forward.omega_255());
  EXPECT_EQ(full.counts, 255);
  EXPECT_FALSE(full.saturated);
  EXPECT_NEAR(to_speed(kReportMotor, 255), 11.923, 1e-3);
}

TEST(MotorMap, MapsWithSlopeAndDeadband) {
  // 5 rad/s: round(5 * 13 + 100) = 165; -5 rad/s: -165; and back: (165 - 100) / 13 = 5.
  EXPECT_EQ(to_command(kReportMotor, 5.0).counts, 165);
  EXPECT_EQ(to_command(kReportMotor, -5.0).counts, -165);
  EXPECT_DOUBLE_EQ(to_speed(kReportMotor, 165), 5.0);
  EXPECT_DOUBLE_EQ(to_speed(kReportMotor, -165), -5.0);
  EXPECT_EQ(to_command(kReportMotor, 0.0).counts, 0);
  // A tiny speed lands right at the deadband edge: round(0.01 * 13 + 100) = 100.
  EXPECT_EQ(to_command(kReportMotor, 0.01).counts, 100);
}

TEST(MotorMap, InputsAtOrBelowTheDeadbandStall) {
  for (int n = -100; n <= 100; ++n) EXPECT_EQ(to_speed(kReportMotor, n), 0.0) << n;
  EXPECT_GT(to_speed(kReportMotor, 101), 0.0);
  EXPECT_LT(to_speed(kReportMotor, -101), 0.0);
}

TEST(MotorMap, SaturationIsCappedAndFlagged) {
  // 12 rad/s asks for 12 * 13 + 100 = 256 counts.
  const WheelCommand over = to_command(kReportMotor, 12.0);
  EXPECT_EQ(over.counts, 255);
  EXPECT_TRUE(over.saturated);
  const WheelCommand under = to_command(kReportMotor, -40.0);
  EXPECT_EQ(under.counts, -255);
  EXPECT_TRUE(under.saturated);
}

TEST(MotorMap, UsesEachDirectionsOwnFigures) {
  const WheelMotor motor{MotorDirection{10.0, 90.0}, MotorDirection{20.0, 110.0}};
  EXPECT_EQ(to_command(motor, 2.0).counts, 110);    // 2 * 10 + 90
  EXPECT_EQ(to_command(motor, -2.0).counts, -150);  // -(2 * 20 + 110)
  EXPECT_DOUBLE_EQ(to_speed(motor, -150), -2.0);
}

TEST(MotorMap, ChecksDirections) {
  EXPECT_FALSE(check_motor_direction(MotorDirection{13.0, 100.0}).has_value());
  EXPECT_TRUE(check_motor_direction(MotorDirection{0.0, 100.0}).has_value());
  EXPECT_TRUE(check_motor_direction(MotorDirection{13.0, 255.0}).has_value());
  EXPECT_TRUE(check_motor_direction(MotorDirection{13.0, -1.0}).has_value());
}

}  // namespace
}  // namespace ddrive
